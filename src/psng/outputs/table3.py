"""Table 3 as written: the GLS fit's K3, K4 against the source-only K3_ps, K4_ps and the bias, the
paper's beside them, as CSV, Parquet and Markdown. The science is :mod:`psng.analysis.cumulant_fit`;
the derivation ``docs/models.md``, "Point-source cumulants and the power law (section 4; Tables 2-5, Figure 3)"."""

from __future__ import annotations

import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, estimator_order, fit_bias
from psng.outputs.common import fallback_reasons, paper_values
from psng.outputs.markdown import markdown_table, number_words, plus_minus
from psng.sky.instrument import Channel

__all__ = [
    "table3_frame",
    "table3_markdown",
]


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
