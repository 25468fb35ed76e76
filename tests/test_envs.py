"""The job environment in step with pyproject.toml: envs/psng.yaml holds exactly the runtime
dependencies (conda-forge names, the same version bounds) and installs psng itself
(envs/psng.post-deploy.sh); envs/requirements.lock.txt pins every runtime dependency, the [report]
extra (`snakemake --report`) and what they need in turn.

`python tests/test_envs.py > envs/requirements.lock.txt` rewrites the lock from the installed
packages (pip's names and versions)."""

import platform
import re
import sys
from importlib import metadata
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

REPO = Path(__file__).resolve().parents[1]
ENV = REPO / "envs" / "psng.yaml"
LOCK = REPO / "envs" / "requirements.lock.txt"
# PyPI name -> conda-forge name, where they differ (compared after PEP 503 normalisation)
CONDA_NAMES = {"duckdb": "python-duckdb", "pywavelets": "pywavelets", "pyyaml": "pyyaml"}
# in the conda env only: the interpreter, and what installs psng into it
CONDA_TOOLING = {"python", "pip", "setuptools", "c-compiler"}
DEV_TOOLS = {"pytest", "duckdb", "python-duckdb", "ruff", "snakefmt", "pytest-benchmark"}


def pyproject():
    with open(REPO / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["project"]


def runtime_requirements():
    return [Requirement(r) for r in pyproject()["dependencies"]]


def locked_requirements():
    """What the lock covers: the runtime dependencies and the [report] extra (`snakemake --report`,
    run by the launching interpreter, not by jobs)."""
    return runtime_requirements() + [Requirement(r) for r in pyproject()["optional-dependencies"]["report"]]


def conda_specs():
    """{conda name: version specifier} of envs/psng.yaml."""
    env = yaml.safe_load(ENV.read_text())
    specs = {}
    for dep in env["dependencies"]:
        assert isinstance(dep, str), f"{ENV.name}: no pip section ({dep!r}): psng is installed by psng.post-deploy.sh"
        name, spec = re.fullmatch(r"([A-Za-z0-9_.-]+)\s*(.*)", dep).groups()
        specs[name.lower()] = spec.replace(" ", "")
    return specs


def lock_pins():
    """{normalised name: version} of envs/requirements.lock.txt."""
    pins = {}
    for line in LOCK.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)==([A-Za-z0-9_.+!-]+)", line)
        assert match, f"{LOCK.name}: not an exact pin: {line!r}"
        pins[canonicalize_name(match.group(1))] = match.group(2)
    return pins


def applies(req: Requirement, extras=()) -> bool:
    """Whether ``req`` (a requirement of a package installed with ``extras``) is needed here."""
    return req.marker is None or any(req.marker.evaluate({"extra": extra}) for extra in ("", *extras))


def closure(requirements):
    """{normalised name: (name, installed version)} of ``requirements`` and all they need, extras included."""
    seen, done, todo = {}, set(), [r for r in requirements if applies(r)]
    while todo:
        req = todo.pop()
        key = canonicalize_name(req.name)
        extras = tuple(sorted(canonicalize_name(e) for e in req.extras))
        if (key, extras) in done:
            continue
        done.add((key, extras))
        dist = metadata.distribution(req.name)
        seen[key] = (dist.metadata["Name"], dist.version)
        todo += [r for r in map(Requirement, dist.requires or []) if applies(r, extras)]
    return seen


def lock_text() -> str:
    head = [
        "# Exact versions of psng's runtime dependencies (pyproject.toml [project] dependencies), of its",
        "# [report] extra (snakemake --report) and of everything they need, as installed where the tests",
        f"# passed: Python {platform.python_version()}, {sys.platform} {platform.machine()}.",
        "#   python -m venv .venv && . .venv/bin/activate",
        "#   pip install -r envs/requirements.lock.txt && pip install --no-deps -e .",
        "# Regenerate: python tests/test_envs.py > envs/requirements.lock.txt",
    ]
    pins = [f"{name}=={version}" for _, (name, version) in sorted(closure(locked_requirements()).items())]
    return "\n".join(head + pins) + "\n"


def test_env_has_the_runtime_dependencies_and_nothing_else():
    specs = conda_specs()
    expected = {CONDA_NAMES.get(canonicalize_name(r.name), canonicalize_name(r.name)): str(r.specifier) for r in runtime_requirements()}
    assert set(specs) - CONDA_TOOLING == set(expected), "envs/psng.yaml and pyproject.toml list different packages"
    for name, spec in expected.items():
        assert specs[name] == spec.replace(" ", ""), f"{name}: {specs[name]!r} in envs/psng.yaml, {spec!r} in pyproject.toml"
    assert not DEV_TOOLS & set(specs), "test and lint tools belong in pyproject's [test] and [lint] extras"
    assert specs["python"] == pyproject()["requires-python"]


def test_dev_tools_are_extras():
    optional = pyproject()["optional-dependencies"]
    extras = {canonicalize_name(Requirement(r).name) for extra in ("test", "lint") for r in optional[extra]}
    assert {"pytest", "duckdb", "ruff", "snakefmt"} <= extras
    assert not extras & {canonicalize_name(r.name) for r in runtime_requirements()}


def test_env_installs_psng_itself():
    deploy = ENV.with_name("psng.post-deploy.sh")  # Snakemake runs <env>.post-deploy.sh after creating <env>.yaml
    text = deploy.read_text()
    assert text.startswith("#!")
    assert re.search(r"pip install .*--no-deps.*(-e|--editable) \.$", text, flags=re.M)
    assert "setuptools" in conda_specs()  # --no-build-isolation builds with the env's setuptools


def test_every_rule_runs_in_the_env():
    for rules in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        text = rules.read_text()
        n_rules = len(re.findall(r"^rule \w+:", text, flags=re.M))
        envs = re.findall(r"^    conda:\n        \"([^\"]+)\"", text, flags=re.M)
        assert len(envs) == n_rules, f"{rules.name}: {n_rules} rules, {len(envs)} conda directives"
        for env in envs:
            assert (rules.parent / env).resolve() == ENV


def test_lock_pins_every_runtime_dependency():
    pins = lock_pins()
    for req in locked_requirements():
        key = canonicalize_name(req.name)
        assert key in pins, f"{req.name} is not pinned in {LOCK.name}"
        assert req.specifier.contains(Version(pins[key]), prereleases=True), f"{req.name}=={pins[key]} violates {req.specifier}"
    assert "pygments" in pins  # what snakemake[reports] adds: `snakemake --report` needs it
    assert "psng" not in pins
    assert not DEV_TOOLS & set(pins), "test and lint tools are not runtime dependencies"


def test_lock_is_closed():
    """Whatever a pinned package needs is pinned too (checked for the packages installed here at
    their pinned version: their metadata lists what they need)."""
    pins = lock_pins()
    checked = 0
    for key, version in pins.items():
        try:
            dist = metadata.distribution(key)
        except metadata.PackageNotFoundError:
            continue
        if canonicalize_name(dist.metadata["Name"]) != key or dist.version != version:
            continue
        checked += 1
        for req in map(Requirement, dist.requires or []):
            if applies(req):
                dep = canonicalize_name(req.name)
                assert dep in pins, f"{key}=={version} needs {req}, not pinned in {LOCK.name}"
                assert req.specifier.contains(Version(pins[dep]), prereleases=True), f"{key} needs {req}; pinned {pins[dep]}"
    if not checked:
        pytest.skip(f"no package of {LOCK.name} is installed at its pinned version")


if __name__ == "__main__":
    sys.stdout.write(lock_text())
