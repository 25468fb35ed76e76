"""The flat and the spherical Monte Carlo side by side: the section that ``snakemake sphere`` adds to
the summary in ``results/sphere/summary.md`` (rule sphere_comparison), generated from both runs' tables."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from psng.analysis.power_table import detection_limits
from psng.labels import MHW_FILTERS, mhw_order
from psng.outputs.markdown import fmt, markdown_table
from psng.theory import mhw_cumulant_factor
from psng.units import arcmin_to_rad

__all__ = ["power_side_by_side", "detection_side_by_side", "errors_side_by_side", "source_response", "comparison_section", "comparison_job"]


def power_side_by_side(flat: pd.DataFrame, sphere: pd.DataFrame) -> pd.DataFrame:
    """Per channel, case, MHW filter and statistic: the power of the flat patches (Table 1)
    and of the spherical regions, and their difference in units of the combined binomial error."""
    keys = ["channel", "case", "filter", "statistic"]
    f = flat[flat["filter"].isin(MHW_FILTERS)][keys + ["flux_limit_jy", "power", "power_lo", "power_hi", "half_sky_detection_prob"]]
    s = sphere[keys + ["power", "power_lo", "power_hi", "half_sky_detection_prob", "n_regions"]]
    both = f.merge(s, on=keys, suffixes=("_flat", "_sphere"))
    err = np.hypot((both["power_hi_flat"] - both["power_lo_flat"]) / 2, (both["power_hi_sphere"] - both["power_lo_sphere"]) / 2)
    both["difference_in_errors"] = (both["power_sphere"] - both["power_flat"]) / err.where(err > 0)
    return both.drop(columns=["power_lo_flat", "power_hi_flat", "power_lo_sphere", "power_hi_sphere"])


def detection_side_by_side(flat: pd.DataFrame, sphere: pd.DataFrame) -> pd.DataFrame:
    """The lowest flux limit a half sky detects, per channel, from the MHW tests: flat and sphere."""
    f = detection_limits(flat[flat["filter"].isin(MHW_FILTERS)].assign(dwt_level=np.nan))
    s = detection_limits(sphere.assign(dwt_level=np.nan))
    f, s = f[f["family"] == "MHW"], s[s["family"] == "MHW"]
    return f.drop(columns="family").merge(s.drop(columns="family"), on="channel", suffixes=("_flat", "_sphere"))


def errors_side_by_side(flat3: pd.DataFrame, flat5: pd.DataFrame, sphere3: pd.DataFrame, estimator: str) -> pd.DataFrame:
    """Per channel and flux limit: the scatter of K3, K4 (and alpha) over the flat half skies
    and over the spherical skies (each sky's kept sky is a half sky), with the means."""
    f3 = flat3[flat3["estimator"] == estimator][["channel", "flux_limit_jy", "k3_mean", "k3_rms", "k4_mean", "k4_rms"]]
    f5 = flat5[flat5["estimator"] == estimator][["channel", "flux_limit_jy", "alpha_mean", "alpha_rms"]]
    flat = f3.merge(f5, on=["channel", "flux_limit_jy"], how="left")
    s = sphere3[sphere3["estimator"] == estimator][
        ["channel", "flux_limit_jy", "skies", "k3_mean", "k3_rms", "k3_true", "k4_mean", "k4_rms", "k4_true", "alpha_mean", "alpha_rms"]
    ]
    return flat.merge(s, on=["channel", "flux_limit_jy"], suffixes=("_flat", "_sphere"))


def source_response(flat_scales: dict, sphere_scales: dict, fwhm_arcmin: dict, window_l: np.ndarray, pixel_arcmin: float) -> pd.DataFrame:
    """Per channel and MHW filter at R_opt: the filtered map's K3 and K4 per unit source cumulant
    K_ps (eq. 14, A_p^(m-1) int K^m) on the flat patches and on the sphere, and their ratios.

    The flat patches' sources see the beam alone (eq. 14 at the flat R_opt,
    :func:`psng.theory.mhw_cumulant_factor`, as the flat cumulant fit uses it). The sphere's are
    pixel-averaged over HEALPix pixels as in Planck maps: their kernel is f_l b_l w_l at the
    sphere's R_opt (:meth:`psng.sphere.filters.SphereKernel.cumulant_factor`, as
    :func:`psng.sphere.tables.design_matrix` uses it). ``k3_ratio`` = d3_sphere / d3_flat is the
    fraction of the flat patches' filtered K3 that the same sources give the sphere's filtered
    map; ``k3_ratio_without_w_l`` the same with the sphere's kernel f_l b_l (the share of the
    scales alone: the pixel window is the rest).

    Parameters
    ----------
    flat_scales, sphere_scales : dict
        Channel -> the optimal-scale file of rule optimal_scales (flat; ``gamma_arcmin`` and per
        filter ``scale_arcmin``) and of rule sphere_scales (per filter ``scale_arcmin``).
    fwhm_arcmin : dict
        Channel -> beam FWHM (arcmin).
    window_l : numpy.ndarray
        The sphere's pixel window w_l, l = 0 ... lmax at least (lmax = 3 nside - 1).
    pixel_arcmin : float
        The side of the paper's pixel (arcmin; A_p of eq. 14).

    Returns
    -------
    pandas.DataFrame
        ``channel``, ``filter``, ``scale_arcmin_flat``, ``scale_arcmin_sphere`` and per m = 3, 4:
        ``d{m}_flat``, ``d{m}_sphere`` (dimensionless), ``k{m}_ratio``, ``k{m}_ratio_without_w_l``.
    """
    from psng.sphere.filters import SphereKernel, map_window
    from psng.sphere.tables import design_matrix

    pixel = float(arcmin_to_rad(pixel_arcmin))
    lmax = int(sphere_scales[next(iter(sphere_scales))]["lmax"])
    out = []
    for channel in sorted(sphere_scales):
        flat, sph = flat_scales[channel], sphere_scales[channel]
        gamma = float(arcmin_to_rad(flat["gamma_arcmin"]))
        cols = pd.DataFrame({"filter": list(MHW_FILTERS), "scale_arcmin": [float(sph[f]["scale_arcmin"]) for f in MHW_FILTERS]})
        designs = {}
        windows = {"sphere": map_window(fwhm_arcmin[channel], lmax, window_l), "no_w_l": map_window(fwhm_arcmin[channel], lmax, None)}
        for name, window in windows.items():
            kernels = {(f, r): SphereKernel.mhw(mhw_order(f), r, window) for f, r in zip(cols["filter"], cols["scale_arcmin"], strict=True)}
            designs[name] = design_matrix(cols, kernels, pixel_arcmin).set_index("filter")
        for filt, r_sphere in zip(cols["filter"], cols["scale_arcmin"], strict=True):
            r_flat = float(flat[filt]["scale_arcmin"])
            row = {"channel": channel, "filter": filt, "scale_arcmin_flat": r_flat, "scale_arcmin_sphere": r_sphere}
            for m in (3, 4):
                d_flat = mhw_cumulant_factor(m, mhw_order(filt), float(arcmin_to_rad(r_flat)), pixel, gamma)
                d_sphere, d_no_w = designs["sphere"].loc[filt, f"d{m}"], designs["no_w_l"].loc[filt, f"d{m}"]
                row.update({f"d{m}_flat": d_flat, f"d{m}_sphere": d_sphere})
                row.update({f"k{m}_ratio": d_sphere / d_flat, f"k{m}_ratio_without_w_l": d_no_w / d_flat})
            out.append(row)
    return pd.DataFrame(out)


def comparison_section(
    sphere_table1: pd.DataFrame,
    sphere_table3: pd.DataFrame,
    table1: pd.DataFrame,
    table3: pd.DataFrame,
    table5: pd.DataFrame,
    sphere: dict,
    estimator: str,
    response: pd.DataFrame,
) -> str:
    """The Markdown section (module docstring).

    Parameters
    ----------
    sphere_table1, sphere_table3 : pandas.DataFrame
        The spherical Tables 1 and 3/5 (rule sphere_tables).
    table1, table3, table5 : pandas.DataFrame
        The flat Tables 1, 3 and 5.
    sphere : dict
        ``nside``, ``b_min_deg``, ``region_nside`` of the ``sphere`` config block.
    estimator : str
        The cumulant fit's estimator shown (the flat default).
    response : pandas.DataFrame
        :func:`source_response` of the channels.

    Returns
    -------
    str
        The section, starting with its heading.
    """
    from psng.sphere.healpix import pixel_side_arcmin

    t1 = sphere_table1
    n_regions = int(t1["regions_per_sky"].iloc[0]) if not t1.empty else 0
    skies = int(t1["skies"].max()) if not t1.empty else 0
    power = power_side_by_side(table1, t1)
    beyond = power["difference_in_errors"].abs() > 2
    lines = [
        "## The sphere: the flat and the full-sky Monte Carlo side by side (predicted; beyond the paper)",
        "",
        f"Generated by rule `sphere_comparison` from `results/sphere/tables/` and `results/tables/`. The full-sky Monte Carlo "
        f"(`snakemake sphere`): {skies} skies per channel at nside {sphere['nside']}, every case of a sky from the same CMB, "
        f"noise and foregrounds; statistics on the {n_regions} superpixels of nside {sphere['region_nside']} wholly at "
        f"|b| >= {fmt(sphere['b_min_deg'])} deg (each {fmt(4 * np.pi / (12 * sphere['region_nside'] ** 2) * np.degrees(1) ** 2, 4)} deg^2, "
        "the paper's patch is 163.8 deg^2) and on the whole kept sky, the paper's half sky. The counts and foreground models are the "
        "flat run's (the counts calibrated on the paper's Table 3, the foregrounds on its Table 2): the spherical numbers are "
        "predictions of the same models on another geometry, not tests against the paper.",
        "",
        "### Half-sky detection limits (MHW tests)",
        "",
        markdown_table(detection_side_by_side(table1, t1)),
        "",
        f"### Table 1: power per patch (flat) and per region (sphere); {int(beyond.sum())} of {len(power)} cells "
        "differ by more than 2 combined errors",
        "",
        markdown_table(power[power["case"] != "gaussian"]),
        "",
        "### What the same sources give each filtered map (computed from the two kernels, not fitted)",
        "",
        "The flat patches put each source's flux into the 3' pixel that holds it and then apply the beam (eq. 28): their "
        "filtered K3, K4 per unit source cumulant are eq. 14 at the flat R_opt, the beam alone. The sphere's sources are "
        f"pixel-averaged over HEALPix pixels of nside {sphere['nside']} ({fmt(pixel_side_arcmin(sphere['nside']), 3)}' "
        "on a side), as in Planck maps: their kernel is f_l b_l w_l at the sphere's R_opt. `k3_ratio`, `k4_ratio`: the "
        "sphere's filtered K3, K4 over the flat's for the same sources; `_without_w_l`: the same without the pixel window "
        "(the share of the two optimal scales alone). Where a ratio is below 1 the sources weigh less against the same "
        "CMB and noise on the sphere, which lowers the power where it is not saturated; the larger regions raise it.",
        "",
        markdown_table(response),
        "",
        f"### Tables 3 and 5: K3, K4 and alpha over half skies (flat) and skies (sphere), estimator `{estimator}`",
        "",
        markdown_table(errors_side_by_side(table3, table5, sphere_table3, estimator)),
        "",
    ]
    return "\n".join(lines)


def comparison_job(files: dict, params: dict) -> str:
    """Rule sphere_comparison: the flat-vs-sphere section of ``results/sphere/summary.md`` (this module).

    Parameters
    ----------
    files : dict
        ``sphere_table1``, ``sphere_table3`` (rule sphere_tables), ``table1``, ``table3``,
        ``table5`` (the flat tables), ``scales`` (the flat optimal-scale files),
        ``sphere_scales`` (rule sphere_scales' files) and ``window`` (the pixel window).
    params : dict
        ``sphere`` (nside, b_min_deg, region_nside), ``estimator``, ``instrument`` (beam per channel) and
        ``pixel_arcmin``.

    Returns
    -------
    str
        The Markdown section (:func:`psng.outputs.sphere.comparison_section`), with the source
        response (:func:`psng.outputs.sphere.source_response`).
    """
    from psng.sphere.jobs import read_window

    def by_channel(paths):
        return {data["channel"]: data for data in (json.loads(Path(p).read_text()) for p in np.atleast_1d(paths))}

    lmax = 3 * int(params["sphere"]["nside"]) - 1
    window = read_window(np.atleast_1d(files["window"])[0], lmax)
    fwhm = {channel: beam["fwhm_arcmin"] for channel, beam in params["instrument"].items()}
    response = source_response(by_channel(files["scales"]), by_channel(files["sphere_scales"]), fwhm, window, params["pixel_arcmin"])
    print(response.to_string())
    tables = {k: pd.read_csv(files[k]) for k in ("sphere_table1", "sphere_table3", "table1", "table3", "table5")}
    return comparison_section(
        tables["sphere_table1"],
        tables["sphere_table3"],
        tables["table1"],
        tables["table3"],
        tables["table5"],
        params["sphere"],
        params["estimator"],
        response,
    )
