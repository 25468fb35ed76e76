"""Table 1 explained: each test's power predicted from the filtered source cumulants (eqs 12-14, 18-23).

Per patch, the ``nosources`` background's filtered cumulants plus D_m times the patch's own
source cumulants, with our K_ps and with the paper's; the difference is the share of our
difference from the paper that the counts cause.  The method: ``docs/models.md``, "The tests of
section 3", Table 1 explained.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from psng.analysis.power import PAPER_EXAMPLE_CELL
from psng.analysis.power_table import paper_comparison, paper_differences
from psng.labels import CASE_NOSOURCES, MHW_FILTERS, NOISE_ZONES, TEST_STATISTICS, case_flux_limit, mhw_order
from psng.theory import mhw_cumulant_factor
from psng.units import arcmin_to_rad

__all__ = [
    "PREDICTION_ROWS",
    "PREDICTION_COLUMNS",
    "source_design",
    "source_designs",
    "predicted_statistic",
    "explain_power",
]

#: The rows of the ``power`` set's patch files that :func:`explain_power` reads (pyarrow's
#: disjunctive form): the total's MHW rows at the optimal scale, and the source maps' pixel rows.
PREDICTION_ROWS = [
    [("component", "==", "total"), ("scale_offset_arcmin", "==", 0.0)],
    [("component", "==", "sources"), ("filter", "==", "pixel")],
]
#: The columns it reads.
PREDICTION_COLUMNS = ["channel", "case", "zone", "patch", "component", "filter", "k2", "k3", "k4", "skewness", "kurtosis"]
_ORDERS = (2, 3, 4)


def source_design(scales: dict, channel, pixel_arcmin: float) -> dict:
    """D_m = K^w_m / K_m of each MHW filter at its optimal scale (eq. 14; m = 2, 3, 4).

    Parameters
    ----------
    scales : dict
        The channel's optimal-scale file (``results/scales/<channel>.json``): ``<filter>`` ->
        ``scale_arcmin``.
    channel : psng.sky.instrument.Channel
        Its beam (gamma).
    pixel_arcmin : float
        Pixel side l (arcmin).

    Returns
    -------
    dict
        Filter -> {m: D_m} (dimensionless).
    """
    pixel_rad = float(arcmin_to_rad(pixel_arcmin))
    return {
        f: {
            m: mhw_cumulant_factor(m, mhw_order(f), float(arcmin_to_rad(scales[f]["scale_arcmin"])), pixel_rad, channel.gamma_rad)
            for m in _ORDERS
        }
        for f in MHW_FILTERS
    }


def source_designs(scale_files, channels, pixel_arcmin: float) -> dict:
    """:func:`source_design` of each channel from its optimal-scale file.

    Parameters
    ----------
    scale_files : list of str
        ``results/scales/<channel>.json``, in the order of ``channels``.
    channels : list of psng.sky.instrument.Channel
        The channels.
    pixel_arcmin : float
        Pixel side l (arcmin).

    Returns
    -------
    dict
        Channel name -> filter -> {m: D_m}.
    """
    import json

    out = {}
    for channel, path in zip(channels, scale_files, strict=True):
        with open(path) as f:
            out[channel.name] = source_design(json.load(f), channel, pixel_arcmin)
    return out


def predicted_statistic(statistic: str, background: dict, sources: dict, design: dict, scale: dict | None = None) -> np.ndarray:
    """The per-patch statistic of background plus sources (eqs 12, 14, 18-23).

    K_m = k_m(background) + scale_m D_m k_m(sources), m = 2, 3, 4; the skewness is
    K3 / K2^(3/2), the kurtosis K4 / K2^2 + 3.

    Parameters
    ----------
    statistic : str
        ``skewness`` (K3 / sigma^3) or ``kurtosis`` (K4 / sigma^4 + 3).
    background : dict
        ``k2``, ``k3``, ``k4``: the filtered background's sample cumulants per patch (arrays).
    sources : dict
        ``k2``, ``k3``, ``k4``: the same patches' unfiltered source cumulants.
    design : dict
        m -> D_m (:func:`source_design`), m = 2, 3, 4.
    scale : dict, optional
        m -> factor applied to the source cumulant k_m (default 1: our sources as simulated).

    Returns
    -------
    numpy.ndarray
        The statistic per patch.

    Raises
    ------
    ValueError
        If ``statistic`` is neither, or the summed variance is not positive.

    Examples
    --------
    >>> background = {"k2": [1.0], "k3": [0.0], "k4": [0.0]}
    >>> sources = {"k2": [0.5], "k3": [0.1], "k4": [0.2]}
    >>> design = {2: 2.0, 3: 1.0, 4: 3.0}
    >>> predicted_statistic("kurtosis", background, sources, design).tolist()  # 3 * 0.2 / 2^2 + 3
    [3.15]
    """
    scale = {} if scale is None else scale
    k = {m: np.asarray(background[f"k{m}"], float) + scale.get(m, 1.0) * design[m] * np.asarray(sources[f"k{m}"], float) for m in _ORDERS}
    if not np.all(k[2] > 0):
        raise ValueError(f"the filtered variance is not positive in {int(np.sum(~(k[2] > 0)))} patches")
    if statistic == "skewness":
        return k[3] / k[2] ** 1.5
    if statistic == "kurtosis":
        return k[4] / k[2] ** 2 + 3.0
    raise ValueError(f"unknown statistic {statistic!r} (known: skewness, kurtosis)")


def explain_power(
    table1: pd.DataFrame, rows: pd.DataFrame, designs: dict, paper_table1: pd.DataFrame, paper_table3: pd.DataFrame, channels
) -> pd.DataFrame:
    """Each MHW cell of Table 1 with sources: simulated, predicted twice, and the paper's power.

    Parameters
    ----------
    table1 : pandas.DataFrame
        Our Table 1 (``results/tables/table1_power.parquet``): power and thresholds per cell.
    rows : pandas.DataFrame
        The ``power`` set's rows :data:`PREDICTION_ROWS` (columns :data:`PREDICTION_COLUMNS`),
        the ``nosources`` case among them.
    designs : dict
        Channel name -> :func:`source_design`.
    paper_table1, paper_table3 : pandas.DataFrame
        The paper's Tables 1 (percent) and 3 (``k3_ps_mean``, ``k4_ps_mean`` per flux limit).
    channels : list of psng.sky.instrument.Channel
        Ours, matched to the paper's rows by frequency.

    Returns
    -------
    pandas.DataFrame
        One row per channel, flux limit, MHW filter and statistic: ``power`` (simulated),
        ``power_high``, ``power_low`` (per zone), ``power_pred``, ``power_pred_paper_kps``,
        ``power_paper`` (fractions; NaN where the paper has none); in percentage points
        ``diff_pct`` (ours - paper), ``pred_error_pct`` (predicted - simulated), ``counts_pct``
        (predicted with our K_ps - with the paper's), ``residual_pct`` (diff - counts) and
        ``counts_share`` (counts / diff); ``k3_ps_ours``, ``k4_ps_ours``, ``k3_ps_ratio``,
        ``k4_ps_ratio`` (paper / ours); ``beyond_2_sigma`` (as the summary's Table 1 section),
        ``paper_example`` (the paper's half-sky example cell) and ``flagged`` (either).

    Raises
    ------
    ValueError
        If a channel has no ``nosources`` rows, or a case's patches have no background.
    """
    comparison = paper_differences(paper_comparison(table1, paper_table1, channels))
    beyond = {(r.channel, r.case, r["filter"], r.statistic): bool(r.beyond_2_sigma) for _, r in comparison.iterrows()}
    paper_pct = {(r.channel, r.case, r["filter"], r.statistic): r.paper_pct for _, r in comparison.iterrows()}
    out = []
    for channel in channels:
        rows_ch = rows[rows["channel"] == channel.name]
        total = rows_ch[(rows_ch["component"] == "total") & rows_ch["filter"].isin(MHW_FILTERS)]
        background = total[total["case"] == CASE_NOSOURCES].set_index(["filter", "zone", "patch"]).sort_index()
        if background.empty:
            raise ValueError(f"{channel.name}: no rows of the {CASE_NOSOURCES!r} case: the prediction needs its backgrounds")
        paper_kps = channel.paper_rows(paper_table3)
        tab = table1[(table1["channel"] == channel.name) & table1["filter"].isin(MHW_FILTERS)]
        for case in sorted({c for c in rows_ch["case"].unique() if case_flux_limit(c) is not None}, key=case_flux_limit):
            flux = case_flux_limit(case)
            src = rows_ch[(rows_ch["case"] == case) & (rows_ch["component"] == "sources")].set_index(["zone", "patch"]).sort_index()
            ours = {m: float(src[f"k{m}"].mean()) for m in (3, 4)}
            ref = paper_kps[np.isclose(paper_kps["flux_limit_jy"], flux)]
            ratio = {m: float(ref[f"k{m}_ps_mean"].iloc[0]) / ours[m] if len(ref) else np.nan for m in (3, 4)}
            zones = src.index.get_level_values("zone").to_numpy()
            for f in MHW_FILTERS:
                try:
                    bg = background.loc[f].loc[src.index]
                except KeyError as err:
                    raise ValueError(f"{channel.name} {case}: patches without a {CASE_NOSOURCES!r} background ({err})") from err
                sim = total[(total["case"] == case) & (total["filter"] == f)].set_index(["zone", "patch"]).loc[src.index]
                for statistic in TEST_STATISTICS:
                    cell = tab[(tab["case"] == case) & (tab["filter"] == f) & (tab["statistic"] == statistic)]
                    if cell.empty:
                        continue
                    cell = cell.iloc[0]
                    limit = np.array([cell[f"threshold_{z}"] for z in zones], dtype=float)
                    pred = predicted_statistic(statistic, bg, src, designs[channel.name][f])
                    key = (channel.name, case, f, statistic)
                    row = dict(channel=channel.name, case=case, flux_limit_jy=flux, filter=f, statistic=statistic)
                    row["power"] = float(cell["power"])
                    above = sim[statistic].to_numpy() > limit
                    for z in NOISE_ZONES:
                        row[f"power_{z}"] = float(np.mean(above[zones == z])) if np.any(zones == z) else np.nan
                    row["power_pred"] = float(np.mean(pred > limit))
                    if np.all(np.isfinite(list(ratio.values()))):
                        pred_paper = predicted_statistic(statistic, bg, src, designs[channel.name][f], ratio)
                        row["power_pred_paper_kps"] = float(np.mean(pred_paper > limit))
                    else:
                        row["power_pred_paper_kps"] = np.nan
                    row["power_paper"] = paper_pct.get(key, np.nan) / 100.0
                    out.append(
                        row
                        | dict(
                            k3_ps_ours=ours[3],
                            k4_ps_ours=ours[4],
                            k3_ps_ratio=ratio[3],
                            k4_ps_ratio=ratio[4],
                            beyond_2_sigma=beyond.get(key, False),
                            paper_example=_is_paper_example(channel, flux, f, statistic),
                        )
                    )
    table = pd.DataFrame(out)
    if table.empty:
        return table
    table["diff_pct"] = 100 * (table["power"] - table["power_paper"])
    table["pred_error_pct"] = 100 * (table["power_pred"] - table["power"])
    table["counts_pct"] = 100 * (table["power_pred"] - table["power_pred_paper_kps"])
    table["residual_pct"] = table["diff_pct"] - table["counts_pct"]
    table["counts_share"] = table["counts_pct"] / table["diff_pct"]
    table["flagged"] = table["beyond_2_sigma"] | table["paper_example"]
    return table


def _is_paper_example(channel, flux_limit_jy: float, filter_name: str, statistic: str) -> bool:
    """Whether a cell is the paper's half-sky example (:data:`~psng.analysis.power.PAPER_EXAMPLE_CELL`)."""
    ghz, flux, f, s = PAPER_EXAMPLE_CELL
    return bool(np.isclose(channel.frequency_ghz, ghz) and np.isclose(flux_limit_jy, flux) and filter_name == f and statistic == s)
