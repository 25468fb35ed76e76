"""The command lines (``python -m psng.config``, ``python -m psng.sphere``) and the files that users and
catalogues look for (LICENSE, CITATION.cff, .snakemake-workflow-catalog.yml)."""

import subprocess
import sys

import pytest
import yaml

from .conftest import REPO


def run(*args):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, cwd=REPO)


@pytest.mark.parametrize("module", ["psng.config", "psng.sphere"])
def test_help_is_argparse_plain_text(module):
    # --help answers (no traceback, no file named "--help"), and its text is for a terminal, not RST
    proc = run(module, "--help")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: python -m {module}"), proc.stdout
    assert "``" not in proc.stdout and ":func:" not in proc.stdout, proc.stdout


def test_config_cli_names_a_missing_file_and_checks_a_good_one():
    proc = run("psng.config", "config/does_not_exist.yaml")
    assert proc.returncode == 2 and "no such config file: config/does_not_exist.yaml" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    proc = run("psng.config", "config/test.yaml")
    assert proc.returncode == 0 and proc.stdout.startswith("valid: "), proc.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (["--powerlaw", "20,2.3"], "'20,2.3': expected A,ALPHA,S_LIM"),
        (["--powerlaw", "20,-2.3,1"], "'20,-2.3,1': expected A,ALPHA,S_LIM"),
        (["--channel", "99GHz"], "--channel 99GHz: not a channel of the configuration"),
        (["--nside", "1000"], "--nside 1000: not a power of 2"),
        (["--configfile", "config/does_not_exist.yaml"], "--configfile config/does_not_exist.yaml: no such file"),
    ],
)
def test_sphere_cli_refuses_a_bad_argument_by_name(tmp_path, args, message):
    # each refusal is argparse's usage error (exit 2) naming the value, before anything is computed or written
    out = tmp_path / "map.fits"
    proc = run("psng.sphere", str(out), *args)
    assert proc.returncode == 2 and message in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


def test_license_citation_and_catalog_files():
    # the license file is the one pyproject declares; the citation names the paper this reproduces
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert project["license"] == "MIT" and (REPO / "LICENSE").read_text().startswith("MIT License")
    cff = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["version"] == project["version"] and cff["license"] == "MIT"
    paper = cff["preferred-citation"]
    assert paper["year"] == 2006 and paper["authors"][0]["family-names"] == "Argüeso"
    assert any("astro-ph/0609348" in i["value"] for i in paper["identifiers"])
    catalog = yaml.safe_load((REPO / ".snakemake-workflow-catalog.yml").read_text())
    assert set(catalog["usage"]) == {"mandatory-flags", "software-stack-deployment", "report"}
    assert catalog["usage"]["software-stack-deployment"]["conda"] is True
