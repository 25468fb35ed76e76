"""Rerun triggers: each rule's `params:` holds only what its script uses, so a change of one
configuration key reruns only the jobs that depend on it.

A scratch copy of the workflow on config/test.yaml is made "complete" without computing anything:
every output is created empty and `snakemake --touch --forceall` records each job's parameters as a
run would. `snakemake --summary` with a second configuration file of overrides then gives, per output
file, whether its job would rerun (the "plan"), by the same rules as a real run (default --rerun-triggers).
The targets sphere and maps have their own copy, with two map entries."""

import csv
import io
import subprocess
import sys

import healpy as hp
import numpy as np
import pytest
import yaml

from psng.sphere.checks import MIN_NSIDE
from psng.sphere.fitsio import write_map
from psng.units import T_CMB_K

from .conftest import REPO, copy_workflow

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


def plan(workdir, overrides=None, targets=()):
    """{output file: (rule, True if it would be rebuilt)} of ``targets`` (default all) with the configuration ``overrides``."""
    rows = csv.DictReader(io.StringIO(snakemake(workdir, "--summary", *targets, overrides=overrides)), delimiter="\t")
    return {r["output_file"]: (r["rule"], r["plan"] != "no update") for r in rows}


def rerun(workdir, overrides=None, targets=()):
    return {f: rule for f, (rule, update) in plan(workdir, overrides, targets).items() if update}


def touch_all(work, targets=()):
    """Every output of ``targets`` created empty, and each job's parameters recorded as a run would."""
    for path in plan(work, targets=targets):
        (work / path).parent.mkdir(parents=True, exist_ok=True)
        (work / path).touch()
    snakemake(work, "--touch", "--forceall", "--cores", "1", *targets)
    assert not rerun(work, targets=targets), "the touched copy should be up to date"
    return work


@pytest.fixture(scope="module")
def touched(tmp_path_factory):
    work = tmp_path_factory.mktemp("params")
    copy_workflow(work)
    return touch_all(work)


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


# -- the targets beyond `all`: sphere and maps -------------------------------------------------

#: Two map entries (config maps) on the same file: the smallest nside the configuration takes,
#: a null of 4 skies in 2 jobs.
ENTRY = {"path": "data/maps/noise.fits", "units": "K_CMB", "channel": "70GHz", "flux_limit_jy": 1.0}
MAPS = {name: {**ENTRY, "null_realisations": 4, "realisations_per_job": 2} for name in ("a", "b")}
BEYOND = ("sphere", "maps")
#: The rules of the sphere's Monte Carlo before its tables (each sky, its noise, scales, C_l, window).
SPHERE_JOBS = {"pixel_window", "sphere_spectrum", "sphere_noise", "sphere_scales", "sphere_sky"}
#: The maps' known-answer report: one file over every map, so a change to any map reruns it.
VERIFY_MAPS = "results/checks/verify_maps.csv"
MAP_RULES = {"map_mask", "map_scales", "map_statistics", "map_null", "map_gaussianity", "map_cumulants", "map_figure"}


@pytest.fixture(scope="module")
def touched_beyond(tmp_path_factory):
    """The touched copy (as ``touched``) of the targets sphere and maps, config/test.yaml with :data:`MAPS`
    (a white-noise map: what the configuration's checks of a map take; the jobs never run)."""
    work = tmp_path_factory.mktemp("params_beyond")
    copy_workflow(work)
    noise = np.random.default_rng(1).normal(0.0, 100e-6 / T_CMB_K, hp.nside2npix(MIN_NSIDE))  # white, 100 uK_CMB
    write_map(work / "data" / "maps" / "noise.fits", noise)
    with open(work / "config" / "test.yaml", "a") as f:
        f.write(yaml.safe_dump({"maps": MAPS}))
    return touch_all(work, BEYOND)


def test_one_more_sphere_sky_runs_only_its_jobs_and_the_aggregates(touched_beyond):
    # each sky is one job per channel; the skies there are stay (the sky jobs read no `skies`)
    files = rerun(touched_beyond, {"sphere": {"skies": 3}}, BEYOND)
    skies = {f for f, rule in files.items() if rule == "sphere_sky"}
    assert skies == {f"results/sphere/patches/{ch}/nside1024/sky0002.parquet" for ch in ("70GHz", "100GHz")}
    assert rules(files) == {"sphere_sky", "sphere_tables", "sphere_comparison", "verify_sphere", "sphere_summary"}


def test_a_flat_only_key_reruns_no_sphere_or_map_job(touched_beyond):
    # patch.border_pixels reruns the flat simulations and tables: the sphere's comparison with
    # them and its summary follow, nothing that the sphere or a map simulates or filters
    files = rerun(touched_beyond, {"patch": {"border_pixels": 4}}, BEYOND)
    assert not (SPHERE_JOBS | {"sphere_tables"} | MAP_RULES) & rules(files)
    assert {"simulate_chunk", "table1", "sphere_comparison", "sphere_summary"} <= rules(files)


def test_one_map_entrys_key_reruns_only_that_map_and_what_reads_the_key(touched_beyond):
    # b_min_deg: the kept sky and what is filtered on it; not the scales (from the whole sky's noise)
    # (and the maps' known-answer report, one file over every map)
    files = rerun(touched_beyond, {"maps": {"a": {"b_min_deg": 25.0}}}, BEYOND)
    assert files.pop(VERIFY_MAPS) == "verify_maps"
    assert files and all(f.startswith("results/maps/a/") for f in files)
    assert rules(files) == MAP_RULES - {"map_scales"}


def test_a_key_of_the_null_only_reruns_no_mask_or_map_statistics(touched_beyond):
    # two more null skies: one more null job (realisations 4, 5); the two there are stay
    null = {"map_null", "map_gaussianity", "map_cumulants", "map_figure"}
    files = rerun(touched_beyond, {"maps": {"a": {"null_realisations": 6}}}, BEYOND)
    assert files.pop(VERIFY_MAPS) == "verify_maps"
    assert rules(files) == null
    assert {f for f, rule in files.items() if rule == "map_null"} == {"results/maps/a/null/chunk002.parquet"}
    # the null cut into other jobs: every null job, not the map's own
    files = rerun(touched_beyond, {"maps": {"a": {"realisations_per_job": 1}}}, BEYOND)
    assert files.pop(VERIFY_MAPS) == "verify_maps"
    assert rules(files) == null
    assert {f for f, rule in files.items() if rule == "map_null"} == {f"results/maps/a/null/chunk{c:03d}.parquet" for c in range(4)}


def test_no_rule_reads_the_command_line():
    # what a rule's inputs are is declared (the sphere's summary is its own file), never read from sys.argv
    texts = [p.read_text() for p in [REPO / "Snakefile", *(REPO / "workflow" / "rules").glob("*.smk")]]
    assert not [t for t in texts if "sys.argv" in t]
