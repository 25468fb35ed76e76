"""The target sphere in the workflow (workflow/rules/sphere.smk), by Snakemake's dry run: its
jobs fan out over channel x sky, it is not part of `all`, and its summary (results/sphere/summary.md)
is results/summary.md's with the flat-vs-sphere section, which results/summary.md never has."""

import re
import subprocess
import sys

import pytest

from psng.config.schema import load, validate

from .conftest import REPO, copy_workflow


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    work = tmp_path_factory.mktemp("sphere")
    copy_workflow(work)
    return work


def dry_run(workdir, *args):
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--cores", "2", *args, "--configfile", "config/test.yaml"],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def job_counts(out):
    return {k: int(v) for k, v in re.findall(r"^(\w+)\s+(\d+)\s*$", out, flags=re.M)}


def test_the_sphere_target_fans_out_over_channels_and_skies(workdir):
    """One sphere_sky job per channel and sky of config/test.yaml, one noise map and one set of
    scales per channel, one spectrum and one pixel window for the nside; the sphere's summary
    has the sphere section as an input, and results/summary.md is not its target."""
    config = validate(load(REPO / "config" / "test.yaml"))
    out = dry_run(workdir, "sphere")
    counts = job_counts(out)
    channels = len(config["channels"])
    assert counts["sphere_sky"] == channels * config["sphere"]["skies"]
    assert counts["sphere_noise"] == counts["sphere_scales"] == channels
    assert counts["sphere_spectrum"] == counts["pixel_window"] == 1
    assert counts["sphere_tables"] == counts["sphere_comparison"] == counts["sphere_summary"] == 1
    assert "summary" not in counts
    summary_job = re.search(r"rule sphere_summary:\n(?:    .*\n)*?    input: (.*)\n", out)
    assert summary_job and "results/sphere/comparison.md" in summary_job.group(1)
    sky_files = re.findall(r"output: (results/sphere/patches/\S+\.parquet)", out)
    assert sorted(sky_files) == sorted(
        f"results/sphere/patches/{ch}/nside{config['sphere']['nside']}/sky{k:04d}.parquet"
        for ch in config["channels"]
        for k in range(config["sphere"]["skies"])
    )


def test_the_default_target_has_no_sphere_job(workdir):
    """`snakemake` (all) plans no job of the sphere and a summary without its section; with the
    target sphere beside it, results/summary.md's inputs are the same (the section is the sphere's summary's)."""
    out = dry_run(workdir)
    assert not any(rule.startswith("sphere") for rule in job_counts(out))
    assert "results/sphere/comparison.md" not in out
    summary_inputs = re.compile(r"rule summary:\n(?:    .*\n)*?    input: (.*)\n")
    both = dry_run(workdir, "all", "sphere")
    assert summary_inputs.search(both).group(1) == summary_inputs.search(out).group(1)
