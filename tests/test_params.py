"""Rerun triggers: each rule's `params:` holds only what its script uses, so a change of one
configuration key reruns only the jobs that depend on it.

A scratch copy of the workflow on config/test.yaml is made "complete" without computing anything:
every output is created empty and `snakemake --touch --forceall` records each job's parameters as a
run would. `snakemake --summary` with a second configuration file of overrides then gives, per output
file, whether its job would rerun (the "plan"), by the same rules as a real run (default --rerun-triggers)."""

import csv
import io
import subprocess
import sys

import pytest
import yaml

from .conftest import copy_workflow

pytestmark = pytest.mark.workflow


def snakemake(workdir, *args, overrides=None):
    """Snakemake on config/test.yaml, updated by ``overrides`` (merged key by key, as --config does)."""
    configfiles = ["config/test.yaml"]
    if overrides:
        (workdir / "overrides.yaml").write_text(yaml.safe_dump(overrides))
        configfiles.append("overrides.yaml")
    cmd = [sys.executable, "-m", "snakemake", *args, "--configfile", *configfiles]
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def plan(workdir, overrides=None):
    """{output file: (rule, True if it would be rebuilt)} with the configuration ``overrides``."""
    rows = csv.DictReader(io.StringIO(snakemake(workdir, "--summary", overrides=overrides)), delimiter="\t")
    return {r["output_file"]: (r["rule"], r["plan"] != "no update") for r in rows}


def rerun(workdir, overrides=None):
    return {f: rule for f, (rule, update) in plan(workdir, overrides).items() if update}


@pytest.fixture(scope="module")
def touched(tmp_path_factory):
    work = tmp_path_factory.mktemp("params")
    copy_workflow(work)
    for path in plan(work):
        (work / path).parent.mkdir(parents=True, exist_ok=True)
        (work / path).touch()
    snakemake(work, "--touch", "--forceall", "--cores", "1")
    assert not rerun(work), "the touched copy should be up to date"
    return work


def rules(files):
    return set(files.values())


def test_counts_model_switch_rebuilds_no_counts_model_and_no_gaussian_set(touched):
    files = rerun(touched, {"source_counts": {"model": "dezotti2005"}})
    # the checks draw from every counts model (simulate_source_counts) or from their own power law
    checks = {"simulate_source_counts", "counts_check", "simulate_powerlaw", "powerlaw_check"}
    assert not {"counts_model", "optimal_scales", "noise_check"} & rules(files)
    assert not checks & rules(files)
    simulated = [f for f, rule in files.items() if rule == "simulate_chunk"]
    assert simulated and not [f for f in simulated if "/gaussian/" in f]
    assert all("/nosources/" not in f for f in simulated)  # the power set without sources does not change either
    assert {"table1", "table3", "table4", "table5", "fig3", "summary"} <= rules(files)


def test_one_more_flux_limit_runs_only_its_own_jobs(touched):
    # the fan-out: a new flux limit's jobs read the backgrounds the others read (rule
    # simulate_background, kept files), so no other flux limit's job and no background reruns
    files = rerun(touched, {"flux_limits_jy": [0.5, 1.0, 0.3]})
    simulated = {f for f, rule in files.items() if rule in ("simulate_chunk", "simulate_background")}
    assert simulated and all(f.startswith(("results/patches/power/", "results/patches/fit/")) and "/300mJy/" in f for f in simulated)
    assert len(simulated) == 2 * (3 + 3)  # per channel: power 2 + 1 chunks, fit 2 + 1 (test.yaml, chunks of 5)
    assert {"table1", "table3", "table5"} <= rules(files)


def test_flux_range_reaches_counts_models_and_known_answer(touched):
    files = rerun(touched, {"source_counts": {"s_max_jy": 20.0}})
    assert {"counts_model", "simulate_chunk", "simulate_source_counts", "counts_check", "table4"} <= rules(files)
    # the power law of the known answer is cut at s_max too: every one of its jobs reruns
    powerlaw = [f for f in plan(touched) if f.startswith("results/checks/powerlaw/")]
    assert powerlaw and set(powerlaw) <= set(files)
    assert "powerlaw_check" in rules(files)
    assert not [f for f in files if "/gaussian/" in f]


def test_foreground_key_does_not_rerun_the_gaussian_set(touched):
    files = rerun(touched, {"foregrounds": {"components": {"dust": {"contrast": 0.6}}}})
    assert {"foreground_calibration", "foreground_pool", "simulate_chunk", "simulate_powerlaw", "powerlaw_check"} <= rules(files)
    assert not [f for f in files if "/gaussian/" in f]
    assert not {"counts_model", "optimal_scales", "noise_check", "rms_pool", "hit_map"} & rules(files)
    assert not {"simulate_source_counts", "counts_check"} & rules(files)  # source-only maps


def test_scan_of_one_channel_reruns_its_noise_not_the_scales(touched):
    horns = [{"name": "LFI-18", "ring_radius_deg": 87.0, "phase_deg": 2.46, "detectors": 2}]
    files = rerun(touched, {"instrument": {"70GHz": {"scan": {"sample_rate_hz": 78.8, "horns": horns}}}})
    assert "results/noise/70GHz_rms_pool.npz" in files
    assert "results/noise/100GHz_rms_pool.npz" not in files
    assert not {"optimal_scales", "counts_model", "cmb_spectrum", "hit_map"} & rules(files)
    assert not [f for f in files if "/100GHz/" in f and f.startswith("results/patches/")]


def test_beam_reaches_the_scales(touched):
    files = rerun(touched, {"instrument": {"70GHz": {"fwhm_arcmin": 13.0}}})
    assert "results/scales/70GHz.json" in files and "results/scales/100GHz.json" not in files
    assert not {"counts_model", "rms_pool"} & rules(files)


def test_tests_block_and_estimator_rerun_only_their_tables(touched):
    # Table 1 and what reads it (Figure 2, Table 1 explained, the summary), nothing simulated
    assert rules(rerun(touched, {"tests": {"significance": 0.1}})) == {"table1", "table1_explained", "fig2", "summary", "report_pages"}
    # the intervals' confidence: Table 1, Figure 2's bands and the summary's text (their own params), nothing simulated
    assert rules(rerun(touched, {"tests": {"confidence": 0.9}})) == {"table1", "table1_explained", "fig2", "summary", "report_pages"}
    estimator = rerun(touched, {"cumulant_fit": {"estimator": "noise_only"}})
    assert rules(estimator) == {"table3", "table4", "table5", "fig3", "summary", "report_pages"}


def test_noise_model_reruns_every_simulation(touched):
    files = rerun(touched, {"noise": {"model": "uniform"}})
    patches = [f for f in plan(touched) if f.startswith(("results/patches/", "results/checks/powerlaw/"))]
    assert set(patches) <= set(files)
    assert not {"optimal_scales", "counts_model", "simulate_source_counts", "counts_check"} & rules(files)


def test_known_answer_keys_rerun_only_what_uses_them(touched):
    # the tolerance judges the simulated rows: no simulation reruns (verify's report holds it too)
    assert rules(rerun(touched, {"powerlaw_check": {"tolerance_errors": 2.0}})) == {
        "powerlaw_check",
        "verify_report",
        "summary",
        "report_pages",
    }
    # verify's own tolerance: its report and the summary only
    assert rules(rerun(touched, {"verify": {"tolerance_errors": 3.0}})) == {"verify_report", "summary", "report_pages"}
    # the amplitude changes the sky of every job of the check, and nothing else
    assert rules(rerun(touched, {"powerlaw_check": {"amplitude": 25.0}})) == {
        "simulate_powerlaw",
        "powerlaw_check",
        "verify_report",
        "summary",
        "report_pages",
    }
    # one more flux limit: one more job per channel and zone; the jobs there are stay
    files = rerun(touched, {"powerlaw_check": {"flux_limits_jy": [1.0, 0.7, 0.5]}})
    assert {f for f, rule in files.items() if rule == "simulate_powerlaw"} == {
        f"results/checks/powerlaw/{ch}/500mJy/{zone}.parquet" for ch in ("70GHz", "100GHz") for zone in ("high", "low")
    }


def test_reported_flux_limits_rerun_their_checks_and_tables(touched):
    # counts_check's flux limits are also drawn by simulate_source_counts (the union with table4's)
    files = rerun(touched, {"reporting": {"flux_limits_jy": [1.0, 0.5, 0.2]}})
    assert {"simulate_source_counts", "counts_check", "table4"} <= rules(files)
    assert not {"simulate_chunk", "simulate_powerlaw", "powerlaw_check", "counts_model"} & rules(files)
    # the Markdown rows of Table 4's model separation: table4 alone, no simulation
    files = rerun(touched, {"reporting": {"separation_flux_limits_jy": [1.0]}})  # test.yaml's: [1.0, 0.5]
    assert "table4" in rules(files)
    assert not {"simulate_source_counts", "counts_check", "simulate_chunk", "simulate_powerlaw"} & rules(files)


def test_scripts_are_tracked_the_package_is_not(touched):
    script = touched / "workflow" / "scripts" / "table2.py"
    script.touch()  # an edited script: its rule reruns (Snakemake compares its mtime with the outputs')
    assert "table2" in rules(rerun(touched))
    snakemake(touched, "--touch", "--cores", "1")
    assert not rerun(touched)
    # src/psng is no input of any job and no script: editing it reruns nothing (see README)


def test_patch_border_reruns_the_simulations_not_the_patch_grid_products(touched):
    # patch.border_pixels (the pixels left out of the statistics) is in the simulation jobs'
    # params; the rules that use only the patch's grid (patch_geometry(): the spectrum, the
    # scales, the counts models, the pools and the foreground calibration) do not rerun
    files = rerun(touched, {"patch": {"border_pixels": 4}})
    assert {"simulate_chunk", "simulate_background"} <= rules(files)
    grid_only = {"cmb_spectrum", "optimal_scales", "counts_model", "hit_map", "rms_pool", "foreground_calibration", "foreground_pool"}
    assert not grid_only & rules(files)
