"""The Gaussianity tests of section 3: thresholds, power, and what a half sky can detect.

- **Thresholds** s_5, k_5: the 95th percentile of the statistic over the Gaussian
  (CMB + noise) simulations, zones mixed as the set holds them (2:1, as in the paper), or
  per zone (:func:`thresholds`).  The tests are one-sided to the right: sources make the
  skewness positive and the kurtosis larger than 3.
- **Power** 1 - delta: the fraction of a case's simulations above the threshold, with a 68%
  binomial interval (Wilson score or Clopper-Pearson, :func:`binomial_interval`).
- **Half sky** (section 3, the paper's example): with n = 126 patches, a Gaussian sky
  exceeds the threshold in more than c of them with probability about alpha (c = 10 for
  n = 126, p0 = alpha = 0.05: 0.052); a case whose per-patch power is p exceeds c with
  probability P(X > c | n, p), 0.947 for p = 0.13 (:func:`half_sky_critical_count`,
  :func:`half_sky_detection`), which the paper quotes as 0.95 and calls a detection: its
  probabilities are given to two figures, so the default detection probability is 0.945.
- **Combined statistic** (beyond the paper): a linear discriminant over several statistics,
  w = S^-1 (mu_1 - mu_0) with S the null covariance, its direction learnt from
  simulations independent of both the threshold and the power sets (:class:`FisherDiscriminant`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats as sps

__all__ = [
    "threshold",
    "thresholds",
    "exceeds",
    "binomial_interval",
    "half_sky_critical_count",
    "half_sky_detection",
    "PAPER_EXAMPLE_POWER",
    "PAPER_EXAMPLE_CELL",
    "FisherDiscriminant",
]

#: the paper's half-sky example (section 3): MHW2 kurtosis at 70 GHz and 0.4 Jy has power 0.13
PAPER_EXAMPLE_POWER = 0.13
#: that example's cell of Table 1: (channel GHz, flux limit Jy, filter, statistic)
PAPER_EXAMPLE_CELL = (70.0, 0.4, "mhw2", "kurtosis")


def threshold(null_values, significance: float = 0.05) -> float:
    """The threshold of a one-sided test: the (1 - significance) quantile of the null distribution.

    Linear interpolation between order statistics (numpy's default).

    Parameters
    ----------
    null_values : array_like
        The statistic over the Gaussian (null) simulations, finite (e.g. skewness or kurtosis:
        dimensionless).
    significance : float, optional
        The test's size alpha, in (0, 1) (default 0.05: s_5, k_5).

    Returns
    -------
    float
        The threshold, in the statistic's units.

    Raises
    ------
    ValueError
        If ``null_values`` is empty or not all finite, or ``significance`` is not in (0, 1).
    """
    x = np.asarray(null_values, dtype=float)
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"threshold needs finite null values, got {x.size} values with {np.sum(~np.isfinite(x))} not finite")
    if not 0 < significance < 1:
        raise ValueError(f"significance must be in (0, 1), got {significance!r}")
    return float(np.quantile(x, 1.0 - significance))


def thresholds(null_values, zones, significance: float = 0.05, per_zone: bool = False) -> dict:
    """The threshold of each noise zone: one pooled value for all, or each zone's own quantile.

    Without ``per_zone``, the same pooled value for every zone (the zones mixed as in the null
    set); with ``per_zone``, each zone's own quantile (:func:`threshold`).

    Parameters
    ----------
    null_values : array_like
        The statistic over the null simulations (its units, e.g. dimensionless).
    zones : array_like
        The noise zone of each value (same length).
    significance : float, optional
        The test's size alpha, in (0, 1) (default 0.05).
    per_zone : bool, optional
        Whether each zone gets its own threshold (default False: pooled).

    Returns
    -------
    dict
        Zone -> threshold (the statistic's units), one entry per zone of ``zones``.

    Raises
    ------
    ValueError
        As :func:`threshold`, for the pooled values or any zone's.
    """
    null_values, zones = np.asarray(null_values, dtype=float), np.asarray(zones)
    if not per_zone:
        t = threshold(null_values, significance)
        return {z: t for z in np.unique(zones)}
    return {z: threshold(null_values[zones == z], significance) for z in np.unique(zones)}


def exceeds(values, zones, by_zone: dict) -> np.ndarray:
    """Whether each value is above the threshold of its zone (strictly: one-sided, to the right).

    Parameters
    ----------
    values : array_like
        The statistic of each patch (its units).
    zones : array_like
        The noise zone of each patch (same length).
    by_zone : dict
        Zone -> threshold, as :func:`thresholds` gives it.

    Returns
    -------
    numpy.ndarray
        Boolean, the shape of ``values``.

    Raises
    ------
    ValueError
        If a zone of ``zones`` has no threshold in ``by_zone``.
    """
    values, zones = np.asarray(values, dtype=float), np.asarray(zones)
    missing = set(np.unique(zones)) - set(by_zone)
    if missing:
        raise ValueError(f"no threshold for zone(s) {sorted(missing)} (thresholds for {sorted(by_zone)})")
    limit = np.array([by_zone[z] for z in zones], dtype=float)
    return values > limit


def binomial_interval(k, n, confidence: float = 0.68, method: str = "wilson") -> tuple[np.ndarray, np.ndarray]:
    """A two-sided confidence interval for a binomial proportion k / n.

    ``wilson``: the score interval (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n);
    ``clopper-pearson``: the exact interval from the beta quantiles
    B(a/2; k, n-k+1), B(1-a/2; k+1, n-k), with 0 and 1 at k = 0 and k = n.

    Parameters
    ----------
    k : int or array_like
        Successes (e.g. patches above the threshold), 0 <= k <= n.
    n : int or array_like
        Trials (patches), > 0.
    confidence : float, optional
        The interval's coverage 1 - a (default 0.68).
    method : {"wilson", "clopper-pearson"}, optional
        The interval (default ``"wilson"``).

    Returns
    -------
    low, high : numpy.ndarray
        The interval's bounds on the proportion (dimensionless, in [0, 1]).

    Raises
    ------
    ValueError
        If not 0 <= k <= n with n > 0, or ``method`` is unknown.
    """
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    if np.any(n <= 0) or np.any(k < 0) or np.any(k > n):
        raise ValueError(f"binomial_interval needs 0 <= k <= n and n > 0, got k={k}, n={n}")
    a = 1.0 - confidence
    if method == "wilson":
        z = sps.norm.isf(a / 2)
        p = k / n
        centre = p + z**2 / (2 * n)
        half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
        return (centre - half) / (1 + z**2 / n), (centre + half) / (1 + z**2 / n)
    if method == "clopper-pearson":
        with np.errstate(invalid="ignore"):
            lo = np.where(k > 0, sps.beta.ppf(a / 2, k, n - k + 1), 0.0)
            hi = np.where(k < n, sps.beta.ppf(1 - a / 2, k + 1, n - k), 1.0)
        return lo, hi
    raise ValueError(f"unknown interval method {method!r} (wilson or clopper-pearson)")


def half_sky_critical_count(n_patches: int = 126, p_null: float = 0.05, alpha: float = 0.05, rule: str = "nearest") -> int:
    """The critical number of exceedances c for X ~ Binomial(n_patches, p_null) (section 3).

    ``nearest`` (the paper's): the c whose tail P(X > c) is closest to alpha (126 patches:
    c = 10, P = 0.052, which the paper quotes as 0.05); ``strict``: the smallest c with
    P(X > c) <= alpha (126 patches: c = 11, P = 0.024).

    Parameters
    ----------
    n_patches : int, optional
        Patches of a half sky, >= 1 (default 126, the paper's).
    p_null : float, optional
        Probability that a Gaussian patch exceeds the threshold (default 0.05, the test's size).
    alpha : float, optional
        The half-sky test's false-alarm probability aimed at (default 0.05).
    rule : {"nearest", "strict"}, optional
        How c is chosen (default ``"nearest"``).

    Returns
    -------
    int
        c: a half sky with more than c patches above the threshold is declared non-Gaussian.

    Raises
    ------
    ValueError
        If ``n_patches`` < 1 or ``rule`` is unknown.
    """
    if n_patches < 1:
        raise ValueError(f"n_patches must be >= 1, got {n_patches!r}")
    tails = sps.binom.sf(np.arange(n_patches + 1), n_patches, p_null)
    if rule == "strict":
        return int(np.flatnonzero(tails <= alpha)[0])
    if rule == "nearest":
        return int(np.argmin(np.abs(tails - alpha)))
    raise ValueError(f"unknown half-sky rule {rule!r} (nearest or strict)")


def half_sky_detection(power, n_patches: int = 126, p_null: float = 0.05, alpha: float = 0.05, rule: str = "nearest"):
    """The probability P(X > c) that a half sky of a case is declared non-Gaussian (section 3).

    X ~ Binomial(n_patches, power), c the critical count (:func:`half_sky_critical_count`).

    Parameters
    ----------
    power : float or array_like
        The per-patch power 1 - delta of the case (a probability).
    n_patches : int, optional
        Patches of a half sky (default 126).
    p_null : float, optional
        Per-patch false-alarm probability of the null (default 0.05).
    alpha : float, optional
        The half-sky test's false-alarm probability aimed at (default 0.05).
    rule : {"nearest", "strict"}, optional
        How c is chosen (default ``"nearest"``).

    Returns
    -------
    float or numpy.ndarray
        P(X > c) (a probability), the shape of ``power``.

    Raises
    ------
    ValueError
        As :func:`half_sky_critical_count`.
    """
    c = half_sky_critical_count(n_patches, p_null, alpha, rule)
    return sps.binom.sf(c, n_patches, np.asarray(power, dtype=float))


@dataclass(frozen=True)
class FisherDiscriminant:
    """A linear statistic t = w . (x - mu_0) between a null and an alternative sample.

    w = S^-1 (mu_1 - mu_0), scaled so that t has unit variance under the null.

    ``covariance="null"`` (default): S is the null covariance, the locally most powerful
    linear test for a weak signal (a small mean shift of a Gaussian null), which is the
    regime of the detection limit; ``"pooled"``: Fisher's discriminant with the mean of the
    two covariances, which the broad, heavy-tailed alternative of bright sources dominates
    (at paper scale it saturates near 70 % power at 100 GHz where the single MHW tests reach
    89 %, while both agree within 2 points near the detection limit).

    Parameters
    ----------
    weights : numpy.ndarray
        w, shape (d,), in the inverse units of the statistics (dimensionless for skewness and
        kurtosis).
    null_mean : numpy.ndarray
        mu_0, shape (d,): the null's mean of each statistic.
    """

    weights: np.ndarray
    null_mean: np.ndarray

    @classmethod
    def fit(cls, null: np.ndarray, alternative: np.ndarray, covariance: str = "null") -> FisherDiscriminant:
        """The discriminant between a null and an alternative sample of d statistics.

        Parameters
        ----------
        null : numpy.ndarray
            Shape (n_0, d): the statistics of the null (Gaussian) simulations.
        alternative : numpy.ndarray
            Shape (n_1, d): the same statistics of the alternative (with sources).
        covariance : {"null", "pooled"}, optional
            S: the null covariance (default) or the mean of the two covariances.

        Returns
        -------
        FisherDiscriminant
            w = S^-1 (mu_1 - mu_0), scaled to unit variance under the null, and mu_0.

        Raises
        ------
        ValueError
            If the samples are not two 2-D arrays of the same d, or ``covariance`` is unknown.
        """
        null, alternative = np.asarray(null, dtype=float), np.asarray(alternative, dtype=float)
        if null.ndim != 2 or alternative.ndim != 2 or null.shape[1] != alternative.shape[1]:
            raise ValueError(f"Fisher discriminant needs two (n, d) samples, got {null.shape} and {alternative.shape}")
        mu0, mu1 = null.mean(axis=0), alternative.mean(axis=0)
        s_null = np.atleast_2d(np.cov(null, rowvar=False))
        if covariance == "null":
            s = s_null
        elif covariance == "pooled":
            s = 0.5 * (s_null + np.atleast_2d(np.cov(alternative, rowvar=False)))
        else:
            raise ValueError(f"unknown covariance {covariance!r} (null or pooled)")
        w = np.linalg.solve(s, mu1 - mu0)
        # unit variance under the null (a scale only: the test is the same)
        w = w / np.sqrt(w @ s_null @ w)
        return cls(w, mu0)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The statistic t = w . (x - mu_0) of each row of ``x``.

        Parameters
        ----------
        x : numpy.ndarray
            Shape (..., d): the d statistics of each patch, in the order of the fit.

        Returns
        -------
        numpy.ndarray
            t, shape (...) (dimensionless: unit variance under the null).
        """
        return (np.asarray(x, dtype=float) - self.null_mean) @ self.weights
