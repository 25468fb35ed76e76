"""Table 4 as written: every counts model's K3_ps, K4_ps beside the paper's and how far apart one half
sky puts each pair, as CSV, Parquet and Markdown. The science is :mod:`psng.analysis.validation`; the
derivation ``docs/models.md``, "Point-source cumulants and the power law (section 4; Tables 2-5, Figure 3)"."""

from __future__ import annotations

import pandas as pd

from psng.analysis.validation import model_separation, source_only_half_skies, table4_counts_models
from psng.io import read_checked
from psng.outputs.common import paper_values
from psng.outputs.markdown import markdown_table
from psng.sky.instrument import Channel

__all__ = [
    "SEPARATION_FLOAT_FORMAT",
    "table4_frames",
    "table4_markdown",
]


#: The float format of Table 4's model-separation CSV.
SEPARATION_FLOAT_FORMAT = "%.4g"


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
