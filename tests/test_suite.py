"""The suite's two selections (pyproject.toml's pytest options, README "Install, run, test"): `pytest -q`
leaves out the tests marked slow or workflow, `pytest -q -m ""` (CI, .ci/run) runs every test, and a
marker that is not registered is an error (so a misspelt `@pytest.mark.slwo` cannot put a slow test in
the fast suite)."""

import os
import shutil
import subprocess
import sys

from .conftest import REPO

MADE_UP_TESTS = """
import pytest

def test_plain():
    pass

@pytest.mark.slow
def test_slow():
    pass

@pytest.mark.workflow
def test_workflow():
    pass
"""


def run_pytest(work, *args):
    """pytest in ``work`` with its pyproject.toml's options only (none from the environment)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_ADDOPTS"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *args]
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True, env=env)
    return proc.returncode, proc.stdout + proc.stderr


def test_the_default_is_the_fast_suite_and_an_empty_mark_expression_runs_all(tmp_path):
    """Three made-up tests (plain, slow, workflow) under this project's pytest options: the
    default runs the plain one, the CI command all three; an unregistered marker fails the run."""
    shutil.copy(REPO / "pyproject.toml", tmp_path)
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_made_up.py").write_text(MADE_UP_TESTS)
    rc, out = run_pytest(tmp_path, "-rA")
    assert rc == 0 and "1 passed, 2 deselected" in out and "PASSED tests/test_made_up.py::test_plain" in out, out
    rc, out = run_pytest(tmp_path, "-m", "")
    assert rc == 0 and "3 passed" in out and "deselected" not in out, out
    (tmp_path / "tests" / "test_typo.py").write_text("import pytest\n\n\n@pytest.mark.slwo\ndef test_typo():\n    pass\n")
    rc, out = run_pytest(tmp_path)
    assert rc != 0 and "'slwo' not found in `markers`" in out, out
