"""config/cluster.yaml (the 10x Monte Carlo) and profiles/slurm: the config is valid and planned
by Snakemake (a dry run) into the simulate_chunk jobs its sets and chunk_size make; the profile
sizes every rule, and a site's --default-resources keeps those sizes.  .ci/slurm runs the
workflow on a real Slurm."""

import importlib.util
import math
import re
import subprocess
import sys

import pytest
import yaml

from psng.config.plan import cases_of, patch_counts
from psng.config.schema import load, merge, validate
from psng.labels import NOISE_ZONES

from .conftest import REPO, copy_workflow


@pytest.fixture(scope="module")
def cluster_config():
    return merge(load(REPO / "config" / "config.yaml"), load(REPO / "config" / "cluster.yaml"))


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    work = tmp_path_factory.mktemp("cluster")
    copy_workflow(work)
    return work


def snakemake(workdir, *args, stdout_only=False):
    proc = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=workdir, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout if stdout_only else proc.stdout + proc.stderr


def test_cluster_config_is_ten_times_the_paper(cluster_config):
    validate(cluster_config)
    paper = load(REPO / "config" / "config.yaml")
    for sim_set in ("gaussian", "power", "fit"):
        for zone in NOISE_ZONES:
            assert patch_counts(cluster_config, sim_set)[zone] == 10 * patch_counts(paper, sim_set)[zone]
    assert cluster_config["sets"]["fit"]["high"] == paper["sets"]["fit"]["high"]  # a half sky's size stays
    for key in ("seed", "flux_limits_jy", "channels", "tests", "noise", "powerlaw_check"):
        assert cluster_config[key] == paper[key]
    # the full-sky Monte Carlo at the paper's 1000 realisations per case, at the paper's other settings
    assert cluster_config["sphere"]["skies"] == 1000
    assert {k: v for k, v in cluster_config["sphere"].items() if k != "skies"} == {k: v for k, v in paper["sphere"].items() if k != "skies"}


def expected_chunks(config):
    return sum(
        math.ceil(patch_counts(config, sim_set)[zone] / config["chunk_size"])
        for sim_set in ("gaussian", "power", "fit")
        for _ in config["channels"]
        for _ in cases_of(config, sim_set)
        for zone in NOISE_ZONES
    )


def test_dry_run_plans_the_chunks(cluster_config, workdir):
    out = snakemake(workdir, "-n", "--quiet", "rules", "--configfile", "config/cluster.yaml")
    counts = dict(re.findall(r"^(\w+)\s+(\d+)\s*$", out, flags=re.M))
    n = expected_chunks(cluster_config)
    # 2 channels x (gaussian 1 + power 11 + fit 10 cases) x 2 zones, one chunk each (<= 8400 patches)
    assert n == 2 * (1 + 11 + 10) * 2 == 88
    assert int(counts["simulate_chunk"]) == n
    # the power and fit sets' backgrounds: 2 sets x 2 channels x 2 zones, one chunk each
    assert int(counts["simulate_background"]) == 2 * 2 * 2
    assert int(counts["total"]) > n


@pytest.mark.slow
def test_dry_run_plans_the_full_sky_monte_carlo(cluster_config, workdir):
    """The sphere target at the cluster size: one sphere_sky job per channel and sky (2 x 1000)."""
    out = snakemake(workdir, "sphere", "-n", "--quiet", "rules", "--configfile", "config/cluster.yaml")
    counts = dict(re.findall(r"^(\w+)\s+(\d+)\s*$", out, flags=re.M))
    assert int(counts["sphere_sky"]) == len(cluster_config["channels"]) * 1000
    assert int(counts["sphere_noise"]) == int(counts["sphere_scales"]) == len(cluster_config["channels"])


def test_profile_sizes_every_rule(workdir):
    # every rule that runs something; the aggregate targets (Snakefile) only name files
    rules = set(snakemake(workdir, "--list-rules", stdout_only=True).split()) - {"all", "tables", "figures", "checks", "maps", "sphere"}
    profile = yaml.safe_load((REPO / "profiles" / "slurm" / "config.yaml").read_text())
    assert "slurm_partition" not in profile.get("default-resources", {})  # the cluster's default partition
    assert profile["slurm-status-command"] == "squeue"  # works without accounting (sacct exits 1 there)
    assert set(profile["set-resources"]) == rules, "a rule is missing from (or unknown to) set-resources"
    for rule, res in profile["set-resources"].items():
        assert {"mem_mb", "runtime"} <= set(res), rule


@pytest.mark.skipif(importlib.util.find_spec("snakemake_executor_plugin_slurm") is None, reason="no Slurm executor plugin")
def test_site_default_resources_keep_the_rule_sizes(workdir):
    out = snakemake(
        workdir, "-n", "--profile", "profiles/slurm", "--configfile", "config/cluster.yaml", "--default-resources", "slurm_partition=site"
    )
    sizes = yaml.safe_load((REPO / "profiles" / "slurm" / "config.yaml").read_text())["set-resources"]
    jobs = re.findall(r"^rule (\w+):\n(?:    .*\n)*?    resources: (.*)$", out, flags=re.M)
    # only for a config with maps, or for the target sphere
    map_rules = {r for r in sizes if r.startswith(("map_", "sphere_")) or r == "pixel_window"}
    # verify is not part of all (it fails the run where a check does; `snakemake verify`)
    assert {rule for rule, _ in jobs} == set(sizes) - map_rules - {"verify"} | {"all"}
    for rule, res in jobs:
        if rule == "all":
            continue
        assert "slurm_partition=site" in res and re.search(rf"\bruntime={sizes[rule]['runtime']}(,|$)", res), (rule, res)
        mem = sizes[rule]["mem_mb"]
        assert (f"mem_mb={mem}," if isinstance(mem, int) else "mem_mb=<TBD>") in res, (rule, res)  # TBD: of the input size
