"""Tables 1, 3 and 5 of the paper on the sphere, from the rows of the full-sky Monte Carlo.

- **Table 1** (:func:`power_table`): the power of the one-sided skewness and kurtosis tests of
  MHW1-3 at the optimal scale on the regions (:mod:`psng.sphere.regions`), the threshold the
  (1 - significance) quantile of the ``gaussian`` case's regions pooled over skies and zones
  (as the flat default, ``per_zone_thresholds: false``); ``nosources`` is the false alarm with
  foregrounds.  The half-sky detection probability is the paper's: a sky's kept sky (|b| >= 30
  deg, half the sphere) is declared non-Gaussian when more of its regions than the critical
  count exceed the threshold (:func:`psng.analysis.power.half_sky_detection`, n = the regions
  of a sky), computed from the power, and beside it the share of simulated skies that did.
- **Table 3** (:func:`cumulant_table`): K3 and K4 of the point sources per sky from the whole
  kept sky, the GLS fit of section 4.1 (eqs 24-25) over MHW1-3 at R_opt + the offsets: the
  filtered K_m of each column less what the Gaussian sky gives it (``gaussian_total``: the
  mean over skies of the ``gaussian`` case's total; ``noise_only``: of its noise component,
  the paper's), against the design d = A_p^(m-1) int K^m dOmega (the sphere's eq. 14 in the
  paper's units: the K_ps of a map of 3' pixels, A_p = (3')^2, so that the numbers compare
  with the paper's Table 3), with the covariance of the columns from the ``gaussian`` regions
  scaled to the kept sky (regions of the filtered maps are independent: their correlation
  length, a few R, is far below a region's 14.7 deg).  The truth is the counts model's
  A_p^(1-m) g^m int_0^S_lim S^m dn/dS dS.
- **Table 5** (:func:`powerlaw_table`): alpha and A of dn/dS = A S^-alpha from each sky's K3,
  K4 (eqs 32-34, :func:`psng.theory.powerlaw_from_cumulants`), their mean, scatter over skies
  and error of the mean; a sky outside the equations' domain is excluded and counted, as on the
  flat patches.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, gls_fit, unsolvable_counts
from psng.analysis.power import half_sky_verdict, optimal_mhw, run_tests, wide_statistics
from psng.labels import CASE_GAUSSIAN, CASE_NOSOURCES, MHW_FILTERS, case_flux_limit, mhw_order
from psng.sphere.regions import WHOLE_SKY
from psng.theory import mhw_cumulant_factor, powerlaw_from_cumulants
from psng.units import arcmin_to_rad, flux_to_temperature_factor

__all__ = ["power_table", "design_matrix", "cumulant_table", "kept_over_region", "whole_sky_values", "powerlaw_table", "source_response"]


def power_table(
    rows: pd.DataFrame, significance: float, confidence: float, interval: str, rule: str, detection_probability: float
) -> pd.DataFrame:
    """Table 1 on the sphere (module docstring): :func:`psng.analysis.power.run_tests` on the regions.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of :data:`psng.sphere.montecarlo.SPHERE_SCHEMA` of one or more channels.
    significance : float
        The tests' size (the threshold's quantile is 1 - significance; the half-sky test's
        false-alarm probability aimed at).
    confidence : float
        The confidence level of the binomial interval of each power (config ``tests.confidence``).
    interval : str
        ``wilson`` or ``clopper-pearson``.
    rule : str
        The half-sky critical count's rule (``nearest``, the paper's, or ``strict``).
    detection_probability : float
        A case is detected (``half_sky_detects``) when its half-sky detection probability
        reaches this (config ``tests.half_sky_detection_probability``).

    Returns
    -------
    pandas.DataFrame
        One row per channel, case (``nosources`` and each flux limit), filter and statistic:
        ``threshold``, ``n_null``, ``n_regions``, ``n_exceed``, ``power`` (+ interval),
        ``skies``, ``regions_per_sky``, ``half_sky_critical_count``,
        ``half_sky_detection_prob``, ``skies_detected`` (the share of skies whose count
        exceeded the critical count) and ``half_sky_detects``.

    Raises
    ------
    ValueError
        If a channel has no ``gaussian`` regions, or a statistic is not finite.
    """
    tested = rows[(rows["region"] != WHOLE_SKY) & optimal_mhw(rows)]
    wide = wide_statistics(tested, ["channel", "case", "sky", "region"], ["filter"])
    out = []
    for channel in sorted(wide.index.get_level_values("channel").unique()):
        block = wide.xs(channel, level="channel")
        cases = block.index.get_level_values("case").unique()
        if CASE_GAUSSIAN not in cases:
            raise ValueError(f"{channel}: no gaussian regions to take the threshold from")
        null = block.xs(CASE_GAUSSIAN, level="case")
        per_sky = int(null.groupby(level="sky").size().iloc[0])
        for case in (c for c in cases if c != CASE_GAUSSIAN):
            for result in run_tests(null, block.xs(case, level="case"), significance=significance, per_zone=False, zone=None):
                lo, hi = result.interval(confidence=confidence, method=interval)
                verdict = half_sky_verdict(
                    result.power, per_sky, significance=significance, rule=rule, detection_probability=detection_probability
                )
                counts = result.counts("sky")
                out.append(
                    {
                        "channel": channel,
                        "case": case,
                        "flux_limit_jy": case_flux_limit(case),
                        "filter": result.test[0],
                        "statistic": result.test[-1],
                        "threshold": result.thresholds["all"],
                        "n_null": result.n_null,
                        "n_regions": result.n,
                        "n_exceed": result.n_exceed,
                        "power": result.power,
                        "power_lo": lo,
                        "power_hi": hi,
                        "skies": int(counts.size),
                        "regions_per_sky": per_sky,
                        "half_sky_critical_count": verdict["half_sky_critical_count"],
                        "half_sky_detection_prob": float(verdict["half_sky_detection_prob"]),
                        "skies_detected": float(np.mean(counts > verdict["half_sky_critical_count"])),
                        "half_sky_detects": bool(verdict["half_sky_detects"]),
                    }
                )
    table = pd.DataFrame(out)
    order = {CASE_NOSOURCES: -1.0}
    table["_order"] = [order.get(c, f) for c, f in zip(table["case"], table["flux_limit_jy"].fillna(-1.0), strict=True)]
    return table.sort_values(["channel", "_order", "filter", "statistic"]).drop(columns="_order").reset_index(drop=True)


def design_matrix(columns: pd.DataFrame, kernels: dict, pixel_arcmin: float) -> pd.DataFrame:
    """The design d_c = A_p^(m-1) int K_c^m dOmega of each fit column c for m = 3, 4.

    Parameters
    ----------
    columns : pandas.DataFrame
        ``filter``, ``scale_arcmin`` of each column, in the fit's order.
    kernels : dict
        (filter, scale_arcmin) -> :class:`psng.sphere.filters.SphereKernel`.
    pixel_arcmin : float
        The side of the paper's pixel the K_ps are for (arcmin).

    Returns
    -------
    pandas.DataFrame
        ``d3``, ``d4`` per column (sr^0: A_p^(m-1) sr^(1-m)).
    """
    area = float(arcmin_to_rad(pixel_arcmin)) ** 2
    d = {
        m: [area ** (m - 1) * kernels[(f, s)].cumulant_factor(m) for f, s in zip(columns["filter"], columns["scale_arcmin"], strict=True)]
        for m in (3, 4)
    }
    return columns.assign(d3=d[3], d4=d[4])


def cumulant_table(rows: pd.DataFrame, kernels: dict, counts, frequency_ghz: float, pixel_arcmin: float) -> pd.DataFrame:
    """Table 3 on the sphere for one channel: K3, K4 of the sources per sky (module docstring).

    Parameters
    ----------
    rows : pandas.DataFrame
        The channel's rows of :data:`psng.sphere.montecarlo.SPHERE_SCHEMA`.
    kernels : dict
        (filter, scale_arcmin) -> the column's kernel (:class:`psng.sphere.filters.SphereKernel`).
    counts : psng.sky.counts.SourceCounts
        The counts the skies were drawn from (the truth).
    frequency_ghz : float
        The channel's frequency (GHz; g of eq. 28).
    pixel_arcmin : float
        The side of the paper's pixel (arcmin; the K_ps' units, A_p = pixel^2).

    Returns
    -------
    pandas.DataFrame
        Per estimator, flux limit (Jy) and sky: ``k3``, ``k4`` (fitted; (Delta T / T)^3,
        (Delta T / T)^4 of a map of ``pixel_arcmin`` pixels), ``k3_error``, ``k4_error`` (GLS),
        ``k3_true``, ``k4_true``, ``alpha`` (dimensionless), ``amplitude`` (A, Jy^(alpha-1)
        sr^-1; eqs 32-34, NaN outside their domain), ``excluded`` (why, '' where solved:
        :func:`psng.theory.powerlaw_from_cumulants`) and the fit's ``chi2_k3``, ``chi2_k4``
        (dimensionless), ``n_columns``.
    """
    sky = rows[(rows["region"] == WHOLE_SKY) & rows["filter"].isin(MHW_FILTERS)]
    regions = rows[(rows["region"] != WHOLE_SKY) & rows["filter"].isin(MHW_FILTERS)]
    cols = sky[["filter", "scale_arcmin"]].drop_duplicates().sort_values(["filter", "scale_arcmin"]).reset_index(drop=True)
    design = design_matrix(cols, kernels, pixel_arcmin)
    key = list(zip(cols["filter"], cols["scale_arcmin"], strict=True))
    g = float(flux_to_temperature_factor(frequency_ghz))
    area = float(arcmin_to_rad(pixel_arcmin)) ** 2
    null = regions[(regions["case"] == CASE_GAUSSIAN) & (regions["component"] == "total")]
    n_kept_over_region = kept_over_region(rows)
    out = []
    for m in (3, 4):
        wide = null.pivot_table(index=["sky", "patch"], columns=["filter", "scale_arcmin"], values=f"k{m}")[key]
        cov = np.cov(wide.to_numpy(), rowvar=False) / n_kept_over_region
        d = design[f"d{m}"].to_numpy()
        for estimator, component in ESTIMATORS.items():
            base = sky[(sky["case"] == CASE_GAUSSIAN) & (sky["component"] == component)]
            offset = whole_sky_values(base, f"k{m}", key).mean().to_numpy()
            cases = sky[sky["flux_limit_jy"].notna() & (sky["component"] == "total")]
            for s_lim, cell in cases.groupby("flux_limit_jy"):
                values = whole_sky_values(cell, f"k{m}", key)
                fit = gls_fit(values.to_numpy() - offset, d, cov)
                true = area ** (1 - m) * g**m * counts.moment(float(m), float(s_lim))
                for k, est, chi2 in zip(values.index, fit.estimate, fit.chi2, strict=True):
                    out.append(
                        {
                            "estimator": estimator,
                            "flux_limit_jy": float(s_lim),
                            "sky": int(k),
                            "m": m,
                            "k": float(est),
                            "error": float(fit.error),
                            "true": true,
                            "chi2": float(chi2),
                            "n_columns": len(key),
                        }
                    )
    long = pd.DataFrame(out)
    wide = long.pivot_table(index=["estimator", "flux_limit_jy", "sky", "n_columns"], columns="m", values=["k", "error", "true", "chi2"])
    wide.columns = [f"{name}{m}" if name == "k" else f"k{m}_{name}" if name != "chi2" else f"chi2_k{m}" for name, m in wide.columns]
    wide = wide.reset_index()
    law = powerlaw_from_cumulants(wide["k3"].to_numpy(), wide["k4"].to_numpy(), wide["flux_limit_jy"].to_numpy(), g, area)
    return wide.assign(alpha=law.alpha, amplitude=law.amplitude, excluded=law.reason)


def whole_sky_values(rows: pd.DataFrame, stat: str, key: list) -> pd.DataFrame:
    """The whole kept sky's ``stat`` per sky and fit column: what the fit of a sky (or a map) reads.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of one case and component (:data:`psng.sphere.montecarlo.SPHERE_SCHEMA`, or a map's).
    stat : str
        The column, e.g. ``k3``.
    key : list of tuple
        The fit columns (filter, scale_arcmin), in the fit's order.

    Returns
    -------
    pandas.DataFrame
        Index ``sky``, one column per entry of ``key``.
    """
    whole = rows[(rows["region"] == WHOLE_SKY) & rows["filter"].isin(MHW_FILTERS)]
    return whole.pivot_table(index="sky", columns=["filter", "scale_arcmin"], values=stat)[key]


def kept_over_region(rows: pd.DataFrame) -> float:
    """Pixels of the kept sky over pixels of a region: the covariance of a whole-sky K_m is a region's over this.

    The regions of the filtered maps are nearly independent (their correlation length, a few R,
    is far below a region's size), so the kept sky's K_m averages kept / region of them.

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows of one map size with ``region`` and ``n_pixels`` (the whole kept sky's and the regions').

    Returns
    -------
    float
        Kept pixels / region pixels.

    Raises
    ------
    ValueError
        If the kept sky or the regions have more than one size.
    """
    whole = rows.loc[rows["region"] == WHOLE_SKY, "n_pixels"].unique()
    part = rows.loc[rows["region"] != WHOLE_SKY, "n_pixels"].unique()
    if whole.size != 1 or part.size != 1:
        raise ValueError(f"rows of one map size expected: kept sky {whole.tolist()} and region {part.tolist()} pixels")
    return float(whole[0]) / float(part[0])


def powerlaw_table(per_sky: pd.DataFrame) -> pd.DataFrame:
    """Tables 3 and 5 on the sphere: K3, K4, alpha and A over skies, per estimator and flux limit.

    Per channel, estimator and flux limit: the mean over skies of K3, K4 and of the power law's
    alpha and A (eqs 32-34), their scatter (rms over skies) and the error of the mean
    (rms / sqrt(skies)), beside the truth of K3, K4 and the mean GLS error.  A sky outside
    the domain of eqs 32-34 (``excluded`` of :func:`cumulant_table`) is left out of alpha and A
    and counted (:func:`psng.analysis.cumulant_fit.unsolvable_counts`, as the flat Table 5).

    Parameters
    ----------
    per_sky : pandas.DataFrame
        :func:`cumulant_table`'s rows (one or more channels, a ``channel`` column).

    Returns
    -------
    pandas.DataFrame
        One row per channel, estimator and flux limit (``flux_limit_jy``, Jy): ``skies``;
        ``<q>_mean``, ``<q>_rms`` (NaN for one sample), ``<q>_error_of_mean`` for q = ``k3``,
        ``k4`` ((Delta T / T)^3, (Delta T / T)^4 of the paper's pixel; over every sky),
        ``alpha`` (dimensionless), ``amplitude`` (Jy^(alpha-1) sr^-1; over the skies eqs 32-34
        solve); ``k3_true``, ``k4_true``, ``k3_gls_error``, ``k4_gls_error`` and
        ``k3_bias_in_errors``, ``k4_bias_in_errors`` ((mean - true) / error of the mean,
        dimensionless); ``n_defined``, ``n_excluded``, ``excluded_half_skies`` ("sky:reason").
    """
    by = ["channel", "estimator", "flux_limit_jy"]
    counts = unsolvable_counts(per_sky, by, "sky")
    out = []
    for (channel, estimator, s_lim), cell in per_sky.groupby(by, sort=True):
        row = {"channel": channel, "estimator": estimator, "flux_limit_jy": s_lim, "skies": int(cell.shape[0])}
        for q in ("k3", "k4", "alpha", "amplitude"):
            x = cell[q].to_numpy(dtype=float)
            x = x[np.isfinite(x)]
            n = x.size
            row[f"{q}_mean"] = float(np.mean(x)) if n else float("nan")
            row[f"{q}_rms"] = float(np.std(x, ddof=1)) if n > 1 else float("nan")
            row[f"{q}_error_of_mean"] = row[f"{q}_rms"] / np.sqrt(n) if n else float("nan")
        for m in (3, 4):
            row[f"k{m}_true"] = float(cell[f"k{m}_true"].iloc[0])
            row[f"k{m}_gls_error"] = float(cell[f"k{m}_error"].mean())
            row[f"k{m}_bias_in_errors"] = (row[f"k{m}_mean"] - row[f"k{m}_true"]) / row[f"k{m}_error_of_mean"]
        out.append(row | counts.loc[(channel, estimator, s_lim)].to_dict())
    return pd.DataFrame(out)


def source_response(flat_scales: dict, sphere_scales: dict, fwhm_arcmin: dict, window_l: np.ndarray, pixel_arcmin: float) -> pd.DataFrame:
    """The eq. 14 factors at R_opt of the flat patches and of the sphere, per channel and MHW filter, and their ratios.

    The filtered map's K3 and K4 per unit source cumulant K_ps (A_p^(m-1) int K^m). The flat
    patches' sources see the beam alone (eq. 14 at the flat R_opt,
    :func:`psng.theory.mhw_cumulant_factor`, as the flat cumulant fit uses it). The sphere's are
    pixel-averaged over HEALPix pixels as in Planck maps: their kernel is f_l b_l w_l at the
    sphere's R_opt (:meth:`psng.sphere.filters.SphereKernel.cumulant_factor`, as
    :func:`design_matrix` uses it). ``k3_ratio`` = d3_sphere / d3_flat is the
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
