"""The API's documentation stays true: docs/api.md is what docs/api.py generates from the package
now, and every public function, method and dataclass of the modules whose docstrings follow numpydoc
has its ``Parameters`` (each parameter named), ``Returns`` and, where its own code raises,
``Raises`` section.  The docstring checker is also run on made-up functions without them, so that
a checker that finds nothing is seen to be able to find something."""

import ast
import dataclasses
import functools
import importlib
import importlib.util
import inspect
import re
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REGENERATE = "PYTHONPATH=src python docs/api.py > docs/api.md"

#: The modules whose public API has numpydoc docstrings with units (issue #24; the others follow).
NUMPYDOC_MODULES = (
    "psng.flatsky",
    "psng.units",
    "psng.seeds",
    "psng.labels",
    "psng.paper",
    "psng.integrity",
    "psng.filters.wavelets",
    "psng.filters.statistics",
    "psng.theory",
    "psng.analysis.power",
    "psng.sky.counts",
    "psng.sky.spectra",
    "psng.sky.instrument",
    "psng.sky.sources",
    "psng.sky.noise",
    "psng.sky.counts_calibration",
    "psng.sky.foregrounds",
    "psng.sky.scanning",
    "psng.sky.rms_pool",
    "psng.sky.foreground_calibration",
    "psng.analysis.validation",
    "psng.sphere.healpix",
    "psng.sphere.fitsio",
    "psng.sphere.windows",
    "psng.sphere.checks",
    "psng.sphere.maps",
    "psng.sphere.null",
    "psng.sphere.synthetic",
    "psng.sphere.map_jobs",
    "psng.sphere.foregrounds",
    "psng.sphere.noise",
    "psng.sphere.regions",
    "psng.sphere.montecarlo",
    "psng.sphere.tables",
    "psng.sphere.jobs",
    "psng.outputs.map_figure",
    "psng.simulation.inputs",
    "psng.simulation.products",
    "psng.simulation.simulate",
    "psng.simulation.jobs",
    "psng.simulation.background",
    "psng.simulation.examples",
    "psng.config.schema",
    "psng.config.plan",
    "psng.config.models",
)


def api_generator():
    spec = importlib.util.spec_from_file_location("psng_docs_api", REPO / "docs" / "api.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_api_page_is_generated_and_current():
    """docs/api.md equals a fresh run of docs/api.py: the page says what the package holds now."""
    page = (REPO / "docs" / "api.md").read_text()
    assert REGENERATE in page, "docs/api.md's header must say how to regenerate it"
    fresh = api_generator().api_markdown()
    assert page == fresh, f"docs/api.md is out of date: regenerate it with `{REGENERATE}`"


def test_api_page_lists_every_module_and_public_name():
    """Every module of the package and every name of its ``__all__`` is on the page, and nothing
    depends on the machine that wrote it (no absolute path, no memory address)."""
    generator = api_generator()
    page = generator.api_markdown()
    names = generator.module_names()
    assert {"psng", "psng.flatsky", "psng.sky.foregrounds", "psng.sphere.maps", "psng.config.plan"} <= set(names)
    for name in names:
        assert f"## `{name}`" in page
        for item in getattr(importlib.import_module(name), "__all__", ()):
            assert re.search(rf"`\.?{re.escape(item)}[(`]", page), f"{name}.{item} is not on the page"
    assert str(REPO) not in page and not re.search(r"0x[0-9a-f]{6,}", page)


def section(doc: str, title: str) -> str | None:
    """The body of numpydoc section ``title`` of a cleaned docstring (None if it has none)."""
    m = re.search(rf"^{title}\n-{{3,}}\n(.*?)(?=^\S[^\n]*\n-{{3,}}\n|\Z)", doc, flags=re.M | re.S)
    return None if m is None else m.group(1)


def documented_names(parameters: str) -> set[str]:
    """The names a Parameters section documents: ``name : type`` lines (``a, b : float`` for two)."""
    out = set()
    for line in parameters.splitlines():
        if line and not line[0].isspace():
            out |= {n.strip().lstrip("*") for n in line.split(" : ")[0].split(",")}
    return out


def raises_itself(func) -> bool:
    """Whether the function's own code (not the functions it calls) has a ``raise`` statement."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError):
        return False
    return any(isinstance(node, ast.Raise) for node in ast.walk(tree))


def docstring_problems(func, name: str, *, parameters=None, returns: bool | None = None, raises: bool | None = None) -> list[str]:
    """What ``func``'s docstring lacks, one line each (empty: complete).  By default the
    parameters are the signature's (less self, cls, *args, **kwargs), a Returns section is due
    unless the return annotation is None, and a Raises section where the code raises."""
    func = inspect.unwrap(func)
    doc = inspect.cleandoc(func.__doc__ or "")
    if not doc:
        return [f"{name}: no docstring"]
    problems = []
    if "\n" in doc and doc.split("\n")[1].strip():
        problems.append(f"{name}: the summary is not one line")
    if parameters is None:
        sig = inspect.signature(func)
        parameters = [
            p.name for p in sig.parameters.values() if p.name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        ]
        if returns is None:
            returns = sig.return_annotation not in (None, "None")
    if raises is None:
        raises = raises_itself(func)
    if parameters:
        body = section(doc, "Parameters")
        if body is None:
            problems.append(f"{name}: no Parameters section")
        else:
            missing = set(parameters) - documented_names(body)
            if missing:
                problems.append(f"{name}: Parameters does not name {sorted(missing)}")
    if returns and section(doc, "Returns") is None:
        problems.append(f"{name}: no Returns section")
    if raises and section(doc, "Raises") is None:
        problems.append(f"{name}: raises, but no Raises section")
    return problems


def class_problems(cls, name: str) -> list[str]:
    """A dataclass documents its fields as Parameters (and Raises where ``__post_init__`` raises);
    each public method (``__call__`` too) is checked as a function, each property has a docstring."""
    problems = []
    if dataclasses.is_dataclass(cls):
        fields = [f.name for f in dataclasses.fields(cls) if f.init]
        post_init = vars(cls).get("__post_init__")
        problems += docstring_problems(
            cls, name, parameters=fields, returns=False, raises=post_init is not None and raises_itself(post_init)
        )
    elif not inspect.cleandoc(cls.__doc__ or ""):
        problems.append(f"{name}: no docstring")
    for attr, member in vars(cls).items():
        if attr.startswith("_") and attr != "__call__":
            continue
        if isinstance(member, (property, functools.cached_property)):
            doc = inspect.cleandoc(member.__doc__ or "")
            if not doc:
                problems.append(f"{name}.{attr}: property without a docstring")
            elif "\n" in doc and doc.split("\n")[1].strip():
                problems.append(f"{name}.{attr}: the summary is not one line")
        elif isinstance(member, (classmethod, staticmethod)) or inspect.isfunction(member):
            problems += docstring_problems(getattr(member, "__func__", member), f"{name}.{attr}")
    return problems


def public_api(module) -> list[tuple[str, object]]:
    """The module's public functions and classes: the callables of ``__all__``, and every
    function defined here whose name has no leading underscore (public, listed or not)."""
    out = {n: getattr(module, n) for n in getattr(module, "__all__", ()) if callable(getattr(module, n))}
    for n, obj in vars(module).items():
        if inspect.isfunction(obj) and obj.__module__ == module.__name__ and not n.startswith("_"):
            out.setdefault(n, obj)
    return sorted(out.items())


@pytest.mark.parametrize("module_name", NUMPYDOC_MODULES)
def test_public_api_has_numpydoc_sections(module_name):
    """The module's docstring opens with a one-line summary, and each public function, method
    and dataclass of it has its Parameters (every parameter named), Returns and Raises sections
    (the units are the text's to say)."""
    module = importlib.import_module(module_name)
    doc = inspect.cleandoc(module.__doc__ or "")
    problems = [] if doc and not ("\n" in doc and doc.split("\n")[1].strip()) else [f"{module_name}: no one-line summary"]
    for name, obj in public_api(module):
        if inspect.isclass(obj):
            if obj.__module__ == module_name:  # a class imported from elsewhere is checked there
                problems += class_problems(obj, name)
        elif inspect.isfunction(inspect.unwrap(obj)):
            problems += docstring_problems(obj, name)
    assert not problems, "\n".join(problems)


def test_docstring_checker_finds_missing_sections():
    """The checker is not vacuous: made-up functions without the sections are caught, one
    with them passes."""

    def no_sections(flux_jy, frequency_ghz):
        """The temperature of a flux."""
        if flux_jy < 0:
            raise ValueError("negative flux")
        return flux_jy * frequency_ghz

    def one_missing(flux_jy, frequency_ghz) -> float:
        """The temperature of a flux.

        Parameters
        ----------
        flux_jy : float
            Flux density (Jy).

        Returns
        -------
        float
            Delta T / T.
        """
        return flux_jy * frequency_ghz

    def complete(flux_jy, frequency_ghz):
        """The temperature of a flux.

        Parameters
        ----------
        flux_jy, frequency_ghz : float
            Flux density (Jy) and frequency (GHz).

        Returns
        -------
        float
            Delta T / T.

        Raises
        ------
        ValueError
            If the flux is negative.
        """
        if flux_jy < 0:
            raise ValueError("negative flux")
        return flux_jy * frequency_ghz

    def writer(path) -> None:
        """Write a file.

        Parameters
        ----------
        path : str
            The file.
        """

    found = docstring_problems(no_sections, "no_sections")
    assert found == ["no_sections: no Parameters section", "no_sections: no Returns section", "no_sections: raises, but no Raises section"]
    assert docstring_problems(one_missing, "one_missing") == ["one_missing: Parameters does not name ['frequency_ghz']"]
    assert docstring_problems(complete, "complete") == []
    assert docstring_problems(writer, "writer") == []  # returns None: no Returns section due

    @dataclasses.dataclass(frozen=True)
    class Beam:
        """A beam.

        Parameters
        ----------
        fwhm_arcmin : float
            Full width at half maximum (arcmin).
        """

        fwhm_arcmin: float
        name: str = ""

        @property
        def gamma_arcmin(self) -> float:
            return self.fwhm_arcmin / 2.3548

    assert class_problems(Beam, "Beam") == ["Beam: Parameters does not name ['name']", "Beam.gamma_arcmin: property without a docstring"]
