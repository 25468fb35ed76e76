"""Table 2 as written: each component's K3, K4 beside the paper's, as CSV, Parquet and Markdown. The
science is :func:`psng.analysis.cumulant_fit.component_cumulants`; the derivation ``docs/models.md``,
"Point-source cumulants and the power law (section 4; Tables 2-5, Figure 3)"."""

from __future__ import annotations

import pandas as pd

from psng.analysis.cumulant_fit import component_cumulants
from psng.outputs.common import channels_of, paper_values
from psng.outputs.markdown import markdown_table, plus_minus_e

__all__ = [
    "table2_frame",
    "table2_markdown",
]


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
