"""The Gaussianity tests of section 3: the one engine of Table 1.

A sample is a wide table of test statistics, one row per unit (patch or region), one column per test;
:func:`run_tests` gives one :class:`Exceedances` per test, :class:`CombinedTest` the combined statistic.
The method: ``docs/models.md``, "The tests of section 3".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats as sps

from psng.io import pivot_unique
from psng.labels import COMBINED, COMBINED_STATISTIC, MHW_FILTERS, TEST_STATISTICS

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
    "optimal_mhw",
    "wide_statistics",
    "combined_columns",
    "calibration_half",
    "CombinedTest",
    "Exceedances",
    "run_tests",
    "half_sky_verdict",
    "exceedance_p_value",
]

#: the paper's half-sky example (section 3): MHW2 kurtosis at 70 GHz and 0.4 Jy has power 0.13
PAPER_EXAMPLE_POWER = 0.13
#: that example's cell of Table 1: (channel GHz, flux limit Jy, filter, statistic)
PAPER_EXAMPLE_CELL = (70.0, 0.4, "mhw2", "kurtosis")


def threshold(null_values, *, significance: float) -> float:
    """The threshold of a one-sided test: the (1 - significance) quantile of the null distribution.

    Linear interpolation between order statistics (numpy's default).

    Parameters
    ----------
    null_values : array_like
        The statistic over the Gaussian (null) simulations, finite (e.g. skewness or kurtosis:
        dimensionless).
    significance : float
        The test's size alpha, in (0, 1) (config ``tests.significance``).

    Returns
    -------
    float
        The threshold, in the statistic's units.

    Raises
    ------
    ValueError
        If ``null_values`` is empty or not all finite, or ``significance`` is not in (0, 1).

    Examples
    --------
    >>> import numpy as np
    >>> from psng.analysis.power import threshold
    >>> threshold(np.arange(101.0), significance=0.05)
    95.0
    """
    x = np.asarray(null_values, dtype=float)
    if x.size == 0 or not np.all(np.isfinite(x)):
        raise ValueError(f"threshold needs finite null values, got {x.size} values with {np.sum(~np.isfinite(x))} not finite")
    if not 0 < significance < 1:
        raise ValueError(f"significance must be in (0, 1), got {significance!r}")
    return float(np.quantile(x, 1.0 - significance))


def thresholds(null_values, zones, *, significance: float, per_zone: bool) -> dict:
    """The threshold of each noise zone: one pooled value for all, or each zone's own quantile.

    Without ``per_zone``, the same pooled value for every zone (the zones mixed as in the null
    set); with ``per_zone``, each zone's own quantile (:func:`threshold`).

    Parameters
    ----------
    null_values : array_like
        The statistic over the null simulations (its units, e.g. dimensionless).
    zones : array_like
        The noise zone of each value (same length).
    significance : float
        The test's size alpha, in (0, 1).
    per_zone : bool
        Whether each zone gets its own threshold (config ``tests.per_zone_thresholds``) or one
        pooled value holds for all.

    Returns
    -------
    dict
        Zone -> threshold (the statistic's units), one entry per zone of ``zones``.

    Raises
    ------
    ValueError
        As :func:`threshold`, for the pooled values or any zone's.

    Examples
    --------
    >>> from psng.analysis.power import thresholds
    >>> t = thresholds([1.0, 2, 3, 4, 10, 20, 30, 40], ["high"] * 4 + ["low"] * 4, significance=0.25, per_zone=True)
    >>> {str(zone): float(value) for zone, value in t.items()}
    {'high': 3.25, 'low': 32.5}
    """
    null_values, zones = np.asarray(null_values, dtype=float), np.asarray(zones)
    if not per_zone:
        t = threshold(null_values, significance=significance)
        return {z: t for z in np.unique(zones)}
    return {z: threshold(null_values[zones == z], significance=significance) for z in np.unique(zones)}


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

    Examples
    --------
    >>> from psng.analysis.power import exceeds
    >>> exceeds([1.0, 5.0, 5.0], ["high", "high", "low"], {"high": 3.0, "low": 6.0})
    array([False,  True, False])
    """
    values, zones = np.asarray(values, dtype=float), np.asarray(zones)
    missing = set(np.unique(zones)) - set(by_zone)
    if missing:
        raise ValueError(f"no threshold for zone(s) {sorted(missing)} (thresholds for {sorted(by_zone)})")
    limit = np.array([by_zone[z] for z in zones], dtype=float)
    return values > limit


def binomial_interval(k, n, *, confidence: float, method: str) -> tuple[np.ndarray, np.ndarray]:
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
    confidence : float
        The interval's coverage 1 - a (config ``tests.confidence``).
    method : {"wilson", "clopper-pearson"}
        The interval (config ``tests.interval``).

    Returns
    -------
    low, high : numpy.ndarray
        The interval's bounds on the proportion (dimensionless, in [0, 1]).

    Raises
    ------
    ValueError
        If not 0 <= k <= n with n > 0, or ``method`` is unknown.

    Examples
    --------
    >>> from psng.analysis.power import binomial_interval
    >>> low, high = binomial_interval(13, 100, confidence=0.95, method="wilson")
    >>> round(float(low), 3), round(float(high), 3)
    (0.078, 0.21)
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


def half_sky_critical_count(n_patches: int, *, p_null: float, alpha: float, rule: str) -> int:
    """The critical number of exceedances c for X ~ Binomial(n_patches, p_null) (section 3).

    ``nearest`` (the paper's): the c whose tail P(X > c) is closest to alpha (126 patches:
    c = 10, P = 0.052, which the paper quotes as 0.05); ``strict``: the smallest c with
    P(X > c) <= alpha (126 patches: c = 11, P = 0.024).

    Parameters
    ----------
    n_patches : int
        Patches of a half sky, >= 1 (the paper's: 126).
    p_null : float
        Probability that a Gaussian patch exceeds the threshold (the test's size).
    alpha : float
        The half-sky test's false-alarm probability aimed at.
    rule : {"nearest", "strict"}
        How c is chosen (config ``tests.half_sky_rule``).

    Returns
    -------
    int
        c: a half sky with more than c patches above the threshold is declared non-Gaussian.

    Raises
    ------
    ValueError
        If ``n_patches`` < 1 or ``rule`` is unknown.

    Examples
    --------
    >>> from psng.analysis.power import half_sky_critical_count
    >>> [half_sky_critical_count(126, p_null=0.05, alpha=0.05, rule=rule) for rule in ("nearest", "strict")]
    [10, 11]
    """
    if n_patches < 1:
        raise ValueError(f"n_patches must be >= 1, got {n_patches!r}")
    tails = sps.binom.sf(np.arange(n_patches + 1), n_patches, p_null)
    if rule == "strict":
        return int(np.flatnonzero(tails <= alpha)[0])
    if rule == "nearest":
        return int(np.argmin(np.abs(tails - alpha)))
    raise ValueError(f"unknown half-sky rule {rule!r} (nearest or strict)")


def half_sky_detection(power, n_patches: int, *, p_null: float, alpha: float, rule: str):
    """The probability P(X > c) that a half sky of a case is declared non-Gaussian (section 3).

    X ~ Binomial(n_patches, power), c the critical count (:func:`half_sky_critical_count`).

    Parameters
    ----------
    power : float or array_like
        The per-patch power 1 - delta of the case (a probability).
    n_patches : int
        Patches of a half sky.
    p_null : float
        Per-patch false-alarm probability of the null.
    alpha : float
        The half-sky test's false-alarm probability aimed at.
    rule : {"nearest", "strict"}
        How c is chosen.

    Returns
    -------
    float or numpy.ndarray
        P(X > c) (a probability), the shape of ``power``.

    Raises
    ------
    ValueError
        As :func:`half_sky_critical_count`.

    Examples
    --------
    >>> from psng.analysis.power import half_sky_detection
    >>> round(float(half_sky_detection(0.13, 126, p_null=0.05, alpha=0.05, rule="nearest")), 3)
    0.947
    """
    c = half_sky_critical_count(n_patches, p_null=p_null, alpha=alpha, rule=rule)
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


# --- the engine: a sample of test units (patches or regions) against its null ---------------


def optimal_mhw(rows: pd.DataFrame) -> pd.Series:
    """The rows of the MHW tests: the total map's MHW1-3 at the optimal scale (a boolean mask of ``rows``).

    Parameters
    ----------
    rows : pandas.DataFrame
        Rows with ``component``, ``filter`` and ``scale_offset_arcmin`` (the patch or region rows).

    Returns
    -------
    pandas.Series
        True for the rows the MHW tests read.
    """
    return (rows["component"] == "total") & rows["filter"].isin(MHW_FILTERS) & (rows["scale_offset_arcmin"] == 0.0)


def wide_statistics(rows: pd.DataFrame, keys: list, labels: list) -> pd.DataFrame:
    """A sample: one row per test unit (``keys``), one column per test (``labels`` + ``statistic``).

    Parameters
    ----------
    rows : pandas.DataFrame
        The tested rows (e.g. :func:`optimal_mhw`'s), with ``keys``, ``labels`` and the
        :data:`psng.labels.TEST_STATISTICS`.
    keys : list of str
        The columns naming a unit (e.g. ``channel, case, zone, patch`` or ``sky, region``).
    labels : list of str
        The columns naming a test besides its statistic (e.g. ``filter``).

    Returns
    -------
    pandas.DataFrame
        Index ``keys``, columns ``labels + ["statistic"]`` (sorted).

    Raises
    ------
    ValueError
        If two rows hold the same cell (:func:`psng.io.pivot_unique`) or a unit lacks a test.
    """
    parts = rows[keys + labels + list(TEST_STATISTICS)]
    long = parts.melt(id_vars=keys + labels, value_vars=list(TEST_STATISTICS), var_name="statistic")
    del parts  # (the inputs are large: one copy of them at a time)
    wide = pivot_unique(long, keys, labels + ["statistic"], "value")
    del long
    if wide.isna().any().any():
        bad = wide.columns[wide.isna().any()].tolist()[:3]
        raise ValueError(f"test statistics missing for some units (first columns: {bad})")
    return wide.sort_index(axis=1)


def combined_columns(sample: pd.DataFrame) -> list:
    """The columns of a sample that the combined statistic takes: each MHW filter's statistics.

    In the order of :data:`psng.labels.MHW_FILTERS`, then :data:`psng.labels.TEST_STATISTICS`.

    Parameters
    ----------
    sample : pandas.DataFrame
        A sample (:func:`wide_statistics`): column levels ``filter`` and ``statistic``, and for a
        Daubechies column ``dwt_level`` (>= 0; -1 for MHW).

    Returns
    -------
    list
        The column keys.
    """
    names = list(sample.columns.names)

    def part(col, name, missing=None):
        return col[names.index(name)] if name in names else missing

    mhw = [c for c in sample.columns if part(c, "filter") in MHW_FILTERS and part(c, "dwt_level", -1) == -1]
    return sorted(mhw, key=lambda c: (MHW_FILTERS.index(part(c, "filter")), TEST_STATISTICS.index(part(c, "statistic"))))


def calibration_half(index: pd.Index, group: str) -> np.ndarray:
    """The half of a sample that trains the combined statistic: the units of even position in their group.

    Parameters
    ----------
    index : pandas.MultiIndex
        The sample's index (sorted), with a level ``group``.
    group : str
        The level the units alternate within (``zone`` on the flat sky, ``sky`` on the sphere).

    Returns
    -------
    numpy.ndarray
        Boolean: True for the direction's half, False for the threshold's.
    """
    return pd.Series(0, index=index).groupby(level=group, sort=False).cumcount().to_numpy() % 2 == 0


@dataclass(frozen=True)
class CombinedTest:
    """The combined statistic: a :class:`FisherDiscriminant` of the MHW statistics (:func:`combined_columns`).

    Trained on the null's units of even position in their group (:func:`calibration_half`)
    against an alternative; the null of its threshold is the other half, so that the direction
    and the threshold come from independent units.

    Parameters
    ----------
    fisher : FisherDiscriminant
        The direction.
    columns : list
        The sample's columns it takes.
    null : pandas.Series
        Its statistic on the null's other half (index: those units).
    trained_at_jy : float
        The alternative's flux limit (Jy).
    """

    fisher: FisherDiscriminant
    columns: list
    null: pd.Series
    trained_at_jy: float

    @classmethod
    def train(cls, null: pd.DataFrame, alternative: pd.DataFrame, *, group: str, trained_at_jy: float) -> CombinedTest:
        """Train the direction on half of ``null`` against ``alternative`` (samples, :func:`wide_statistics`).

        Parameters
        ----------
        null, alternative : pandas.DataFrame
            The null and the alternative samples (the same MHW columns).
        group : str
            The level of the null's index the halves alternate within.
        trained_at_jy : float
            The alternative's flux limit (Jy).

        Returns
        -------
        CombinedTest
        """
        columns = combined_columns(null)
        half = calibration_half(null.index, group)
        x = null[columns].to_numpy()
        fisher = FisherDiscriminant.fit(x[half], alternative[columns].to_numpy())
        return cls(fisher, columns, pd.Series(fisher(x[~half]), index=null.index[~half]), trained_at_jy)

    def __call__(self, sample: pd.DataFrame) -> np.ndarray:
        """The statistic t of each unit of ``sample``.

        Parameters
        ----------
        sample : pandas.DataFrame
            A sample with the MHW columns (:func:`wide_statistics`).

        Returns
        -------
        numpy.ndarray
            t per unit (dimensionless: unit variance under the null).
        """
        return self.fisher(sample[self.columns].to_numpy())


def _zones(index: pd.Index, zone: str | None) -> np.ndarray:
    return index.get_level_values(zone).to_numpy() if zone is not None else np.full(len(index), "all")


@dataclass(frozen=True)
class Exceedances:
    """One test of a sample against its null (:func:`run_tests`).

    Parameters
    ----------
    test : tuple
        The test's column key: its first entry the filter, its last the statistic.
    thresholds : dict
        Zone -> threshold (``"all"`` where the threshold has no zones).
    above : pandas.Series
        Boolean per unit of the sample: above its zone's threshold.
    null_above : pandas.Series
        The same for the units of the null the threshold came from.
    trained_at_jy : float or None
        The combined statistic's training flux limit (Jy); None for a single statistic.
    """

    test: tuple
    thresholds: dict
    above: pd.Series
    null_above: pd.Series
    trained_at_jy: float | None = None

    @property
    def n_null(self) -> int:
        """Units of the null the threshold came from."""
        return int(self.null_above.size)

    @property
    def n(self) -> int:
        """Units of the sample."""
        return int(self.above.size)

    @property
    def n_exceed(self) -> int:
        """Units of the sample above the threshold."""
        return int(self.above.sum())

    @property
    def power(self) -> float:
        """The share of the sample's units above the threshold (1 - delta)."""
        return self.n_exceed / self.n

    def interval(self, *, confidence: float, method: str) -> tuple[float, float]:
        """The power's binomial interval (:func:`binomial_interval`).

        Parameters
        ----------
        confidence : float
            The interval's coverage (config ``tests.confidence``).
        method : {"wilson", "clopper-pearson"}
            The interval (config ``tests.interval``).

        Returns
        -------
        low, high : float
            The bounds on the power.
        """
        lo, hi = binomial_interval(self.n_exceed, self.n, confidence=confidence, method=method)
        return float(lo), float(hi)

    def counts(self, group: str, *, null: bool = False) -> np.ndarray:
        """The units above the threshold per group of the sample, or of the null.

        Parameters
        ----------
        group : str
            The index level of the groups (e.g. ``sky``).
        null : bool, optional
            Count the null's units (those the threshold came from) instead of the sample's.

        Returns
        -------
        numpy.ndarray
            The count of each group, in the groups' sorted order.
        """
        above = self.null_above if null else self.above
        return above.groupby(level=group).sum().to_numpy()


def run_tests(
    null: pd.DataFrame, sample: pd.DataFrame, *, significance: float, per_zone: bool, zone: str | None, combined: CombinedTest | None = None
) -> list[Exceedances]:
    """Every test of ``sample`` against ``null``: the threshold from the null, the exceedances of the sample.

    Parameters
    ----------
    null, sample : pandas.DataFrame
        Samples (:func:`wide_statistics`); the null holds every column of the sample.
    significance : float
        The tests' size (the threshold is the null's 1 - significance quantile).
    per_zone : bool
        Each zone its own threshold, or one pooled over the zones.
    zone : str or None
        The index level holding a unit's zone; None: no zones (one threshold).
    combined : CombinedTest, optional
        The combined statistic, tested after the columns.

    Returns
    -------
    list of Exceedances
        One per column of ``sample``, then the combined test's (test
        ``(COMBINED, COMBINED_STATISTIC)``, :mod:`psng.labels`).

    Raises
    ------
    ValueError
        If a statistic of the sample is not finite, or a zone of the sample has no threshold.

    Examples
    --------
    A null of 100 units in two zones and a sample shifted by one null standard deviation:

    >>> import numpy as np, pandas as pd
    >>> from psng.analysis.power import run_tests
    >>> rng = np.random.default_rng(1)
    >>> index = pd.MultiIndex.from_arrays([["high"] * 50 + ["low"] * 50, ["a"] * 100], names=["zone", "group"])
    >>> null = pd.DataFrame({("mhw2", "kurtosis"): rng.standard_normal(100)}, index=index)
    >>> sample = pd.DataFrame({("mhw2", "kurtosis"): rng.standard_normal(100) + 1.0}, index=index)
    >>> (test,) = run_tests(null, sample, significance=0.05, per_zone=False, zone="zone")
    >>> test.test, test.n_exceed, test.n, test.power
    (('mhw2', 'kurtosis'), 47, 100, 0.47)
    >>> [round(bound, 3) for bound in test.interval(confidence=0.95, method="wilson")]
    [0.375, 0.567]
    """
    zones, zones_null = _zones(sample.index, zone), _zones(null.index, zone)
    tests = [(col, sample[col].to_numpy(), null[col].to_numpy(), null.index, None) for col in sample.columns]
    if combined is not None:
        tests.append(
            ((COMBINED, COMBINED_STATISTIC), combined(sample), combined.null.to_numpy(), combined.null.index, combined.trained_at_jy)
        )
    out = []
    for col, values, null_values, null_index, trained_at in tests:
        if not np.all(np.isfinite(values)):
            raise ValueError(f"test {col}: {int(np.sum(~np.isfinite(values)))} units not finite")
        z_null = zones_null if null_index is null.index else _zones(null_index, zone)
        by_zone = thresholds(null_values, z_null, significance=significance, per_zone=per_zone)
        above = pd.Series(exceeds(values, zones, by_zone), index=sample.index)
        null_above = pd.Series(exceeds(null_values, z_null, by_zone), index=null_index)
        out.append(Exceedances(col, by_zone, above, null_above, trained_at))
    return out


def half_sky_verdict(power, n_patches: int, *, significance: float, rule: str, detection_probability: float) -> dict:
    """The half-sky argument of section 3 for a per-patch power: c, P(X > c) and the verdict.

    Parameters
    ----------
    power : float or array_like
        The per-unit power 1 - delta.
    n_patches : int
        Units of a half sky (flat: patches; sphere: regions of a sky).
    significance : float
        The per-unit false-alarm probability and the half sky's (``tests.significance``).
    rule : {"nearest", "strict"}
        The critical count's rule (``tests.half_sky_rule``).
    detection_probability : float
        P(X > c) from which a case counts as detected (``tests.half_sky_detection_probability``).

    Returns
    -------
    dict
        ``half_sky_critical_count`` (c), ``half_sky_detection_prob`` (P(X > c), the shape of
        ``power``), ``half_sky_detects`` (bool, the same shape).
    """
    critical = half_sky_critical_count(n_patches, p_null=significance, alpha=significance, rule=rule)
    prob = half_sky_detection(power, n_patches, p_null=significance, alpha=significance, rule=rule)
    return {"half_sky_critical_count": critical, "half_sky_detection_prob": prob, "half_sky_detects": prob >= detection_probability}


def exceedance_p_value(n_exceed: int, n: int, p_null: float) -> float:
    """P(X >= n_exceed), X ~ Binomial(n, p_null): the chance of as many exceedances or more from the null.

    Parameters
    ----------
    n_exceed, n : int
        Units above the threshold, and units.
    p_null : float
        A null unit's chance to exceed (the significance).

    Returns
    -------
    float
        The p-value (independent units).
    """
    return float(sps.binom.sf(n_exceed - 1, n, p_null))
