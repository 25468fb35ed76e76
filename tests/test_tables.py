"""Tables 1-5 as written (psng.outputs.common, psng.outputs.table1 ... table5, figure3): the paper's
values beside ours, the page text that depends on the configuration taken from the caller, the
files' number format, and a table script run as a function of a stand-in snakemake object."""

import json
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from psng.flatsky import FlatPatch
from psng.labels import MHW_FILTERS, TEST_STATISTICS
from psng.outputs.common import fallback_reasons, paper_values, read_all, read_by_channel, save_table, zone_mix
from psng.outputs.figure3 import FIGURE3_FLUX_RANGE_JY, counts_model_label, figure3, figure3_ratios
from psng.outputs.markdown import number_words
from psng.outputs.table1 import table1_markdown
from psng.outputs.table2 import table2_frame
from psng.outputs.table3 import table3_markdown
from psng.sky.counts import power_law, to_json_dict
from psng.theory import powerlaw_k3, powerlaw_k4
from psng.units import flux_to_temperature_factor

from .conftest import REPO
from .test_scripts import load_script

INSTRUMENT = {"70GHz": {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0}, "30GHz": {"frequency_ghz": 30.0, "fwhm_arcmin": 33.0}}
NO_FALLBACK = {"counts_model": "paper_fit", "foreground_model": "paper_table2", "noise_model": "scanning"}


def models_of(*channels, reason=""):
    return {ch: dict(NO_FALLBACK, counts_model_reason=reason if ch == "30GHz" else "", foreground_model_reason="") for ch in channels}


def test_numbers_in_words_and_the_zone_mix():
    """Counts up to twelve in words (the paper's "ten half skies"), larger ones in digits; the
    zones' mix as the counts over the smallest, to one decimal: the paper's 667:333 is 2:1."""
    assert [number_words(n) for n in (2, 9, 10, 12, 13, 126)] == ["two", "nine", "ten", "twelve", "13", "126"]
    assert zone_mix({"high": 667, "low": 333}) == "2:1"
    assert zone_mix({"high": 24, "low": 12}) == "2:1"
    assert zone_mix({"high": 5, "low": 2}) == "2.5:1"
    assert zone_mix({"high": 5, "low": 0}) == "5:0"


def test_files_keep_six_significant_figures_and_full_precision(tmp_path):
    frame = pd.DataFrame({"x": [1.0 / 3.0, 2.5e-17]})
    save_table(frame, tmp_path / "t.csv", tmp_path / "t.parquet")
    assert (tmp_path / "t.csv").read_text().splitlines() == ["x", "0.333333", "2.5e-17"]
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "t.parquet"), frame, check_exact=True)
    assert read_all([tmp_path / "t.parquet", tmp_path / "t.parquet"]).x.tolist() == [1.0 / 3.0, 2.5e-17] * 2
    assert list(read_by_channel(["a"], [tmp_path / "t.csv"], pd.read_csv)) == ["a"]


def test_paper_values_are_matched_on_a_key_and_missing_ones_are_nan():
    ours = pd.DataFrame({"flux_limit_jy": [1.0, 0.3], "k3": [1.0, 2.0]})
    refs = pd.DataFrame({"flux_limit_jy": [1.0, 0.5], "k3_mean": [4.0, 5.0]}).set_index("flux_limit_jy")
    got = paper_values(ours, refs, "flux_limit_jy", "k3_mean")
    assert got.iloc[0] == 4.0 and np.isnan(got.iloc[1])
    assert fallback_reasons(models_of("70GHz", "30GHz", reason="no paper row at 30 GHz")) == ["no paper row at 30 GHz"]


def test_table2_beside_the_paper_matched_by_frequency():
    """A channel's rows of the paper's Table 2 are found by its frequency, whatever its name
    (the paper's 70 GHz noise_high K4 is 9.6e-19: ratio 2 for ours 1.92e-18); a channel the
    paper did not simulate (30 GHz) gets NaN paper columns, not an error."""
    rows = []
    for name in ("70GHz", "30GHz"):
        for half in (0, 1):
            for patch in range(2):
                rows.append(dict(channel=name, case="1000mJy", flux_limit_jy=1.0, zone="high", patch=patch, half_sky=half,
                                 component="noise", filter="pixel", k3=0.0, k4=1.92e-18))  # fmt: skip
    paper = pd.read_csv(REPO / "data" / "paper" / "table2_component_cumulants.csv", comment="#")
    table = table2_frame(pd.DataFrame(rows), paper, INSTRUMENT, [1.0])
    assert list(table.channel.unique()) == ["70GHz", "30GHz"]
    ours = table[table.component == "noise_high"].set_index("channel")
    assert ours.loc["70GHz", "k4_paper_mean"] == pytest.approx(9.6e-19)
    assert ours.loc["70GHz", "k4_ratio"] == pytest.approx(2.0)
    assert np.isnan(ours.loc["30GHz", "k4_paper_mean"]) and np.isnan(ours.loc["30GHz", "k4_ratio"])
    assert list(table.columns[-6:]) == ["k3_paper_mean", "k3_paper_rms", "k3_ratio", "k4_paper_mean", "k4_paper_rms", "k4_ratio"]


def _table1_head(n_sims):
    rows = []
    for case, flux in (("nosources", np.nan), ("1000mJy", 1.0)):
        for f in MHW_FILTERS:
            for s in TEST_STATISTICS:
                rows.append(dict(channel="70GHz", case=case, flux_limit_jy=flux, filter=f, statistic=s, dwt_level=np.nan, dwt_band=None,
                                 power=0.5, power_lo=0.45, power_hi=0.55, n_sims=n_sims, half_sky_critical_count=1,
                                 half_sky_detects=flux == 1.0, half_sky_detection_prob=0.99 if flux == 1.0 else 0.0))  # fmt: skip
    return pd.DataFrame(rows)


@pytest.mark.parametrize("n_sims", [1000, 9])
def test_table1_page_names_the_runs_numbers(n_sims):
    """Table 1's page takes from its inputs what depends on the configuration: the half sky's
    patches, the zones' mix, and the size of our Monte Carlo beside the paper's 1000 (the
    paper's configuration prints the sentence it always did)."""
    paper = pd.read_csv(REPO / "data" / "paper" / "table1_power.csv", comment="#")
    tests = dict(significance=0.05, per_zone_thresholds=False, confidence=0.68, interval="wilson", half_sky_rule="nearest",
                 half_sky_detection_probability=0.945)  # fmt: skip
    text = table1_markdown(
        _table1_head(n_sims),
        paper,
        {"70GHz": INSTRUMENT["70GHz"]},
        tests=tests,
        half_sky_patches=6,
        null_zones={"high": 24, "low": 12},
        models=models_of("70GHz"),
    )
    assert "zones mixed as simulated (2:1)" in text and "With 6 patches a Gaussian sky" in text
    if n_sims == 1000:
        assert "(ours and the paper's, both about 1000 simulations)" in text
    else:
        assert "9 simulations per case; the paper's had about 1000)" in text and "both about" not in text


def test_table3_page_names_the_fit_scales_and_the_half_sky():
    """Table 3's page names the fit scales from the eq. 14 design (three offsets x MHW1-3:
    nine cumulants) and the half sky's patches from its caller, never a fixed 126."""
    design = pd.DataFrame(
        [
            dict(channel="70GHz", m=m, filter=f, scale_offset_arcmin=o, ratio=1.0)
            for m in (3, 4)
            for f in ("mhw1", "mhw2", "mhw3")
            for o in (-1.0, 0.0, 1.0)
        ]
    )
    ours = ("k3", "k3_ps", "dk3", "k4", "k4_ps", "dk4")
    row = dict(channel="70GHz", estimator="gaussian_total", flux_limit_jy=1.0, k3_bias_in_errors=0.1, k4_bias_in_errors=-0.2)
    row |= {f"{c}_{s}": 1e-13 for c in ours for s in ("mean", "rms")}
    row |= {f"paper_{c}_mean": np.nan for c in ours} | {"paper_k3_rms": np.nan, "paper_k4_rms": np.nan}
    table = pd.DataFrame([row])
    text = table3_markdown(table, design, estimator="gaussian_total", models=models_of("70GHz"), half_sky_patches=42)
    assert "MHW1-3 at three scales" in text and "the nine K3 (K4)" in text
    assert "at R_opt - 1', R_opt, R_opt + 1'," in text and "(42 patches)" in text and "126" not in text
    assert "No paper value: the paper's Table 3 has no row at this frequency." in text


def test_table5_script_as_a_function(tmp_path):
    """table5's main on half skies of exact power-law cumulants (A = 20, alpha = 2.3 at 1 Jy,
    eqs 30-31) writes a Table 5 whose alpha_ps, A_ps are those of the power law (eqs 32-34,
    exact to rounding), with the paper's 70 GHz, 1 Jy row beside it (alpha 2.19)."""
    patch = {"npix": 256, "pixel_arcmin": 3.0}
    ap = FlatPatch.from_config(patch).pixel_area_sr
    files = []
    for name, freq in (("70GHz", 70.0), ("100GHz", 100.0)):
        g = flux_to_temperature_factor(freq)
        k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, g, ap), powerlaw_k4(20.0, 2.3, 1.0, g, ap)
        frame = pd.DataFrame(dict(estimator="gaussian_total", flux_limit_jy=1.0, half_sky=[0, 1, 2], k3=k3 * np.array([0.9, 1.0, 1.1]),
                                  k4=k4, k3_ps=k3, k4_ps=k4))  # fmt: skip
        frame.to_parquet(tmp_path / f"{name}.parquet")
        files.append(str(tmp_path / f"{name}.parquet"))
    out = {k: str(tmp_path / f"t5.{k}") for k in ("csv", "parquet", "md")}
    sm = SimpleNamespace(
        log=[str(tmp_path / "log.txt")],
        input=SimpleNamespace(half_skies=files, paper=str(REPO / "data" / "paper" / "table5_powerlaw_fit.csv")),
        output=SimpleNamespace(half_skies=str(tmp_path / "halves.parquet"), **out),
        params=SimpleNamespace(
            channels=["70GHz", "100GHz"],
            instrument={"70GHz": {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0}, "100GHz": {"frequency_ghz": 100.0, "fwhm_arcmin": 9.5}},
            patch=patch,
            estimator="gaussian_total",
        ),
    )
    load_script("table5").main(sm)
    table = pd.read_parquet(out["parquet"]).set_index("channel")
    assert table.alpha_ps_mean.to_numpy() == pytest.approx([2.3, 2.3], rel=1e-10)
    assert table.a_ps_mean.to_numpy() == pytest.approx([20.0, 20.0], rel=1e-8)
    assert table.loc["70GHz", "paper_alpha_mean"] == 2.19 and table["default"].all()
    assert len(pd.read_parquet(tmp_path / "halves.parquet")) == 6
    page = open(out["md"]).read()
    assert "## 70GHz, `gaussian_total` (default)" in page and "(2.19 +- 0.43)" in page


def figure3_table5(channels=("70GHz", "100GHz")):
    """Table 5's 1 Jy rows for Figure 3: ours alpha 2.3, A 20 (MHWF) and A 40 (source-only); the paper's 70 GHz row."""
    return pd.DataFrame(dict(channel=list(channels), estimator="gaussian_total", flux_limit_jy=1.0, alpha_mean=2.3, a_mean=20.0,
                             alpha_ps_mean=2.3, a_ps_mean=40.0, paper_alpha_mean=[2.19, np.nan], paper_a_mean=[24.3, np.nan],
                             paper_alpha_ps_mean=[2.32, np.nan], paper_a_ps_mean=[22.1, np.nan]))  # fmt: skip


def test_figure3_ratios_are_those_of_the_laws_to_the_counts():
    """Figure 3's numbers (the legends' and the log's): A S^-alpha (eq. 26) over the counts at
    0.1 and 1 Jy, the paper's range. Against counts that are the MHWF law itself the ratio is 1,
    against twice the law the source-only law (A 40) is 1 too; the paper's own Table 5 laws are
    drawn only in the paper's panel and only where the paper has the channel (70 GHz). A power
    law is one node segment of SourceCounts, so the ratios are exact to rounding (1e-12)."""
    assert FIGURE3_FLUX_RANGE_JY == (0.1, 1.0)
    law = {ch: power_law(20.0, 2.3, 1e-3, 10.0, name="law") for ch in ("70GHz", "100GHz")}
    double = {ch: power_law(40.0, 2.3, 1e-3, 10.0, name="double") for ch in ("70GHz", "100GHz")}
    ratios = figure3_ratios(figure3_table5(), {"paper": law, "simulated": double}, flux_limit_jy=1.0, estimator="gaussian_total")
    got = ratios.set_index(["panel", "channel", "fit"])
    assert set(got.index) == {("paper", ch, f) for ch in ("70GHz", "100GHz") for f in ("mhwf", "source_only")} | {
        ("paper", "70GHz", "paper_mhwf"),
        ("paper", "70GHz", "paper_source_only"),
    } | {("simulated", ch, f) for ch in ("70GHz", "100GHz") for f in ("mhwf", "source_only")}
    assert got.loc[("paper", "100GHz", "mhwf"), ["ratio_lo", "ratio_hi"]].tolist() == pytest.approx([1.0, 1.0], rel=1e-12)
    assert got.loc[("paper", "70GHz", "source_only"), ["ratio_lo", "ratio_hi"]].tolist() == pytest.approx([2.0, 2.0], rel=1e-12)
    assert got.loc[("simulated", "70GHz", "source_only"), ["ratio_lo", "ratio_hi"]].tolist() == pytest.approx([1.0, 1.0], rel=1e-12)
    # the paper's 70 GHz MHWF law, 24.3 S^-2.19, over 20 S^-2.3
    paper = got.loc[("paper", "70GHz", "paper_mhwf")]
    assert [paper.ratio_lo, paper.ratio_hi] == pytest.approx([24.3 / 20.0 * 0.1**0.11, 24.3 / 20.0], rel=1e-12)
    assert set(got.counts_model) == {"law", "double"}


def figure3_files(tmp_path):
    """Counts files as rule counts_model writes them: the paper's (a table model) and the simulated (fitted to Table 3)."""
    paths = {}
    for panel, name, info in (
        ("reference", "dezotti2005", {"kind": "table", "table": "data/source_counts/dezotti2005/radio_counts_{frequency}GHz.txt"}),
        ("simulated", "paper_fit", {"kind": "cumulant_fit", "target": "data/paper/table3_cumulant_fit.csv", "columns": "k3_ps"}),
    ):
        for ch, amp in (("70GHz", 20.0), ("100GHz", 18.0)):
            path = tmp_path / f"{name}_{ch}.json"
            record = {**to_json_dict(power_law(amp, 2.2, 1e-3, 10.0, name=name)), "model": {"name": name, **info}}
            path.write_text(json.dumps(record))
            paths.setdefault(panel, []).append(str(path))
    return paths


def test_figure3_says_which_panel_is_which(tmp_path):
    """The figure (rule fig3's script as a function) and its report caption: the left column is
    the paper's Figure 3, against the De Zotti counts (reporting.fig3_counts_model); the right is
    ours, against the counts simulated, labelled as calibrated to the paper's Table 3; both over
    the paper's 0.1-1 Jy; the PNG and PDF are written."""
    files = figure3_files(tmp_path)
    figure3_table5().to_parquet(tmp_path / "t5.parquet")
    out = [str(tmp_path / "fig3.png"), str(tmp_path / "fig3.pdf")]
    sm = SimpleNamespace(
        log=[str(tmp_path / "log.txt")],
        input=SimpleNamespace(table5=str(tmp_path / "t5.parquet"), **files),
        output=out,
        params=SimpleNamespace(channels=["70GHz", "100GHz"], flux_limit_jy=1.0, estimator="gaussian_total"),
    )
    load_script("fig3_counts").main(sm)
    assert all((tmp_path / f).stat().st_size > 0 for f in ("fig3.png", "fig3.pdf"))
    assert "paper_mhwf" in (tmp_path / "log.txt").read_text()  # the ratios are logged

    ref = dict(zip(["70GHz", "100GHz"], files["reference"], strict=True))
    sim = dict(zip(["70GHz", "100GHz"], files["simulated"], strict=True))
    fig = figure3(figure3_table5(), ref, sim, flux_limit_jy=1.0, estimator="gaussian_total")
    axes = np.array(fig.axes).reshape(2, 2)
    for row, ch in zip(axes, ("70GHz", "100GHz"), strict=True):
        left, right = row
        assert left.get_title() == f"{ch}, the paper's Figure 3: dezotti2005"
        assert right.get_title() == f"{ch}, ours, the counts simulated: paper_fit"
        assert left.get_xlim() == pytest.approx(FIGURE3_FLUX_RANGE_JY) and right.get_xlim() == pytest.approx(FIGURE3_FLUX_RANGE_JY)
        legend = [t.get_text() for t in right.get_legend().get_texts()]
        assert legend[0] == "counts: paper_fit, calibrated to the paper's Table 3"
    # the paper's laws beside ours in the paper's panel only, where the paper has the channel
    assert len(axes[0, 0].get_legend().get_texts()) == 5 and len(axes[1, 0].get_legend().get_texts()) == 3
    title = fig.get_suptitle()
    assert "Left: the paper's Figure 3, against the dezotti2005 counts" in title and "calibrated" in title
    caption = (REPO / "workflow" / "report" / "fig3.rst").read_text()
    for words in ("Left column, the paper's figure", "De\nZotti", "Right column,\nours", "*calibrated*", "0.1-1 Jy"):
        assert words.replace("\n", " ") in " ".join(caption.split()), words
    assert counts_model_label({"name": "x", "model": {"kind": "power_law"}}) == "x"
