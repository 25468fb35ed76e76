"""Tables 1-5 as the workflow writes them: the tidy CSV and Parquet files (column order, the
paper's values beside ours, number formats) and the paper-layout Markdown pages, with the
figures drawn from them (Figure 2 from Table 1, Figure 3 from Table 5).

The science of the tables is in :mod:`psng.analysis` (:mod:`psng.analysis.power_table` for
Table 1, :mod:`psng.analysis.cumulant_fit` for Tables 2, 3 and 5, :mod:`psng.analysis.validation`
for Table 4); here it is laid out: a channel's rows of a paper table are matched by frequency
(:meth:`psng.sky.instrument.Channel.paper_rows`, :func:`paper_values`), and every number a page
prints that depends on the configuration comes from the caller (half-sky sizes, simulations per
case, fit scales), never typed.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, component_cumulants, estimator_order, fit_bias, powerlaw_half_skies
from psng.analysis.power import PAPER_EXAMPLE_POWER
from psng.analysis.power_table import (
    PAPER_SIMULATIONS,
    detection_limits,
    paper_comparison,
    paper_differences,
    paper_example_detection,
)
from psng.analysis.validation import model_separation, source_only_half_skies, table4_counts_models
from psng.io import pivot_unique, read_checked
from psng.labels import COMBINED, COMBINED_STATISTIC, MHW_FILTERS, case_flux_limit
from psng.outputs.markdown import fmt, markdown_table, number_words, plus_minus, plus_minus_e
from psng.sky.instrument import Channel

__all__ = [
    "CSV_FLOAT_FORMAT",
    "SEPARATION_FLOAT_FORMAT",
    "save_table",
    "write_page",
    "channels_of",
    "read_by_channel",
    "read_all",
    "fallback_reasons",
    "print_fallbacks",
    "zone_mix",
    "paper_values",
    "table1_frame",
    "daubechies_bands",
    "table1_markdown",
    "table2_frame",
    "table2_markdown",
    "table3_frame",
    "table3_markdown",
    "table4_frames",
    "table4_markdown",
    "table5_frames",
    "table5_markdown",
    "FIGURE2_STYLES",
    "figure2",
    "FIGURE3_FLUX_RANGE_JY",
    "FIGURE3_PANELS",
    "counts_model_label",
    "figure3_ratios",
    "figure3",
]

#: The float format of the tables' CSV files (6 significant figures).
CSV_FLOAT_FORMAT = "%.6g"
#: The float format of Table 4's model-separation CSV.
SEPARATION_FLOAT_FORMAT = "%.4g"


def save_table(frame: pd.DataFrame, csv, parquet=None, float_format: str = CSV_FLOAT_FORMAT) -> None:
    """Write a table as CSV (floats to ``float_format``) and, with ``parquet``, as Parquet.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (its index is not written).
    csv : str or path
        The CSV file.
    parquet : str or path, optional
        The Parquet file (full precision).
    float_format : str
        The CSV's float format (:data:`CSV_FLOAT_FORMAT`).
    """
    frame.to_csv(csv, index=False, float_format=float_format)
    if parquet is not None:
        frame.to_parquet(parquet, index=False)


def write_page(path, text: str) -> None:
    """Write a Markdown page and print it (to the job's log).

    Parameters
    ----------
    path : str or path
        The ``.md`` file.
    text : str
        Its text.
    """
    with open(path, "w") as f:
        f.write(text)
    print(text)


def channels_of(instrument: dict) -> list[Channel]:
    """The channels of an ``instrument`` slice, in its order.

    Parameters
    ----------
    instrument : dict
        Channel name -> its block of ``instrument`` (or the slice a rule passes: ``frequency_ghz``,
        ``fwhm_arcmin``).

    Returns
    -------
    list of Channel
    """
    return [Channel.from_config(name, block) for name, block in instrument.items()]


def read_by_channel(channels, files, reader=pd.read_parquet) -> dict:
    """One file per channel, read: the rule's inputs in the order of its channels.

    Parameters
    ----------
    channels : list of str
        The channels, in the order of ``files``.
    files : list of str or path
        One file per channel.
    reader : callable
        Reads one file into a DataFrame (default :func:`pandas.read_parquet`).

    Returns
    -------
    dict
        Channel name -> DataFrame.
    """
    return {name: reader(path) for name, path in zip(channels, files, strict=True)}


def read_all(files, reader=pd.read_parquet) -> pd.DataFrame:
    """Files of one layout, read and concatenated in their order (a new index).

    Parameters
    ----------
    files : list of str or path
        The files.
    reader : callable
        Reads one file into a DataFrame (default :func:`pandas.read_parquet`).

    Returns
    -------
    pandas.DataFrame
    """
    return pd.concat([reader(path) for path in files], ignore_index=True)


def fallback_reasons(models: dict) -> list[str]:
    """Every fallback of the channels' models, with its reason.

    Parameters
    ----------
    models : dict
        Channel -> :func:`psng.config.models.channel_models` (``counts_model_reason``,
        ``foreground_model_reason``: '' where the channel has no fallback).

    Returns
    -------
    list of str
        The reasons, per channel the counts model's first.
    """
    return [r for m in models.values() for r in (m["counts_model_reason"], m["foreground_model_reason"]) if r]


def print_fallbacks(models: dict) -> None:
    """Print ``fallback: <reason>`` for each of :func:`fallback_reasons` (to the job's log)."""
    for reason in fallback_reasons(models):
        print(f"fallback: {reason}")


def zone_mix(patches_per_zone: dict) -> str:
    """The ratio of the noise zones' patches, e.g. ``"2:1"`` for 667 high and 333 low.

    Parameters
    ----------
    patches_per_zone : dict
        Zone -> patches of a set (:func:`psng.config.plan.patch_counts`).

    Returns
    -------
    str
        The counts over the smallest, to one decimal (``"2:1"``, ``"2.5:1"``).
    """
    counts = list(patches_per_zone.values())
    smallest = min(counts)
    if smallest <= 0:
        return ":".join(str(n) for n in counts)
    return ":".join(f"{round(n / smallest, 1):g}" for n in counts)


def paper_values(frame: pd.DataFrame, refs: pd.DataFrame, key: str, column: str) -> pd.Series:
    """The paper's ``column`` beside each row of ``frame``, matched on ``key`` (NaN where the
    paper has no row).

    Parameters
    ----------
    frame : pandas.DataFrame
        Our rows of one channel.
    refs : pandas.DataFrame
        The paper's rows of that channel (:meth:`psng.sky.instrument.Channel.paper_rows`) indexed by ``key``.
    key : str
        The column that matches a row to the paper's (``component``, ``flux_limit_jy``).
    column : str
        The paper's column.

    Returns
    -------
    pandas.Series
        Aligned with ``frame``.
    """
    return frame[key].map(refs[column])


# ----- Table 1 -----------------------------------------------------------------------------


def table1_frame(head: pd.DataFrame, models: dict) -> pd.DataFrame:
    """Table 1's CSV and Parquet: the headline rows (:func:`psng.analysis.power_table.headline`)
    with the models each channel's sky is drawn from (a fallback where the paper has no row to
    calibrate on).

    Parameters
    ----------
    head : pandas.DataFrame
        The headline rows.
    models : dict
        Channel -> :func:`psng.config.models.channel_models`.

    Returns
    -------
    pandas.DataFrame
        ``head`` with ``counts_model``, ``foreground_model``, ``noise_model``.
    """
    keys = ("counts_model", "foreground_model", "noise_model")
    return head.assign(**{key: head.channel.map({ch: m[key] for ch, m in models.items()}) for key in keys})


def daubechies_bands(table: pd.DataFrame) -> pd.DataFrame:
    """The rows of every Daubechies detail band of the power table (Table 1's band CSV).

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`psng.analysis.power_table.power_table`.

    Returns
    -------
    pandas.DataFrame
        Its rows with a ``dwt_level``.
    """
    return table[table["dwt_level"].notna()]


def table1_markdown(
    head: pd.DataFrame, paper: pd.DataFrame, instrument: dict, *, tests: dict, half_sky_patches: int, null_zones: dict, models: dict
) -> str:
    """Table 1's Markdown page: per channel our MHW powers beside the paper's, how far apart
    they are in Monte Carlo errors, the Daubechies bands, the combined statistic and the half sky.

    Parameters
    ----------
    head : pandas.DataFrame
        :func:`table1_frame` (or the headline rows).
    paper : pandas.DataFrame
        The paper's Table 1 (``data/paper/table1_power.csv``).
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``: our channels, matched to the paper's rows by frequency.
    tests : dict
        The ``tests`` block (significance, per_zone_thresholds, confidence, interval,
        half_sky_rule, half_sky_detection_probability).
    half_sky_patches : int
        Patches of one half sky (:func:`psng.config.plan.half_sky_patches`).
    null_zones : dict
        Zone -> patches of the gaussian set (its zone mix, when the thresholds pool the zones).
    models : dict
        Channel -> :func:`psng.config.models.channel_models`.

    Returns
    -------
    str
        The page.
    """
    comp = paper_comparison(head, paper, channels_of(instrument))
    limits = detection_limits(head)
    example = paper_example_detection(half_sky_patches, tests["significance"], tests["half_sky_rule"])
    mix = "per noise zone" if tests["per_zone_thresholds"] else f"zones mixed as simulated ({zone_mix(null_zones)})"
    lines = [
        "# Table 1: power of the one-sided skewness and kurtosis tests",
        "",
        f"Thresholds: the {100 * (1 - tests['significance']):g}th percentile of the gaussian set (CMB + noise), {mix}. "
        f"Power in percent; +- is the half-width of the {100 * tests['confidence']:g}% {tests['interval']} interval. "
        "Each cell: ours (paper) [ours - paper].",
        "",
    ]
    fallbacks = fallback_reasons(models)
    if fallbacks:
        lines += [
            "Models: "
            + "; ".join(f"{ch} counts `{m['counts_model']}`, foregrounds `{m['foreground_model']}`" for ch, m in models.items())
            + "."
        ]
        lines += ["", *[f"- fallback: {r}" for r in fallbacks], ""]
    for channel, block in comp.groupby("channel", sort=False):
        lines += [f"## {channel}", ""]
        wide = []
        for _, rows in block.groupby("case", sort=False):
            cell = {"flux limit (Jy)": "no sources" if pd.isna(rows.flux_limit_jy.iloc[0]) else fmt(rows.flux_limit_jy.iloc[0])}
            for _, r in rows.iterrows():
                key = f"{r.statistic[0]} {r['filter'].upper()}"
                if pd.isna(r.paper_pct):
                    cell[key] = f"{r.ours_pct:.1f} +- {r.mc_halfwidth_pct:.1f} (no paper value)"
                else:
                    cell[key] = f"{r.ours_pct:.1f} +- {r.mc_halfwidth_pct:.1f} ({r.paper_pct:g}) [{r.diff_pct:+.1f}]"
            wide.append(cell)
        lines += [markdown_table(pd.DataFrame(wide)), ""]
        if block.paper_pct.isna().all():
            lines += ["No paper value: the paper's Table 1 has no row at this frequency.", ""]
            continue
        d = block.diff_pct.abs()
        worst = block.loc[d.idxmax()]
        lines += [
            f"Mean |ours - paper| = {d.mean():.1f} points; largest = {d.max():.1f} ({worst['filter']} {worst.statistic}, {worst.case}).",
            "",
        ]
    matched = paper_differences(comp.dropna(subset=["paper_pct"]))
    if len(matched):
        d = matched.abs_diff_pct
        beyond = matched.beyond_2_sigma.mean() * 100
        names = matched.channel.unique()
        which = "Both channels" if len(names) == 2 else f"Channels with paper values ({', '.join(names)})"
        lines += [
            f"**{which}:** mean |ours - paper| = {d.mean():.1f} points, largest {d.max():.1f}; {beyond:.0f}% of cells differ by more "
            f"than twice the combined Monte Carlo 1-sigma ({_simulations(head)}).",
            "",
        ]

    lines += ["## Daubechies (best detail band per case, as the paper plotted)", ""]
    dwt = head[head["dwt_level"].notna()].copy()
    if len(dwt):
        dwt["band"] = dwt.apply(lambda r: f"L{int(r.dwt_level)}{r.dwt_band}", axis=1)
        dwt["cell"] = dwt.apply(lambda r: f"{100 * r.power:.1f} ({r.band})", axis=1)
        dwt["order"] = dwt.flux_limit_jy.fillna(-1.0)
        wide = pivot_unique(dwt, ["channel", "order", "case"], ["filter", "statistic"], "cell")
        wide.columns = [f"{s[0]} {f}" for f, s in wide.columns]
        wide = wide[sorted(wide.columns, key=lambda c: (c.split()[1], c[0] == "k"))].reset_index().drop(columns="order")
        lines += [markdown_table(wide), ""]

    lines += ["## Combined statistic (linear discriminant over the six MHW statistics, null covariance)", ""]
    comb = head[head["filter"] == COMBINED]
    if len(comb):
        mhw_best = head[head["filter"].isin(MHW_FILTERS)].groupby(["channel", "case"]).power.max().rename("best_single")
        comb = comb.join(mhw_best, on=["channel", "case"])
        view = comb[["channel", "case", "trained_at_jy", "power", "power_lo", "power_hi", "best_single", "half_sky_detection_prob"]].copy()
        view["order"] = view.case.map(lambda c: -1.0 if case_flux_limit(c) is None else case_flux_limit(c))
        view = view.sort_values(["channel", "order"]).drop(columns="order")
        for c in ("power", "power_lo", "power_hi", "best_single"):
            view[c] = (100 * view[c]).round(1) + 0.0  # percent (+ 0.0: no "-0")
        lines += [markdown_table(view), ""]

    lines += [
        "## Half sky",
        "",
        f"With {half_sky_patches} patches a Gaussian sky exceeds the threshold in more than "
        f"{int(head.half_sky_critical_count.iloc[0])} of them with probability about {tests['significance']} "
        f"({tests['half_sky_rule']} rule); "
        f"a case is detected when it does so with probability >= {tests['half_sky_detection_probability']}.",
        "",
        f"The paper's own example (section 3: 70 GHz, 0.4 Jy, MHW2 kurtosis, power {PAPER_EXAMPLE_POWER}) gives "
        f"P = {example:.4f}, which the paper quotes as 0.95 and calls a detection: under this rule it is "
        f"{'a detection' if example >= tests['half_sky_detection_probability'] else 'not a detection'}; "
        f"under a literal 0.95 it would {'' if example >= 0.95 else 'not '}be.",
        "",
        markdown_table(limits),
    ]
    return "\n".join(lines)


def _simulations(head: pd.DataFrame) -> str:
    """What the combined Monte Carlo 1-sigma of Table 1's page assumes: our simulations per case
    (the MHW rows' ``n_sims``) beside the paper's (:data:`~psng.analysis.power_table.PAPER_SIMULATIONS`)."""
    sizes = sorted(int(n) for n in head.loc[head["filter"].isin(MHW_FILTERS), "n_sims"].unique())
    if sizes == [PAPER_SIMULATIONS]:
        return f"ours and the paper's, both about {PAPER_SIMULATIONS} simulations"
    ours = f"{sizes[0]} to {sizes[-1]}" if len(sizes) > 1 else str(sizes[0])
    return (
        f"ours times sqrt 2, taking the paper's Monte Carlo as the size of ours, {ours} simulations per case; "
        f"the paper's had about {PAPER_SIMULATIONS}"
    )


# ----- Table 2 -----------------------------------------------------------------------------


def table2_frame(rows: pd.DataFrame, paper: pd.DataFrame, instrument: dict, flux_limits) -> pd.DataFrame:
    """Table 2's CSV and Parquet: per channel the K3, K4 of each component
    (:func:`psng.analysis.cumulant_fit.component_cumulants`) beside the paper's, and ours / paper.

    Parameters
    ----------
    rows : pandas.DataFrame
        The fit set's patch rows (:data:`psng.analysis.cumulant_fit.COMPONENT_COLUMNS`).
    paper : pandas.DataFrame
        The paper's Table 2.
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``, in the table's order.
    flux_limits : list of float
        The source rows (``reporting.flux_limits_jy``, Jy).

    Returns
    -------
    pandas.DataFrame
        One row per channel and component; K3, K4 in (Delta T / T)^3, ^4.
    """
    tables = []
    for channel in channels_of(instrument):
        t = component_cumulants(rows[rows.channel == channel.name], flux_limits)
        t.insert(0, "channel", channel.name)
        ref = channel.paper_rows(paper).set_index("component")
        for stat in ("k3", "k4"):
            t[f"{stat}_paper_mean"] = paper_values(t, ref, "component", f"{stat}_mean")
            t[f"{stat}_paper_rms"] = paper_values(t, ref, "component", f"{stat}_rms")
            t[f"{stat}_ratio"] = t[f"{stat}_mean"] / t[f"{stat}_paper_mean"]
        tables.append(t)
    return pd.concat(tables, ignore_index=True)


def table2_markdown(table: pd.DataFrame) -> str:
    """Table 2's Markdown page: mean +- rms, ours and the paper's, and the ratio of the means.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`table2_frame`.

    Returns
    -------
    str
        The page.
    """
    view = table.assign(
        K3=table.apply(lambda r: plus_minus_e(r.k3_mean, r.k3_rms), axis=1),
        K3_paper=table.apply(lambda r: plus_minus_e(r.k3_paper_mean, r.k3_paper_rms), axis=1),
        K4=table.apply(lambda r: plus_minus_e(r.k4_mean, r.k4_rms), axis=1),
        K4_paper=table.apply(lambda r: plus_minus_e(r.k4_paper_mean, r.k4_paper_rms), axis=1),
    )[["channel", "component", "K3", "K3_paper", "k3_ratio", "K4", "K4_paper", "k4_ratio"]]
    return (
        "# Table 2: K3 and K4 of each component (Delta T / T), mean +- rms over the half skies\n\n"
        "Noise rows unfiltered (per zone); CMB, Galactic foregrounds and point sources after the beam. "
        "Ratio: ours / paper (means).\n\n" + markdown_table(view)
    )


# ----- Table 3 -----------------------------------------------------------------------------

#: Table 3's columns of the paper (``paper_<column>`` beside ours).
TABLE3_PAPER_COLUMNS = ("k3_mean", "k3_ps_mean", "dk3_mean", "k4_mean", "k4_ps_mean", "dk4_mean", "k3_rms", "k4_rms")


def table3_frame(per_half: dict, paper: pd.DataFrame, instrument: dict, estimator: str, models: dict) -> pd.DataFrame:
    """Table 3's CSV and Parquet: per channel, estimator and flux limit (the default estimator
    first, flux limits descending) the fit's K3, K4 against the source-only K3_ps, K4_ps and
    the bias (:func:`psng.analysis.cumulant_fit.fit_bias`), the paper's values beside them
    (``paper_<column>``; NaN: no paper value) and the channel's models.

    Parameters
    ----------
    per_half : dict
        Channel -> its half-sky means (rule cumulant_fit's ``<channel>_half_skies.parquet``).
    paper : pandas.DataFrame
        The paper's Table 3.
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``.
    estimator : str
        The default estimator (``cumulant_fit.estimator``).
    models : dict
        Channel -> :func:`psng.config.models.channel_models`.

    Returns
    -------
    pandas.DataFrame
        With a ``default`` column (the default estimator's rows).
    """
    tables = []
    for name, rows in per_half.items():
        agg = fit_bias(rows).sort_values(["estimator", "flux_limit_jy"], ascending=[True, False], key=estimator_order(estimator))
        agg.insert(0, "channel", name)
        ref = Channel.from_config(name, instrument[name]).paper_rows(paper).set_index("flux_limit_jy")
        for c in TABLE3_PAPER_COLUMNS:
            agg[f"paper_{c}"] = paper_values(agg, ref, "flux_limit_jy", c).astype(float)  # NaN: no paper value
        agg["counts_model"] = models[name]["counts_model"]
        agg["foreground_model"] = models[name]["foreground_model"]
        tables.append(agg)
    table = pd.concat(tables, ignore_index=True)
    table["default"] = table.estimator == estimator
    return table


def _offset(arcmin: float) -> str:
    """A fit scale by its offset from the optimal one: ``R_opt``, ``R_opt - 1'``, ``R_opt + 0.5'``."""
    if arcmin == 0:
        return "R_opt"
    return f"R_opt {'+' if arcmin > 0 else '-'} {abs(arcmin):g}'"


def _table3_cells(block: pd.DataFrame, k: str, has_paper: bool) -> dict:
    """Table 3's page, the columns of one cumulant ``k`` (``k3``, ``k4``): ours (paper) of K,
    K_ps and dK, and the bias; no brackets where the channel has no paper row, " (no paper
    value)" at a flux limit the paper lacks."""

    def with_paper(text, value):
        if not has_paper:
            return ""
        return " (no paper value)" if pd.isna(value) else f" ({text})"

    label = k.upper()
    cells = {label: [], f"{label}_ps": [], f"d{label} %": [], f"{label} bias": []}
    for r in block.to_dict("records"):
        ours, paper = (r[f"{k}_mean"], r[f"{k}_rms"]), (r[f"paper_{k}_mean"], r[f"paper_{k}_rms"])
        cells[label].append(plus_minus(*ours) + with_paper(plus_minus(*paper), paper[0]))
        ps = r[f"paper_{k}_ps_mean"]
        cells[f"{label}_ps"].append(plus_minus(r[f"{k}_ps_mean"], r[f"{k}_ps_rms"]) + with_paper(f"{ps:.3g}", ps))
        dk = r[f"paper_d{k}_mean"]
        cells[f"d{label} %"].append(plus_minus(r[f"d{k}_mean"], r[f"d{k}_rms"]) + with_paper(f"{dk:g}", dk))
        cells[f"{label} bias"].append(f"{r[f'{k}_bias_in_errors']:+.1f}")
    return cells


def table3_markdown(table: pd.DataFrame, design: pd.DataFrame, *, estimator: str, models: dict, half_sky_patches: int) -> str:
    """Table 3's Markdown page: per channel and estimator, ours (paper) of K3, K3_ps, dK3 and
    the bias, and of K4; and the coefficients of eq. 14 against the simulated source maps.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`table3_frame`.
    design : pandas.DataFrame
        Every channel's eq. 14 design against the sources (rule cumulant_fit's ``<channel>_design.csv``:
        ``m``, ``filter``, ``scale_offset_arcmin``, ``ratio``): the fit scales the page names.
    estimator : str
        The default estimator.
    models : dict
        Channel -> :func:`psng.config.models.channel_models`.
    half_sky_patches : int
        Patches of one half sky (:func:`psng.config.plan.half_sky_patches`).

    Returns
    -------
    str
        The page.
    """
    offsets = sorted(design.scale_offset_arcmin.unique())
    n_columns = len(design[["filter", "scale_offset_arcmin"]].drop_duplicates())
    scales = ", ".join(_offset(o) for o in offsets)
    lines = [
        f"# Table 3: point-source cumulants from the chi-squared (GLS) fit of MHW1-3 at {number_words(len(offsets))} scales",
        "",
        f"Per patch: the {number_words(n_columns)} K3 (K4) of the total map filtered with MHW1-3 at {scales}, less the gaussian "
        "set's mean contribution, fitted to g K3 (h K4) with the covariance of the CMB + noise simulations of the patch's zone "
        f"(eqs 24-25); mean over each half sky ({half_sky_patches} patches); mean +- rms over the half skies. K_ps: the same patches' "
        "source-only pixel maps (they follow the counts model of the channel, below; `paper_fit` is *fitted* to the paper's K_ps: those "
        "columns are then calibration, not prediction). dK: |K - K_ps| / K_ps per half sky, percent. Paper values in brackets "
        "(no paper value: the paper has no row at that frequency). "
        "bias: mean over half skies of K - K_ps in errors of that mean (the half skies' rms / sqrt(n) and the error of the "
        "subtracted gaussian-set mean, common to all half skies, in quadrature).",
        "",
        "Estimators: `gaussian_total` subtracts the gaussian set's mean *total* (CMB + noise) filtered K3, K4, which carries the "
        "finite-patch bias of the sample K4 (-3 Var(m2)); `noise_only` subtracts its mean noise K3, K4, as the paper did. "
        f"The default (used by Table 4, Figure 3 and the known-answer check) is `{estimator}`.",
        "",
    ]
    for (channel, est), block in table.groupby(["channel", "estimator"], sort=False):
        # a channel the paper did not simulate: no brackets, one line below the table says so
        has_paper = block.paper_k3_mean.notna().any()
        view = pd.DataFrame({"S_lim (Jy)": block.flux_limit_jy})
        for k in ("k3", "k4"):
            view = view.assign(**_table3_cells(block, k, has_paper))
        tag = "default" if est == estimator else "alternative"
        m = models[channel]
        lines += [f"## {channel}, `{est}` ({tag}): subtracts the gaussian set's mean {ESTIMATORS[est]} cumulants", ""]
        lines += [f"Counts `{m['counts_model']}`, foregrounds `{m['foreground_model']}`.", ""]
        fallbacks = [f"- fallback: {r}" for r in fallback_reasons({channel: m})]
        lines += fallbacks + ([""] if fallbacks else []) + [markdown_table(view), ""]
        if not has_paper:
            lines += ["No paper value: the paper's Table 3 has no row at this frequency.", ""]
    lines += [
        "## The coefficients g (K3) and h (K4) of eq. 14 against the simulated source maps",
        "",
        "Ratio of (mean filtered source K_m / mean pixel K_m) to eq. 14, over all fit scales and flux limits:",
        "",
        markdown_table(design.groupby(["channel", "m"]).ratio.agg(["min", "max"]).reset_index()),
    ]
    return "\n".join(lines)


# ----- Table 4 -----------------------------------------------------------------------------


def table4_frames(
    pairs,
    source_counts_files,
    per_half: dict,
    paper3: pd.DataFrame,
    paper4: pd.DataFrame,
    instrument: dict,
    *,
    simulated: dict,
    flux_limits,
    estimator: str,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Table 4's CSVs: per channel the K3_ps, K4_ps of every counts model that covers it
    (:func:`psng.analysis.validation.table4_counts_models`) and how far apart one half sky puts
    each pair of them (:func:`psng.analysis.validation.model_separation`).

    Parameters
    ----------
    pairs : list of (str, str)
        (counts model, channel) of each file of ``source_counts_files``, model-major (a channel
        has only the models that cover it).
    source_counts_files : list of str
        The source-only patches of each pair (rule simulate_source_counts).
    per_half : dict
        Channel -> its half-sky means (rule cumulant_fit), in the table's order.
    paper3, paper4 : pandas.DataFrame
        The paper's Table 3 (the De Zotti K_ps) and Table 4 (Toffolatti).
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``.
    simulated : dict
        Channel -> the counts model its Monte Carlo draws from.
    flux_limits : list of float
        The table's flux limits (Jy).
    estimator : str
        The estimator whose half-sky scatter separates the models.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The counts models' table and the pairs' separations (in half-sky rms).
    """
    keys = [tuple(pair) for pair in pairs]
    files = dict(zip(keys, source_counts_files, strict=True))
    tables, separations = [], []
    for name, rows in per_half.items():
        channel = Channel.from_config(name, instrument[name])
        models = [model for model, ch in keys if ch == name]
        print(f"{name}: counts models {models}; the Monte Carlo draws from {simulated[name]!r}")
        # each file must be the model's and channel's (its metadata), not another copied over it
        sims = [read_checked(files[model, name], {"counts_model": model, "channel": name}) for model in models]
        sims = pd.concat(sims, ignore_index=True)
        agg = table4_counts_models(source_only_half_skies(sims, models, flux_limits), channel, paper3, paper4)
        tables.append(agg)
        # one half sky's MHWF estimate scatters by the rms over half skies of Table 3 (the
        # simulated counts); a pair of models is told apart by |K_a - K_b| / that rms
        estimates = rows[rows.estimator == estimator]
        separations.append(model_separation(agg, estimates, models, flux_limits))
    return pd.concat(tables, ignore_index=True), pd.concat(separations, ignore_index=True)


def table4_markdown(
    table: pd.DataFrame,
    separation: pd.DataFrame,
    *,
    simulated: dict,
    half_skies: int,
    half_sky_patches: int,
    estimator: str,
    separation_flux_limits,
) -> str:
    """Table 4's Markdown page: per channel the models' K3_ps, K4_ps beside the paper's, and
    the pairs' separations at ``separation_flux_limits``.

    Parameters
    ----------
    table, separation : pandas.DataFrame
        :func:`table4_frames`.
    simulated : dict
        Channel -> the counts model its Monte Carlo draws from, in the table's order.
    half_skies, half_sky_patches : int
        The half skies of the source-only Monte Carlo and their patches.
    estimator : str
        The estimator of the separations.
    separation_flux_limits : list of float
        The flux limits (Jy) of the separations the page shows.

    Returns
    -------
    str
        The page.
    """
    lines = [
        "# Table 4: K3_ps and K4_ps of each counts model (source-only pixel maps)",
        "",
        f"Mean +- rms over {half_skies} half skies of {half_sky_patches} patches. Paper: the De Zotti counts it simulated "
        "(Table 3 K_ps) and the Toffolatti et al. (1998) counts (Table 4); empty: no paper value at that frequency. "
        "A channel lists the counts models that cover it (a model fitted to the paper's rows only at the paper's "
        "frequencies). The Monte Carlo draws from " + ", ".join(f"`{model}` ({name})" for name, model in simulated.items()) + ".",
        "",
    ]
    for name, block in table.groupby("channel", sort=False):
        view = block.pivot_table(index="flux_limit_jy", columns="model", values=["k3_ps_mean", "k4_ps_mean"]).sort_index(ascending=False)
        view.columns = [f"{'K3' if c.startswith('k3') else 'K4'} {m}" for c, m in view.columns]
        view = view.reset_index()
        ref = block.drop_duplicates("flux_limit_jy").set_index("flux_limit_jy")
        for m, label in (("k3", "K3"), ("k4", "K4")):
            view[f"{label} paper (De Zotti)"] = paper_values(view, ref, "flux_limit_jy", f"{m}_paper_dezotti")
            view[f"{label} paper (Toffolatti)"] = paper_values(view, ref, "flux_limit_jy", f"{m}_paper_toffolatti")
        lines += [f"## {name}", "", markdown_table(view), ""]
    lines += [
        "## How far apart one half sky puts each pair of models",
        "",
        f"|K_a - K_b| in units of the rms over half skies of the MHWF estimate (Table 3, simulated counts, estimator `{estimator}`):",
        "",
        markdown_table(separation[separation.flux_limit_jy.isin(separation_flux_limits)]),
    ]
    return "\n".join(lines)


# ----- Table 5 -----------------------------------------------------------------------------

#: Table 5's columns of the paper (``paper_<column>`` beside ours).
TABLE5_PAPER_COLUMNS = (
    "alpha_mean",
    "alpha_rms",
    "alpha_ps_mean",
    "alpha_ps_rms",
    "dalpha_mean",
    "a_mean",
    "a_rms",
    "a_ps_mean",
    "a_ps_rms",
    "da_mean",
)


def table5_frames(
    per_half: dict, paper: pd.DataFrame, instrument: dict, pixel_area_sr: float, estimator: str
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Table 5's CSV and Parquet, and its half-sky rows: per channel, estimator and flux limit
    (the default estimator first, flux limits descending) alpha and A from eqs 32-34
    (:func:`psng.analysis.cumulant_fit.powerlaw_half_skies`), the paper's beside them.

    Parameters
    ----------
    per_half : dict
        Channel -> its half-sky means (rule cumulant_fit).
    paper : pandas.DataFrame
        The paper's Table 5.
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``.
    pixel_area_sr : float
        The pixel's solid angle (sr).
    estimator : str
        The default estimator.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The table (A in Jy^(alpha-1) sr^-1, with a ``default`` column) and every half sky's row.
    """
    tables, halves = [], []
    for name, rows in per_half.items():
        channel = Channel.from_config(name, instrument[name])
        agg, per_sky = powerlaw_half_skies(rows, channel, pixel_area_sr)
        agg.insert(0, "channel", name)
        per_sky.insert(0, "channel", name)
        ref = channel.paper_rows(paper).set_index("flux_limit_jy")
        for c in TABLE5_PAPER_COLUMNS:
            agg[f"paper_{c}"] = paper_values(agg, ref, "flux_limit_jy", c)
        tables.append(agg.sort_values(["estimator", "flux_limit_jy"], ascending=[True, False], key=estimator_order(estimator)))
        halves.append(per_sky)
    table = pd.concat(tables, ignore_index=True)
    table["default"] = table.estimator == estimator
    return table, pd.concat(halves, ignore_index=True)


def table5_markdown(table: pd.DataFrame, *, estimator: str) -> str:
    """Table 5's Markdown page: per channel and estimator, ours (paper) of alpha, alpha_ps, A, A_ps.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`table5_frames`.
    estimator : str
        The default estimator.

    Returns
    -------
    str
        The page.
    """
    pm = plus_minus
    lines = [
        "# Table 5: power-law fit dn/dS = A S^-alpha from K3 and K4 (eqs 32-34)",
        "",
        "Per half sky from its mean MHWF estimates (alpha, A) and from its source-only cumulants (alpha_ps, A_ps); "
        "mean +- rms over the half skies where eqs 32-34 give a power law (alpha < 4, K3, K4 > 0: n defined). "
        "A in Jy^(alpha-1) sr^-1 (dn/dS per Jy per sr, S in Jy). d: |x - x_ps| / x_ps per half sky, percent. Paper in brackets. "
        "excluded: half skies where eqs 32-34 give no power law (half sky:reason; c >= 1 or K3, K4 <= 0). "
        "alpha_ps and A_ps come from counts *fitted* to the paper's K_ps (calibration, not prediction).",
        "",
        f"Estimators as in Table 3; the default is `{estimator}`.",
        "",
    ]
    for (name, est), block in table.groupby(["channel", "estimator"], sort=False):
        rows = list(block.itertuples())
        view = pd.DataFrame(
            {
                "S_lim (Jy)": block.flux_limit_jy,
                "n": block.n_defined,
                "excluded": block.excluded_half_skies,
                "alpha": [f"{pm(r.alpha_mean, r.alpha_rms)} ({pm(r.paper_alpha_mean, r.paper_alpha_rms)})" for r in rows],
                "alpha_ps": [f"{pm(r.alpha_ps_mean, r.alpha_ps_rms)} ({pm(r.paper_alpha_ps_mean, r.paper_alpha_ps_rms)})" for r in rows],
                "d alpha %": [
                    f"{pm(r.dalpha_mean, r.dalpha_rms)} ({'' if pd.isna(r.paper_dalpha_mean) else r.paper_dalpha_mean})" for r in rows
                ],
                "A": [f"{pm(r.a_mean, r.a_rms)} ({pm(r.paper_a_mean, r.paper_a_rms)})" for r in rows],
                "A_ps": [f"{pm(r.a_ps_mean, r.a_ps_rms)} ({pm(r.paper_a_ps_mean, r.paper_a_ps_rms)})" for r in rows],
                "d A %": [f"{pm(r.da_mean, r.da_rms)} ({'' if pd.isna(r.paper_da_mean) else r.paper_da_mean})" for r in rows],
            }
        )
        tag = "default" if est == estimator else "alternative"
        lines += [f"## {name}, `{est}` ({tag}): subtracts the gaussian set's mean {ESTIMATORS[est]} cumulants", ""]
        lines += [markdown_table(view), ""]
    return "\n".join(lines)


# ----- Figures 2 and 3 ---------------------------------------------------------------------

#: Figure 2's tests: colour and line style of each filter's curve.
FIGURE2_STYLES = {
    "mhw1": ("C0", "-"),
    "mhw2": ("C1", "-"),
    "mhw3": ("C2", "-"),
    "db2": ("C3", "--"),
    "db4": ("C4", ":"),
    COMBINED: ("k", "-."),
}


def figure2(table: pd.DataFrame, paper: pd.DataFrame, instrument: dict, channels, *, significance: float, confidence: float):
    """Figure 2: power against flux limit, skewness and kurtosis, per channel, for MHW1-3, the
    Daubechies wavelets (best band) and the combined statistic, with the paper's Table 1 as markers.

    Parameters
    ----------
    table : pandas.DataFrame
        Table 1 (:func:`table1_frame`; power as a fraction, flux limits in Jy).
    paper : pandas.DataFrame
        The paper's Table 1 (power in percent).
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``.
    channels : list of str
        The channels, one row of panels each.
    significance : float
        The tests' false-alarm rate (a dotted line).
    confidence : float
        The confidence of the bands (``tests.confidence``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(channels), 2, figsize=(10, 4 * len(channels)), squeeze=False, sharex=True, sharey=True)
    for row, channel in enumerate(channels):
        paper_rows = Channel.from_config(channel, instrument[channel]).paper_rows(paper)
        for col, (statistic, prefix) in enumerate((("skewness", "s"), ("kurtosis", "k"))):
            ax = axes[row, col]
            for filt, (colour, ls) in FIGURE2_STYLES.items():
                stat = COMBINED_STATISTIC if filt == COMBINED else statistic
                if filt == COMBINED and col == 0:
                    continue  # one combined statistic: drawn in the kurtosis panels
                sel = table[
                    (table.channel == channel) & (table["filter"] == filt) & (table.statistic == stat) & table.flux_limit_jy.notna()
                ]
                if sel.empty:
                    continue
                sel = sel.sort_values("flux_limit_jy")
                x = sel.flux_limit_jy.to_numpy()
                ax.plot(x, 100 * sel.power, color=colour, ls=ls, label=filt.upper() if filt.startswith("mhw") else filt)
                ax.fill_between(x, 100 * sel.power_lo, 100 * sel.power_hi, color=colour, alpha=0.15, lw=0)
                if filt.startswith("mhw"):
                    ref = paper_rows[paper_rows.flux_limit_jy.notna()]
                    ax.plot(ref.flux_limit_jy, ref[f"{prefix}_{filt}"], "o", color=colour, mfc="none", ms=5)
            ax.axhline(100 * significance, color="grey", lw=0.8, ls=":")
            ax.set_title(f"{channel}: {statistic}", fontsize=10)
            ax.set_xlabel("flux limit (Jy)")
            ax.set_ylabel("power (%)")
            ax.set_ylim(0, 100)
            ax.grid(alpha=0.3)
    axes[0, 1].plot([], [], "o", color="grey", mfc="none", label="paper (Table 1)")
    axes[0, 1].legend(fontsize=8, loc="upper left")
    fig.suptitle(
        f"Power of the one-sided tests at {100 * significance:g}% significance (bands: {100 * confidence:g}% intervals)", fontsize=11
    )
    fig.tight_layout()
    return fig


#: Figure 3's flux range (Jy): the paper's, where it calls the power laws' fit to the counts good (0.1-1 Jy).
FIGURE3_FLUX_RANGE_JY = (0.1, 1.0)
#: Figure 3's columns: the paper's figure (the counts of ``reporting.fig3_counts_model``), then ours (the simulated counts).
FIGURE3_PANELS = ("paper", "simulated")
#: Figure 3's power laws: Table 5's (alpha, A) columns and the panels that draw them; ours from the MHWF fit
#: and from the source-only cumulants, and the paper's own two (its Table 5) beside them in the paper's figure.
FIGURE3_FITS = {
    "mhwf": ("alpha_mean", "a_mean", FIGURE3_PANELS),
    "source_only": ("alpha_ps_mean", "a_ps_mean", FIGURE3_PANELS),
    "paper_mhwf": ("paper_alpha_mean", "paper_a_mean", ("paper",)),
    "paper_source_only": ("paper_alpha_ps_mean", "paper_a_ps_mean", ("paper",)),
}


def counts_model_label(record: dict) -> str:
    """What a counts model is, in a few words, from its file (rule counts_model).

    Parameters
    ----------
    record : dict
        A counts model's JSON record (:func:`psng.config.models.counts_model_record`): ``name``
        and ``model`` (its ``kind`` and, for a ``cumulant_fit``, the paper table ``target``).

    Returns
    -------
    str
        ``"paper_fit, calibrated to the paper's Table 3"`` for a cumulant fit, else the name.
    """
    from psng.paper import PAPER_TABLES

    info = record["model"]
    if info["kind"] != "cumulant_fit":
        return record["name"]
    tables = {path: name for name, path in PAPER_TABLES.items()}
    target = tables[info["target"]].replace("table", "Table ") if info["target"] in tables else info["target"]
    return f"{record['name']}, calibrated to the paper's {target}"


def _figure3_laws(table5: pd.DataFrame, channel: str, panel: str, flux_limit_jy: float, estimator: str) -> list:
    """(fit, alpha, A) of each power law a panel draws for the channel at the flux limit (:data:`FIGURE3_FITS`)."""
    rows = table5[(table5.estimator == estimator) & (table5.channel == channel) & np.isclose(table5.flux_limit_jy, flux_limit_jy)]
    if not len(rows):
        return []
    r = rows.iloc[0]
    laws = [(fit, r[alpha], r[amp]) for fit, (alpha, amp, panels) in FIGURE3_FITS.items() if panel in panels]
    return [(fit, alpha, amp) for fit, alpha, amp in laws if np.isfinite(alpha) and np.isfinite(amp)]


def figure3_ratios(table5: pd.DataFrame, counts: dict, *, flux_limit_jy: float, estimator: str) -> pd.DataFrame:
    """The power laws of Figure 3 over the counts they are drawn against, at the ends of its flux range.

    Parameters
    ----------
    table5 : pandas.DataFrame
        Table 5 (:func:`table5_frames`).
    counts : dict
        Panel (:data:`FIGURE3_PANELS`) -> channel -> :class:`psng.sky.counts.SourceCounts`.
    flux_limit_jy : float
        The flux limit of the fits (Jy; ``reporting.fit_flux_limit_jy``).
    estimator : str
        The estimator of the MHWF fits.

    Returns
    -------
    pandas.DataFrame
        One row per panel, channel and fit it draws (a key of :data:`FIGURE3_FITS`): ``counts_model``,
        ``alpha``, ``a`` (Jy^(alpha-1) sr^-1), ``ratio_lo`` and ``ratio_hi``: A S^-alpha over the
        counts' dn/dS at the two ends of :data:`FIGURE3_FLUX_RANGE_JY`.
    """
    s = np.array(FIGURE3_FLUX_RANGE_JY)
    rows = []
    for panel, by_channel in counts.items():
        for channel, model in by_channel.items():
            for fit, alpha, amp in _figure3_laws(table5, channel, panel, flux_limit_jy, estimator):
                ratio = amp * s**-alpha / model.dnds(s)  # eq. 26's power law over the counts
                rows.append(
                    {
                        "panel": panel,
                        "channel": channel,
                        "counts_model": model.name,
                        "fit": fit,
                        "alpha": alpha,
                        "a": amp,
                        "ratio_lo": ratio[0],
                        "ratio_hi": ratio[1],
                    }
                )
    return pd.DataFrame(rows, columns=["panel", "channel", "counts_model", "fit", "alpha", "a", "ratio_lo", "ratio_hi"])


def figure3(table5: pd.DataFrame, reference_files: dict, simulated_files: dict, *, flux_limit_jy: float, estimator: str):
    """Figure 3: the power laws fitted at one flux limit against the paper's counts and against ours.

    One row per channel, dn/dS against S over :data:`FIGURE3_FLUX_RANGE_JY`; in each, the power
    laws of eqs 32-34 (means over the half skies), from the MHWF estimates (dashed) and from the
    source-only cumulants (dotted). Left column, the paper's figure: against the counts of
    ``reporting.fig3_counts_model`` (the De Zotti counts). Right column, ours: against the
    counts the run simulated (``paper_fit`` by default, calibrated to the paper's Table 3).
    The power laws' ratios to the counts at the ends of the range are printed
    (:func:`figure3_ratios`) and written in the legends.

    Parameters
    ----------
    table5 : pandas.DataFrame
        Table 5 (:func:`table5_frames`).
    reference_files : dict
        Channel -> the JSON file (rule counts_model) of ``reporting.fig3_counts_model``, in the
        figure's order.
    simulated_files : dict
        Channel -> the JSON file of the counts model its simulations drew from (the configured
        one or its fallback).
    flux_limit_jy : float
        The flux limit of the fits drawn (Jy; ``reporting.fit_flux_limit_jy``).
    estimator : str
        The estimator of the MHWF fits drawn.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import json

    import matplotlib

    from psng.sky.counts import from_json_dict

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    records = {}
    for panel, files in zip(FIGURE3_PANELS, (reference_files, simulated_files), strict=True):
        records[panel] = {}
        for channel, path in files.items():
            with open(path) as f:
                records[panel][channel] = json.load(f)
    counts = {panel: {ch: from_json_dict(r) for ch, r in by_channel.items()} for panel, by_channel in records.items()}
    ratios = figure3_ratios(table5, counts, flux_limit_jy=flux_limit_jy, estimator=estimator)
    lo, hi = FIGURE3_FLUX_RANGE_JY
    print(f"power law / counts at {lo:g} and {hi:g} Jy (fits at S_lim = {flux_limit_jy:g} Jy, estimator {estimator}):")
    print(ratios.to_string(index=False, float_format="%.3f"))

    s = np.logspace(np.log10(lo), np.log10(hi), 200)
    channels = list(reference_files)
    titles = {"paper": "the paper's Figure 3: {}", "simulated": "ours, the counts simulated: {}"}
    fig, axes = plt.subplots(len(channels), 2, figsize=(11.5, 4.3 * len(channels)), squeeze=False, sharex=True)
    for row, channel in zip(axes, channels, strict=True):
        for ax, panel in zip(row, FIGURE3_PANELS, strict=True):
            record = records[panel][channel]
            ax.loglog(s, counts[panel][channel].dnds(s), "k-", lw=2, label=f"counts: {counts_model_label(record)}")
            drawn = ratios[(ratios.panel == panel) & (ratios.channel == channel)].set_index("fit")
            styles = {
                "mhwf": (f"MHWF fit ({estimator})", "C1--", 1.8),
                "source_only": ("source-only cumulants", "C0:", 1.8),
                "paper_mhwf": ("the paper's MHWF fit", "--", 1.0),
                "paper_source_only": ("the paper's source-only", ":", 1.0),
            }
            for fit, (label, style, lw) in styles.items():
                if fit in drawn.index:
                    r = drawn.loc[fit]
                    color = {"color": "grey"} if fit.startswith("paper") else {}
                    ax.loglog(
                        s,
                        r.a * s**-r.alpha,
                        style,
                        lw=lw,
                        **color,
                        label=f"{label}: alpha {r.alpha:.2f}, A {r.a:.1f} (x{r.ratio_lo:.2f} | x{r.ratio_hi:.2f})",
                    )
            ax.set_xlim(lo, hi)
            ax.set_title(f"{channel}, {titles[panel].format(record['name'])}", fontsize=10)
            ax.set_ylabel("dn/dS (Jy^-1 sr^-1)")
            ax.legend(fontsize=7.5, loc="lower left", title=f"power law / counts at {lo:g} | {hi:g} Jy", title_fontsize=7.5)
            ax.xaxis.set_major_formatter(plt.FuncFormatter(lambda x, _: f"{x:g}"))
            ax.xaxis.set_minor_formatter(plt.FuncFormatter(lambda x, _: f"{x:g}" if round(x * 10) in (2, 3, 5) else ""))
            ax.grid(alpha=0.3, which="both")
    for ax in axes[-1]:
        ax.set_xlabel("S (Jy)")
    fig.suptitle(
        f"Power laws dn/dS = A S^-alpha fitted at S_lim = {flux_limit_jy:g} Jy (eqs 32-34, means over the half skies). "
        f"Left: the paper's Figure 3, against the {records['paper'][channels[0]]['name']} counts;\n"
        "right: ours, against the counts the run simulated"
        + (
            ", calibrated to the paper's cumulants"
            if any(r["model"]["kind"] == "cumulant_fit" for r in records["simulated"].values())
            else ""
        ),
        fontsize=10,
    )
    fig.tight_layout()
    return fig
