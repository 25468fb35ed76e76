"""Tables 1, 3 and 5 on the sphere, for the full-sky Monte Carlo and for a user's map.

Table 1 (:func:`power_table`; a map's :func:`gaussianity`) runs the flat path's tests on the regions;
Tables 3 and 5 (:func:`cumulant_table`, :func:`powerlaw_table`; a map's :class:`CumulantFit`) fit
eqs 24-25 on the whole kept sky and solve eqs 32-34.  The models: ``docs/models.md``, "The whole
sphere" (Tables on the sphere) and "A user's HEALPix map" (the tests, the fit).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, gls_fit, unsolvable_counts
from psng.analysis.power import CombinedTest, exceedance_p_value, half_sky_verdict, optimal_mhw, run_tests, wide_statistics
from psng.labels import CASE_GAUSSIAN, CASE_NOSOURCES, MHW_FILTERS, TEST_STATISTICS, case_flux_limit, case_label, mhw_order
from psng.sphere.regions import WHOLE_SKY
from psng.theory import mhw_cumulant_factor, powerlaw_from_cumulants
from psng.units import arcmin_to_rad, flux_to_temperature_factor

__all__ = [
    "power_table",
    "gaussianity",
    "design_matrix",
    "cumulant_table",
    "kept_over_region",
    "whole_sky_values",
    "powerlaw_table",
    "CumulantFit",
    "source_response",
]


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


def _test_table(rows: pd.DataFrame) -> pd.DataFrame:
    """The regions' sample of MHW1-3 at R_opt: index (sky, region), columns (filter, statistic)."""
    tested = rows[(rows["region"] != WHOLE_SKY) & optimal_mhw(rows)]
    wide = wide_statistics(tested, ["sky", "region"], ["filter"])
    return wide[[(f, s) for f in MHW_FILTERS for s in TEST_STATISTICS]]


def gaussianity(map_rows: pd.DataFrame, null_rows: pd.DataFrame, significance: float, flux_limit_jy: float | None = None) -> pd.DataFrame:
    """The tests on a map's regions: per test, the regions above the null's threshold and their p-value.

    Table 1's engine (:func:`psng.analysis.power.run_tests`) with the map as the sample: per
    filter (MHW1-3 at R_opt) and statistic (skewness, kurtosis), the map's regions above the
    null's 1 - significance quantile over all its regions, the binomial probability of at least
    that many (``p_value``, the regions taken as independent,
    :func:`psng.analysis.power.exceedance_p_value`) and ``detected`` (p_value < significance).
    ``null_count_sd``: the spread over the null's skies of their count above the threshold,
    beside the binomial one (``binomial_sd``).  The combined row (filter ``combined``) is Table
    1's (:class:`psng.analysis.power.CombinedTest`): trained on the null's regions of even
    position in their sky against the regions of the training skies at ``flux_limit_jy``, its
    threshold from the null's regions of odd position.

    Parameters
    ----------
    map_rows : pandas.DataFrame
        The map's rows (:data:`psng.sphere.maps.MAP_SCHEMA`).
    null_rows : pandas.DataFrame
        The null's rows (``case`` gaussian and, for the combined row, the training case).
    significance : float
        The tests' size, in (0, 1).
    flux_limit_jy : float, optional
        The training skies' flux limit (Jy); None: no combined row.

    Returns
    -------
    pandas.DataFrame
        One row per test, MHW1-3 then ``combined``: ``filter``, ``statistic``, ``n_regions``,
        ``n_above``, ``expected_above``, ``threshold`` (dimensionless), ``n_null``,
        ``null_count_sd``, ``binomial_sd``, ``p_value``, ``detected``, ``trained_at_jy`` (Jy;
        NaN but for the combined row).

    Raises
    ------
    ValueError
        If the training skies are asked for but the null has none.
    """
    on_map = _test_table(map_rows)
    null = _test_table(null_rows[null_rows["case"] == CASE_GAUSSIAN])
    combined = None
    if flux_limit_jy is not None:
        train = null_rows[null_rows["case"] == case_label(flux_limit_jy)]
        if train.empty:
            raise ValueError(f"no training skies at {flux_limit_jy} Jy in the null rows (case {case_label(flux_limit_jy)})")
        combined = CombinedTest.train(null, _test_table(train), group="sky", trained_at_jy=flux_limit_jy)
    out = []
    for result in run_tests(null, on_map, significance=significance, per_zone=False, zone=None, combined=combined):
        n, above = result.n, result.n_exceed
        counts = result.counts("sky", null=True)
        out.append(
            dict(
                filter=result.test[0],
                statistic=result.test[-1],
                n_regions=n,
                n_above=above,
                expected_above=significance * n,
                threshold=result.thresholds["all"],
                n_null=result.n_null,
                null_count_sd=float(counts.std(ddof=1)) if counts.size > 1 else np.nan,
                binomial_sd=float(np.sqrt(n * significance * (1 - significance))),
                p_value=exceedance_p_value(above, n, significance),
                detected=exceedance_p_value(above, n, significance) < significance,
                trained_at_jy=np.nan if result.trained_at_jy is None else result.trained_at_jy,
            )
        )
    return pd.DataFrame(out)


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
    """Table 3 on the sphere for one channel: K3, K4 of the sources per sky.

    :class:`CumulantFit` of the ``gaussian`` case's ``total`` rows, its GLS (:meth:`CumulantFit.gls`)
    of each sky less the mean of the estimator's Gaussian component.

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
    gaussian = rows[rows["case"] == CASE_GAUSSIAN]
    # the flux limit is each case's (replace below)
    fit = CumulantFit.from_null(gaussian[gaussian["component"] == "total"], kernels, frequency_ghz, pixel_arcmin, np.nan)
    sky = rows[(rows["region"] == WHOLE_SKY) & rows["filter"].isin(MHW_FILTERS)]
    cases = sky[sky["flux_limit_jy"].notna() & (sky["component"] == "total")]
    g = float(flux_to_temperature_factor(frequency_ghz))
    area = fit.pixel_area_sr
    out = []
    for m in (3, 4):
        for estimator, component in ESTIMATORS.items():
            offset = whole_sky_values(gaussian[gaussian["component"] == component], f"k{m}", fit.key).mean().to_numpy()
            for s_lim, cell in cases.groupby("flux_limit_jy"):
                values = whole_sky_values(cell, f"k{m}", fit.key)
                gls = fit.gls(m, values, offset)
                true = replace(fit, flux_limit_jy=float(s_lim)).truth(counts)[f"k{m}"]
                for k, est, chi2 in zip(values.index, gls.estimate, gls.chi2, strict=True):
                    out.append(
                        {
                            "estimator": estimator,
                            "flux_limit_jy": float(s_lim),
                            "sky": int(k),
                            "m": m,
                            "k": float(est),
                            "error": float(gls.error),
                            "true": true,
                            "chi2": float(chi2),
                            "n_columns": len(fit.key),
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


@dataclass(frozen=True)
class CumulantFit:
    """K3, K4 of the sources from the whole kept sky (eqs 24-25), alpha and A (eqs 32-34).

    The fit of a user's map (:meth:`table`) and of each sky of the full-sky Monte Carlo
    (:func:`cumulant_table`).  Built from the ``gaussian`` rows of the null (:meth:`from_null`): per m = 3, 4, the
    fit columns' whole-sky K_m of each null sky (their mean is subtracted from the map's: the
    ``gaussian_total`` estimator, so the sample cumulants' own bias cancels), their covariance
    C (the null's regions', times region pixels / kept pixels: the regions of the filtered maps
    are nearly independent, their correlation length a few R far below a region's 14.7 deg)
    and the design d = A_p^(m-1) int K^m dOmega of each column
    (:func:`design_matrix`, the kernel with the map's own window).  The
    estimate is K_m = w . (x - mean), w = C^-1 d / (d^T C^-1 d).

    Parameters
    ----------
    key : list of tuple
        The fit columns (filter, scale in arcmin), in order.
    design : dict
        m -> d, shape (columns,) (dimensionless: A_p^(m-1) sr^(1-m)).
    null_whole : dict
        m -> pandas.DataFrame, index ``sky``, one column per fit column: each null sky's
        whole-sky K_m ((Delta T / T)^m).
    column_covariance : dict
        m -> C, (columns, columns): of the whole-sky K_m of a Gaussian sky.
    cross_covariance : numpy.ndarray
        (columns, columns): between the whole-sky K3 and K4 of a Gaussian sky.
    frequency_ghz : float
        The channel's frequency (g of eq. 28).
    pixel_area_sr : float
        A_p (sr), the paper's pixel.
    flux_limit_jy : float
        S_lim of eqs 32-34 (Jy).
    """

    key: list
    design: dict
    null_whole: dict
    column_covariance: dict
    cross_covariance: np.ndarray
    frequency_ghz: float
    pixel_area_sr: float
    flux_limit_jy: float

    @classmethod
    def from_null(
        cls,
        null_rows: pd.DataFrame,
        kernels: dict,
        frequency_ghz: float,
        pixel_arcmin: float,
        flux_limit_jy: float,
        design: dict | None = None,
    ) -> CumulantFit:
        """The fit of a map from the ``gaussian`` rows of its null.

        Parameters
        ----------
        null_rows : pandas.DataFrame
            The null's rows (:data:`psng.sphere.maps.MAP_SCHEMA` or :data:`psng.sphere.montecarlo.SPHERE_SCHEMA`
            of one component; the ``gaussian`` case is used).
        kernels : dict
            (filter, scale_arcmin) -> :class:`psng.sphere.filters.SphereKernel` of each column
            (with the map's window).
        frequency_ghz : float
            The channel's frequency (GHz).
        pixel_arcmin : float
            The side of the paper's pixel the K_ps are given for (arcmin; A_p its square).
        flux_limit_jy : float
            S_lim of eqs 32-34 (Jy).
        design : dict, optional
            m -> d in place of the kernels' (e.g. a deliberately wrong design, in the tests).

        Returns
        -------
        CumulantFit
            The fit.

        Raises
        ------
        ValueError
            If the null has too few regions for the covariance of the columns, or fewer than two skies.
        """
        gauss = null_rows[(null_rows["case"] == CASE_GAUSSIAN) & null_rows["filter"].isin(MHW_FILTERS)]
        key = sorted(set(zip(gauss["filter"], gauss["scale_arcmin"], strict=True)))
        if design is None:
            frame = design_matrix(pd.DataFrame(key, columns=["filter", "scale_arcmin"]), kernels, pixel_arcmin)
            design = {m: frame[f"d{m}"].to_numpy() for m in (3, 4)}
        regions = gauss[gauss["region"] != WHOLE_SKY]
        wide = regions.pivot_table(index=["sky", "region"], columns=["filter", "scale_arcmin"], values=["k3", "k4"])
        x = np.hstack([wide["k3"][key].to_numpy(), wide["k4"][key].to_numpy()])
        p = len(key)
        if x.shape[0] <= 2 * p + 1:
            raise ValueError(f"{x.shape[0]} null regions cannot give the {2 * p}-column covariance of K3 and K4 (raise null_realisations)")
        cov = np.cov(x, rowvar=False) / kept_over_region(gauss)
        null_whole = {m: whole_sky_values(gauss, f"k{m}", key) for m in (3, 4)}
        if null_whole[3].shape[0] < 2:
            raise ValueError(f"the null has {null_whole[3].shape[0]} sky: its mean and scatter need two or more")
        return cls(
            key,
            {m: np.asarray(design[m], dtype=float) for m in (3, 4)},
            null_whole,
            {3: cov[:p, :p], 4: cov[p:, p:]},
            cov[:p, p:],
            float(frequency_ghz),
            float(arcmin_to_rad(pixel_arcmin)) ** 2,
            float(flux_limit_jy),
        )

    @property
    def null_skies(self) -> int:
        """The null's skies."""
        return int(self.null_whole[3].shape[0])

    def weights(self, m: int) -> np.ndarray:
        """The GLS weights of K_m: w = C^-1 d / (d^T C^-1 d), so that K_m = w . (x - mean).

        Parameters
        ----------
        m : int
            3 or 4.

        Returns
        -------
        numpy.ndarray
            w, shape (columns,) (K_m per unit filtered K_m: A_p^(1-m) sr^(m-1)).
        """
        return gls_fit(np.zeros((1, len(self.key))), self.design[m], self.column_covariance[m]).weights

    @property
    def estimate_covariance(self) -> np.ndarray:
        """The (2, 2) covariance of the (K3, K4) estimates of a Gaussian sky.

        From C and the cross covariance, times (1 + 1 / null skies) for the error of the
        subtracted mean ((Delta T / T)^6, ^7, ^8).
        """
        w3, w4 = self.weights(3), self.weights(4)
        c34 = float(w3 @ self.cross_covariance @ w4)
        cov = np.array([[w3 @ self.column_covariance[3] @ w3, c34], [c34, w4 @ self.column_covariance[4] @ w4]])
        return cov * (1.0 + 1.0 / self.null_skies)

    def gls(self, m: int, values: pd.DataFrame, offset: np.ndarray):
        """The GLS fit of eqs 24-25 of K_m to each sky's whole-sky values less ``offset``.

        Parameters
        ----------
        m : int
            3 or 4.
        values : pandas.DataFrame
            Index ``sky``, the fit columns (:func:`whole_sky_values`; (Delta T / T)^m).
        offset : numpy.ndarray
            What the Gaussian sky gives each column, shape (columns,) ((Delta T / T)^m).

        Returns
        -------
        psng.analysis.cumulant_fit.GLSFit
            Per sky the pixel K_m ((Delta T / T)^m of the A_p pixel map), its error and chi^2.
        """
        return gls_fit(values.to_numpy() - offset, self.design[m], self.column_covariance[m])

    def estimate(self, rows: pd.DataFrame, leave_out: bool = False) -> pd.DataFrame:
        """K3, K4, alpha and A of each sky of ``rows`` (the map's; skies of the null, or with sources).

        Parameters
        ----------
        rows : pandas.DataFrame
            Rows of one case (:data:`psng.sphere.maps.MAP_SCHEMA`): their whole kept sky per fit column.
        leave_out : bool, optional
            Subtract from sky j's values the null's mean without null sky j (for the null's own
            skies, and for training skies, which are null sky j plus sources; default False).

        Returns
        -------
        pandas.DataFrame
            Index ``sky``: ``k3``, ``k4`` ((Delta T / T)^3, ^4 of the A_p pixel map), ``alpha``,
            ``a``, ``excluded`` (:meth:`powerlaw`), ``chi2_k3``, ``chi2_k4`` (the GLS residuals', columns - 1
            degrees of freedom).
        """
        out = {}
        for m in (3, 4):
            values = whole_sky_values(rows, f"k{m}", self.key)
            null = self.null_whole[m]
            if leave_out:
                offset = (null.sum().to_numpy() - null.loc[values.index].to_numpy()) / (self.null_skies - 1)
            else:
                offset = null.mean().to_numpy()
            fit = self.gls(m, values, offset)
            out[f"k{m}"] = fit.estimate
            out[f"chi2_k{m}"] = fit.chi2
        law = self.powerlaw(out["k3"], out["k4"])
        frame = {"k3": out["k3"], "k4": out["k4"], "alpha": law.alpha, "a": law.amplitude, "excluded": law.reason}
        frame |= {"chi2_k3": out["chi2_k3"], "chi2_k4": out["chi2_k4"]}
        return pd.DataFrame(frame, index=values.index)

    def powerlaw(self, k3, k4):
        """alpha and A of eqs 32-34 at the fit's flux limit, NaN with its reason outside their domain.

        Parameters
        ----------
        k3, k4 : array_like
            The pixel K3, K4 ((Delta T / T)^3, ^4, per A_p pixel).

        Returns
        -------
        psng.theory.PowerLaw
            ``alpha`` (dimensionless), ``amplitude`` (A, Jy^(alpha-1) sr^-1), ``reason``
            (:func:`psng.theory.powerlaw_from_cumulants`).
        """
        g = float(flux_to_temperature_factor(self.frequency_ghz))
        return powerlaw_from_cumulants(k3, k4, self.flux_limit_jy, g, self.pixel_area_sr)

    def truth(self, counts) -> dict:
        """The counts' K3, K4 (A_p^(1-m) g^m int_S_min^S_lim S^m dn/dS dS) and the alpha, A that eqs 32-34 give of them.

        Parameters
        ----------
        counts : psng.sky.counts.SourceCounts
            The counts (a power law: its own alpha and A).

        Returns
        -------
        dict
            ``k3``, ``k4``, ``alpha``, ``a``.
        """
        from psng.theory import source_pixel_cumulant

        g = float(flux_to_temperature_factor(self.frequency_ghz))
        k = {m: source_pixel_cumulant(m, counts, self.flux_limit_jy, g, self.pixel_area_sr) for m in (3, 4)}
        law = self.powerlaw(k[3], k[4])
        return {"k3": k[3], "k4": k[4], "alpha": float(law.alpha), "a": float(law.amplitude)}

    def propagate(self, k3: float, k4: float, covariance: np.ndarray) -> tuple[float, float]:
        """The errors of alpha and A at (K3, K4) of a covariance of (K3, K4), to first order.

        Central differences of :meth:`powerlaw`, steps 1e-6 of K3, K4; NaN where alpha is.

        Parameters
        ----------
        k3, k4 : float
            The estimate.
        covariance : numpy.ndarray
            (2, 2) of (K3, K4).

        Returns
        -------
        tuple of float
            The standard errors of alpha and A.
        """
        jac = np.empty((2, 2))
        for j, (d3, d4) in enumerate(((1e-6 * k3, 0.0), (0.0, 1e-6 * k4))):
            hi = np.array(self.powerlaw(k3 + d3, k4 + d4)[:2], dtype=float)
            lo = np.array(self.powerlaw(k3 - d3, k4 - d4)[:2], dtype=float)
            jac[:, j] = (hi - lo) / (2.0 * (d3 + d4))
        sd = np.sqrt(np.diag(jac @ covariance @ jac.T))
        return float(sd[0]), float(sd[1])

    def table(self, map_rows: pd.DataFrame, null_rows: pd.DataFrame, counts=None) -> pd.DataFrame:
        """The map's K3, K4, alpha and A with their errors (cumulants.csv).

        Parameters
        ----------
        map_rows : pandas.DataFrame
            The map's rows.
        null_rows : pandas.DataFrame
            Its null's rows: the ``gaussian`` skies and (for the ``model_*`` columns) the
            training skies at the fit's flux limit.
        counts : psng.sky.counts.SourceCounts, optional
            The counts the training skies were drawn from (``model_truth``).

        Returns
        -------
        pandas.DataFrame
            Rows ``quantity`` k3, k4 ((Delta T / T)^3, ^4 of the paper's A_p pixel map), alpha,
            a (A, Jy^(alpha-1) sr^-1): ``estimate`` (NaN outside the domain of eqs 32-34, and
            ``excluded`` says why: :func:`psng.theory.powerlaw_from_cumulants`); ``gls_error`` (the GLS error of C with the
            null mean's, propagated to alpha and A to first order); ``null_scatter`` (the rms
            over the null's skies of their own estimate, the mean of the others subtracted;
            propagated likewise); ``model_mean``, ``model_scatter``, ``model_truth`` (the
            estimates over the training skies, their rms, and the counts model's value:
            what the chain recovers on skies like the map); ``chi2`` (of K3, K4: the map's fit,
            ``n_columns`` - 1 degrees of freedom), ``n_columns``, ``null_skies``,
            ``model_skies``, ``flux_limit_jy``.
        """
        est = self.estimate(map_rows).iloc[0]
        null = self.estimate(null_rows[null_rows["case"] == CASE_GAUSSIAN], leave_out=True)
        null_cov = np.cov(null[["k3", "k4"]].to_numpy(), rowvar=False)
        gls = self.propagate(est["k3"], est["k4"], self.estimate_covariance)
        scatter = self.propagate(est["k3"], est["k4"], null_cov)
        errors = {
            "gls_error": [*np.sqrt(np.diag(self.estimate_covariance)), *gls],
            "null_scatter": [*np.sqrt(np.diag(null_cov)), *scatter],
        }
        training = null_rows[null_rows["case"] == case_label(self.flux_limit_jy)]
        model = self.estimate(training, leave_out=True) if not training.empty else None
        truth = self.truth(counts) if counts is not None else {}
        rows = []
        for i, q in enumerate(("k3", "k4", "alpha", "a")):
            values = model[q].to_numpy() if model is not None else np.array([])
            values = values[np.isfinite(values)]  # (alpha, A: NaN where a sky is outside the domain of eqs 32-34)
            rows.append(
                dict(
                    quantity=q,
                    estimate=float(est[q]),
                    excluded=str(est["excluded"]) if q in ("alpha", "a") else "",
                    gls_error=float(errors["gls_error"][i]),
                    null_scatter=float(errors["null_scatter"][i]),
                    model_mean=float(np.mean(values)) if values.size else np.nan,
                    model_scatter=float(np.std(values, ddof=1)) if values.size > 1 else np.nan,
                    model_truth=float(truth.get(q, np.nan)),
                    chi2=float(est[f"chi2_{q}"]) if q in ("k3", "k4") else np.nan,
                    n_columns=len(self.key),
                    null_skies=self.null_skies,
                    model_skies=int(values.size),
                    flux_limit_jy=self.flux_limit_jy,
                )
            )
        return pd.DataFrame(rows)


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
