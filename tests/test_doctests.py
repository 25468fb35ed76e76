"""The docstrings' Examples run and print what they say: one case per module of psng.

Every module of the package is collected (``pkgutil.walk_packages``, the private ``_moments``
extension aside) and its docstring examples are run by ``doctest`` with NORMALIZE_WHITESPACE and
ELLIPSIS, from the repository root (the examples that read ``data/paper/*.csv`` name them relative
to it).  A second test keeps the Examples of the public concepts listed in :data:`WITH_EXAMPLES`:
deleting one fails here, not silently.
"""

import doctest
import importlib
import inspect
import pkgutil
from pathlib import Path

import pytest

import psng

REPO = Path(__file__).resolve().parents[1]

OPTIONS = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS


def module_names() -> list[str]:
    """Every importable module of psng (the package first), the compiled extension and ``__main__`` modules aside."""
    names = ["psng"]
    for info in pkgutil.walk_packages(psng.__path__, prefix="psng."):
        if info.name.rsplit(".", 1)[-1] in ("_moments", "__main__"):
            continue
        names.append(info.name)
    return sorted(names)


#: The public concepts a user calls whose docstrings carry an Example that runs, by dotted name.
WITH_EXAMPLES = (
    "psng.units.arcmin_to_rad",
    "psng.units.rad_to_arcmin",
    "psng.units.dimensionless_frequency",
    "psng.units.flux_to_temperature_factor",
    "psng.units.jy_to_delta_t_over_t",
    "psng.seeds.label_key",
    "psng.seeds.stream",
    "psng.flatsky.FlatPatch",
    "psng.flatsky.inverse",
    "psng.flatsky.cl_on_grid",
    "psng.paper.paper_table_path",
    "psng.paper.read_paper_table",
    "psng.io.write_table",
    "psng.integrity.rm_fix",
    "psng.integrity.config_hash",
    "psng.integrity.load_npz",
    "psng.filters.wavelets.beam_sigma_arcmin",
    "psng.filters.wavelets.mhw_transfer",
    "psng.filters.wavelets.mhw_real",
    "psng.filters.wavelets.peak_ratio",
    "psng.filters.wavelets.optimal_scale",
    "psng.filters.wavelets.mixed_noise_variance",
    "psng.filters.statistics.crop_border",
    "psng.filters.statistics.moments",
    "psng.filters.statistics.moments_of_each",
    "psng.filters.statistics.from_moments",
    "psng.filters.statistics.cumulants",
    "psng.sky.counts.SourceCounts",
    "psng.sky.counts.SourceCounts.sample",
    "psng.sky.sources.draw_point_sources",
    "psng.sky.instrument.Channel",
    "psng.sky.noise.UniformNoise",
    "psng.sky.counts.to_json_dict",
    "psng.sky.spectra.read_cl",
    "psng.analysis.validation.filter_factor",
    "psng.analysis.power_prediction.predicted_statistic",
    "psng.sphere.regions.Regions",
    "psng.config.models.channel_models",
    "psng.config.plan.cases_of",
    "psng.config.plan.chunks",
    "psng.outputs.markdown.fmt",
    "psng.outputs.markdown.plus_minus",
    "psng.outputs.markdown.number_words",
    "psng.outputs.markdown.markdown_table",
    "psng.outputs.report.markdown_page",
    "psng.outputs.report.markdown_to_html",
    "psng.labels.mhw_label",
    "psng.labels.case_label",
    "psng.labels.case_flux_limit",
    "psng.labels.mhw_order",
    "psng.labels.table2_noise_row",
    "psng.analysis.power.threshold",
    "psng.analysis.power.thresholds",
    "psng.analysis.power.exceeds",
    "psng.analysis.power.binomial_interval",
    "psng.analysis.power.half_sky_critical_count",
    "psng.analysis.power.half_sky_detection",
    "psng.analysis.power.run_tests",
    "psng.sphere.healpix.lmax_of",
    "psng.sphere.healpix.nside_of",
    "psng.sphere.healpix.pixel_side_arcmin",
    "psng.sphere.windows.beam_window",
    "psng.sphere.filters.SphereKernel",
    "psng.sphere.fitsio.write_map",
    "psng.sphere.fitsio.read_map",
    "psng.config.schema.validate",
    "psng.sky.rms_pool.rms_from_hits",
    "psng.sky.scanning.zone_masks",
    "psng.config.schema.merge",
    "psng.simulation.products.dwt_levels",
    "psng.outputs.common.zone_mix",
)


@pytest.mark.parametrize("name", module_names())
def test_module_examples_run(name, monkeypatch):
    """Each example of the module prints what its docstring says (a failing example fails the
    module's case, with doctest's report of the first difference)."""
    monkeypatch.chdir(REPO)
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    for test in finder.find(module, name, module=module):
        runner.run(test)
    results = runner.summarize(verbose=False)
    assert results.failed == 0, f"{name}: {results.failed} of {results.attempted} examples failed (doctest's report above)"


def _resolve(dotted: str):
    """The object of a dotted name: the longest importable module prefix, then attributes."""
    parts = dotted.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr)
        return obj
    raise ImportError(dotted)


@pytest.mark.parametrize("dotted", WITH_EXAMPLES)
def test_public_concept_keeps_its_example(dotted):
    """The concept's own docstring has an ``Examples`` section with at least one ``>>>`` line, so
    that removing an example is a visible change (its output is checked by the test above)."""
    doc = inspect.getdoc(_resolve(dotted)) or ""
    assert "Examples\n--------" in doc and ">>> " in doc, f"{dotted}: its docstring lost its Examples section"


def test_examples_are_found_and_a_wrong_output_fails():
    """The machinery sees examples and fails a wrong one: a made-up docstring with a wrong
    output is reported as a failure (a runner that finds nothing would pass every module)."""

    def wrong():
        """>>> 1 + 1
        3
        """

    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    for test in doctest.DocTestFinder().find(wrong, "wrong", globs={}):
        runner.run(test, out=lambda text: None)
    assert runner.summarize(verbose=False) == (1, 1)
    found = [t for name in ("psng.units", "psng.sky.counts") for t in doctest.DocTestFinder().find(importlib.import_module(name))]
    assert sum(t.examples != [] for t in found) >= 2
