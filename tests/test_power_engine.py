"""Table 1's engine (psng.analysis.power: run_tests, Exceedances, half_sky_verdict, CombinedTest) on samples
drawn from known distributions: the null's exceedance rate is the significance, a shifted alternative's is
1 - Phi(z - mu), the share of groups above the critical count is the binomial tail, and the combined test's
direction and threshold come from the two halves of the null."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from psng.analysis.power import (
    CombinedTest,
    calibration_half,
    exceedance_p_value,
    half_sky_verdict,
    run_tests,
)
from psng.labels import COMBINED, COMBINED_STATISTIC, MHW_FILTERS, TEST_STATISTICS

ALPHA = 0.05
Z = sps.norm.isf(ALPHA)  # the N(0, 1) null's 95th percentile


def sample(rng, groups, units, shift=0.0, scale=1.0, level="sky"):
    """A sample of groups x units test units (index ``level``, ``unit``), one N(shift, scale) column per
    MHW filter and statistic (independent columns)."""
    index = pd.MultiIndex.from_product([range(groups), range(units)], names=[level, "unit"])
    columns = pd.MultiIndex.from_product([MHW_FILTERS, TEST_STATISTICS], names=["filter", "statistic"])
    return pd.DataFrame(shift + scale * rng.standard_normal((index.size, columns.size)), index=index, columns=columns)


def binomial_error(p, n):
    """The binomial error of the mean of n units' exceedances, each with probability p."""
    return np.sqrt(p * (1 - p) / n)


def test_the_null_exceeds_its_threshold_at_the_significance_and_a_shift_at_its_power():
    """run_tests, null N(0, 1) of 30000 units: the threshold t is the null's 95th percentile, z = 1.645, within 4
    of its standard errors (sqrt(alpha (1 - alpha) / n) / phi(z)); given t, a fresh null exceeds it with
    probability 1 - Phi(t) and an alternative N(0.5, 1) with 1 - Phi(t - 0.5) (about 0.126): each exceedance rate
    within 4 binomial errors of the mean of its 30000 units."""
    rng = np.random.default_rng(1)
    null, fresh, alt = sample(rng, 100, 300), sample(rng, 100, 300), sample(rng, 100, 300, shift=0.5)
    n = null.shape[0]
    for shift, tested in ((0.0, fresh), (0.5, alt)):
        for result in run_tests(null, tested, significance=ALPHA, per_zone=False, zone=None):
            t = result.thresholds["all"]
            assert result.n_null == n and result.n == n
            assert abs(t - Z) < 4 * binomial_error(ALPHA, n) / sps.norm.pdf(Z)
            truth = sps.norm.sf(t - shift)
            assert abs(result.power - truth) < 4 * binomial_error(truth, n), (result.test, shift, result.power, truth)


def test_the_interval_brackets_the_power_with_its_binomial_half_width():
    """Exceedances.interval: at n = 30000 the Wilson 68 % interval is the normal one, half-width
    sqrt(p (1 - p) / n) (to 1e-3 of it: the Wilson correction is of order 1/n relative)."""
    rng = np.random.default_rng(2)
    null, alt = sample(rng, 100, 300), sample(rng, 100, 300, shift=1.0)
    for result in run_tests(null, alt, significance=ALPHA, per_zone=False, zone=None):
        lo, hi = result.interval(confidence=0.68, method="wilson")
        p = result.power
        assert lo < p < hi
        assert (hi - lo) / 2 == pytest.approx(sps.norm.isf(0.16) * np.sqrt(p * (1 - p) / result.n), rel=1e-3)


def test_per_zone_thresholds_give_each_zone_the_significance():
    """Two zones of 20000 units, null widths 1 and 2: with per_zone each zone's threshold is its own quantile
    (t_zone / width near z) and a fresh null exceeds it at 1 - Phi(t_zone / width), about alpha in each zone;
    pooled, one threshold for both (near the 1:1 mixture's 95th percentile, solved with brentq), the narrow zone
    exceeding less than alpha and the wide one more.  Rates within 4 binomial errors of the mean of each zone's
    units, thresholds within 4 of their standard errors (sqrt(alpha (1 - alpha) / n) over the null's density)."""
    rng = np.random.default_rng(3)
    widths = {"high": 1.0, "low": 2.0}

    def zoned(n):
        return pd.concat([sample(rng, 1, n, scale=s, level="zone").rename(index={0: z}, level="zone") for z, s in widths.items()])

    null, fresh = zoned(20000), zoned(20000)
    for result in run_tests(null, fresh, significance=ALPHA, per_zone=True, zone="zone"):
        for z, width in widths.items():
            t = result.thresholds[z]
            assert abs(t / width - Z) < 4 * binomial_error(ALPHA, 20000) / sps.norm.pdf(Z)
            truth = sps.norm.sf(t / width)
            assert abs(result.above.xs(z, level="zone").mean() - truth) < 4 * binomial_error(truth, 20000)
    from scipy.optimize import brentq

    mixture = brentq(lambda x: (sps.norm.sf(x) + sps.norm.sf(x / 2)) / 2 - ALPHA, 0, 10)
    density = (sps.norm.pdf(mixture) + sps.norm.pdf(mixture / 2) / 2) / 2
    for result in run_tests(null, fresh, significance=ALPHA, per_zone=False, zone="zone"):
        t = result.thresholds["high"]
        assert result.thresholds["low"] == t and abs(t - mixture) < 4 * binomial_error(ALPHA, 40000) / density
        rates = {z: result.above.xs(z, level="zone").mean() for z in widths}
        for z, width in widths.items():
            truth = sps.norm.sf(t / width)
            assert abs(rates[z] - truth) < 4 * binomial_error(truth, 20000)
        assert rates["high"] < ALPHA < rates["low"]


def test_the_share_of_groups_above_the_critical_count_is_the_binomial_tail():
    """half_sky_verdict and Exceedances.counts: 2000 groups ("skies") of 126 units each, an alternative N(0.3, 1)
    whose per-unit power, given the threshold t, is p = 1 - Phi(t - 0.3): the share of groups with more than
    c = 10 units above t is P(X > c), X ~ Binomial(126, p) (the half-sky argument of section 3), within 4 binomial
    errors of the mean over the 2000 groups; the verdict's P(X > c) at the measured power is that tail, within
    4 times dP/dp times the power's binomial error.  A Gaussian sky is above c at the same tail with p = 1 - Phi(t)."""
    rng = np.random.default_rng(4)
    null = sample(rng, 2000, 126)
    for shift in (0.3, 0.0):
        result = run_tests(null, sample(rng, 2000, 126, shift=shift), significance=ALPHA, per_zone=False, zone=None)[0]
        p = sps.norm.sf(result.thresholds["all"] - shift)
        verdict = half_sky_verdict(result.power, 126, significance=ALPHA, rule="nearest", detection_probability=0.945)
        c = verdict["half_sky_critical_count"]
        assert c == 10
        tail = sps.binom.sf(c, 126, p)
        assert abs(np.mean(result.counts("sky") > c) - tail) < 4 * binomial_error(tail, 2000), (shift, tail)
        slope = (sps.binom.sf(c, 126, p + 1e-6) - tail) / 1e-6
        assert abs(float(verdict["half_sky_detection_prob"]) - tail) < 4 * slope * binomial_error(p, result.n)
        assert verdict["half_sky_detects"] == (verdict["half_sky_detection_prob"] >= 0.945)


def test_the_p_value_is_the_binomial_tail_at_and_above_the_count():
    """exceedance_p_value(k, n, p) = P(X >= k): 1 at k = 0, P(X >= 1) = 1 - (1 - p)^n, and it never rises with k."""
    assert exceedance_p_value(0, 80, ALPHA) == pytest.approx(1.0)
    assert exceedance_p_value(1, 80, ALPHA) == pytest.approx(1 - (1 - ALPHA) ** 80, rel=1e-12)
    p = [exceedance_p_value(k, 80, ALPHA) for k in range(81)]
    assert all(a >= b for a, b in zip(p, p[1:], strict=False))


def test_the_combined_test_trains_on_one_half_of_the_null_and_takes_its_threshold_from_the_other():
    """CombinedTest.train: the null's units alternate within each group (calibration_half), the direction w is fit
    on the even ones and the threshold's null is the odd ones (n_null = half the null).  Six independent
    unit-variance statistics: on a sample N(s, 1)^6 the discriminant t = w . (x - mu_0) is normal with mean
    w . (s - mu_0) and sd |w|, so given w and the threshold tau the power is 1 - Phi((tau - w . (s - mu_0)) / |w|):
    for s = 0 (the false alarm, about alpha) and s = 0.3 (about 1 - Phi(z - 0.3 sqrt 6)), within 4 binomial errors
    of the mean of the 20000 units; Fisher's direction for equal covariances is along (1, ..., 1) (cosine > 0.99:
    the fit's error on each weight is about 1/sqrt(10000) of its 0.3)."""
    rng = np.random.default_rng(5)
    null, train = sample(rng, 40, 500), sample(rng, 40, 500, shift=0.3)
    half = calibration_half(null.index, "sky")
    assert half.sum() == null.shape[0] // 2 and list(half[:4]) == [True, False, True, False]
    comb = CombinedTest.train(null, train, group="sky", trained_at_jy=1.0)
    assert comb.null.index.equals(null.index[~half])
    w, mu0 = comb.fisher.weights, comb.fisher.null_mean
    assert w.sum() / np.linalg.norm(w) / np.sqrt(w.size) > 0.99
    n = null.shape[0]
    for shift in (0.0, 0.3):
        result = run_tests(null, sample(rng, 40, 500, shift=shift), significance=ALPHA, per_zone=False, zone=None, combined=comb)[-1]
        assert result.test == (COMBINED, COMBINED_STATISTIC) and result.trained_at_jy == 1.0
        assert result.n_null == n // 2
        truth = sps.norm.sf((result.thresholds["all"] - w @ (shift - mu0)) / np.linalg.norm(w))
        assert abs(result.power - truth) < 4 * binomial_error(truth, n), (shift, result.power, truth)


def test_a_sample_with_a_statistic_not_finite_is_refused():
    """A NaN in the tested sample is an error naming the test, not a unit below every threshold."""
    rng = np.random.default_rng(6)
    null, alt = sample(rng, 2, 50), sample(rng, 2, 50)
    alt.iloc[3, 2] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        run_tests(null, alt, significance=ALPHA, per_zone=False, zone=None)
