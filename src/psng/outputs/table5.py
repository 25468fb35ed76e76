"""Table 5 as written: the power laws of eqs 32-34 (alpha, A) beside the paper's, as CSV, Parquet and
Markdown. The science is :func:`psng.analysis.cumulant_fit.powerlaw_half_skies`; the derivation
``docs/models.md``, "Point-source cumulants and the power law (section 4; Tables 2-5, Figure 3)"."""

from __future__ import annotations

import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, estimator_order, powerlaw_half_skies
from psng.outputs.common import paper_values
from psng.outputs.markdown import markdown_table, plus_minus
from psng.sky.instrument import Channel

__all__ = [
    "table5_frames",
    "table5_markdown",
]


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
