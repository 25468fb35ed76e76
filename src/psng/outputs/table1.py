"""Table 1 as written: its CSV, Parquet and Daubechies-band files and its paper-layout Markdown page
(the power of the tests, ours beside the paper's). The science is :mod:`psng.analysis.power_table`;
the derivation ``docs/models.md``, "The tests of section 3 (Table 1, Figure 2)"."""

from __future__ import annotations

import pandas as pd

from psng.analysis.power import PAPER_EXAMPLE_POWER
from psng.analysis.power_table import (
    PAPER_SIMULATIONS,
    detection_limits,
    paper_comparison,
    paper_differences,
    paper_example_detection,
)
from psng.io import pivot_unique
from psng.labels import COMBINED, MHW_FILTERS, case_flux_limit
from psng.outputs.common import channels_of, fallback_reasons, zone_mix
from psng.outputs.markdown import fmt, markdown_table

__all__ = [
    "table1_frame",
    "daubechies_bands",
    "table1_markdown",
]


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
