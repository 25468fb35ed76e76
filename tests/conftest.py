"""Shared fixtures: the paper's patch, its CAMB spectrum, optimal scales and counts; the workflow's run on
config/test.yaml (test_config_run)."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from decimal import Decimal
from pathlib import Path

import numpy as np
import pytest

from psng.config.models import sky_inputs_of
from psng.config.schema import load, validate
from psng.flatsky import FlatPatch
from psng.simulation.inputs import SimJob
from psng.simulation.simulate import simulate_chunk
from psng.sky.spectra import camb_lensed_tt

REPO = Path(__file__).resolve().parents[1]

# pytest.approx's default ABSOLUTE tolerance is 1e-12, and it applies even with rel= given (the tolerance is
# max(rel * |expected|, abs)). This project's quantities are tiny (cumulants of Delta T/T maps are 1e-14 ... 1e-25),
# so `x == pytest.approx(1e-14, rel=0.01)` would pass for any x in [-1e-12, 1e-12]: a test that cannot fail.
# Default abs is 0 for the whole suite: tolerance is relative unless a test gives an explicit abs= sized to its
# quantity's scale (needed when the expected value is 0). ApproxScalar.tolerance reads the class attribute;
# ApproxDecimal has its own. The classes are taken from what the public pytest.approx returns, not imported from
# their private module (pytest 9.0.3 has them in _pytest.python_api, 9.2.0 in _pytest.approx).
# tests/test_approx_tolerance.py fails if this override is not in effect.
ApproxScalar = type(pytest.approx(1.0))
ApproxDecimal = type(pytest.approx(Decimal(1)))
ApproxScalar.DEFAULT_ABSOLUTE_TOLERANCE = 0.0
ApproxDecimal.DEFAULT_ABSOLUTE_TOLERANCE = Decimal(0)


def copy_workflow(dest: Path) -> Path:
    """A runnable copy of the workflow (Snakefile, rules, configs, data, profiles, envs) in ``dest``."""
    for name in ("Snakefile", "workflow", "config", "data", "profiles", "envs"):
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy)(src, dest / name)
    return dest


def snakemake_test_config(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    """``snakemake --configfile config/test.yaml ARGS`` in ``workdir``; fails the test, with the end of its
    output, where it fails."""
    cmd = [sys.executable, "-m", "snakemake", "--configfile", "config/test.yaml", *args]
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


@pytest.fixture(scope="session")
def test_config_run(tmp_path_factory):
    """A copy of the workflow after ``snakemake --cores 2 --configfile config/test.yaml`` (every output of
    ``all``), made once for the session: every test that reads that run's outputs reads this one. A test
    that changes files works on a copy (``shutil.copytree(test_config_run, dest, symlinks=True)``)."""
    work = copy_workflow(tmp_path_factory.mktemp("test_config_run"))
    snakemake_test_config(work, "--cores", "2")
    return work


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def paper_config():
    return validate(load(REPO / "config" / "config.yaml"))


@pytest.fixture(scope="session")
def patch(paper_config):
    return FlatPatch.from_config(paper_config["patch"])


@pytest.fixture(scope="session")
def cl(paper_config, patch):
    """Lensed TT C_l of the paper's cosmology to the corner of the patch grid (CAMB, ~6 s)."""
    return camb_lensed_tt(paper_config["cosmology"], math.ceil(patch.ell_max) + 10)


def simulate(setup, patch, sim_set, case, patches, zone="high", seed=11, half_sky_size=None, **kw):
    """:func:`psng.simulation.simulate.simulate_chunk` of a ``(channel, sky)`` setup, as a DataFrame;
    ``kw``: fields of the SkyInputs to replace (``counts``, ``foregrounds``) and the keywords
    of simulate_chunk (``daubechies``)."""
    from dataclasses import replace

    channel, sky = setup
    fields = {k: kw.pop(k) for k in ("counts", "foregrounds", "noise") if k in kw}
    job = SimJob(sim_set, case, zone, patches, half_sky_size)
    return simulate_chunk(job, channel, patch, replace(sky, **fields), seed, **kw).to_pandas()


@pytest.fixture(scope="session")
def setup70(paper_config, patch, cl):
    return sky_inputs_of(paper_config, "70GHz", cl, root=REPO)  # (Channel, SkyInputs)


@pytest.fixture(scope="session")
def setup100(paper_config, patch, cl):
    return sky_inputs_of(paper_config, "100GHz", cl, root=REPO)


def sem(values):
    values = np.asarray(values, dtype=float)
    return values.std(ddof=1) / np.sqrt(values.size)
