"""Figure 3: the power laws fitted at one flux limit (Table 5) against the paper's counts and against
the counts the run simulated. The derivation: ``docs/models.md``, "Point-source cumulants and the
power law (section 4; Tables 2-5, Figure 3)"."""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = [
    "FIGURE3_FLUX_RANGE_JY",
    "FIGURE3_PANELS",
    "counts_model_label",
    "figure3_ratios",
    "figure3",
]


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
        Table 5 (:func:`psng.outputs.table5.table5_frames`).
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
        Table 5 (:func:`psng.outputs.table5.table5_frames`).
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
