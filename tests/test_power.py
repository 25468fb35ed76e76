"""The Gaussianity tests of section 3 (psng.analysis.power, psng.analysis.power_table): thresholds, power, binomial
intervals, the half-sky argument and the combined statistic, on inputs with known answers."""

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest
from scipy import stats as sps

from psng.analysis import power_table as table1
from psng.analysis.power import (
    PAPER_EXAMPLE_POWER,
    FisherDiscriminant,
    binomial_interval,
    exceeds,
    half_sky_critical_count,
    half_sky_detection,
    threshold,
    thresholds,
)
from psng.analysis.power_table import (
    detection_limits,
    headline,
    paper_comparison,
    paper_differences,
    paper_example_detection,
    power_table,
)
from psng.config.schema import load as load_config
from psng.labels import COMBINED, MHW_FILTERS
from psng.sky.instrument import Channel

#: power_table's keyword arguments: the paper's choices (config/config.yaml's ``tests`` block, 126 patches per half sky)
TESTS = dict(
    significance=0.05,
    per_zone=False,
    confidence=0.68,
    interval="wilson",
    half_sky_patches=126,
    half_sky_rule="nearest",
    detection_probability=0.945,
)


def test_threshold_and_power_of_a_known_shift():
    """Null N(0,1), alternative N(1,1): the one-sided 5% test has threshold z_0.95 = 1.645 and
    power 1 - Phi(1.645 - 1) = 0.2595.  n = 200000 each: the sample quantile's standard error
    is sqrt(0.05*0.95/n)/phi(1.645) = 0.0048, the power's sqrt(p(1-p)/n) = 0.001; tolerances
    at 4 sigma."""
    rng = np.random.default_rng(1)
    null, alt = rng.standard_normal(200_000), 1.0 + rng.standard_normal(200_000)
    t = threshold(null, significance=0.05)
    assert t == pytest.approx(sps.norm.isf(0.05), abs=4 * 0.0048)
    zones = np.array(["high"] * alt.size)
    power = exceeds(alt, zones, {"high": t}).mean()
    assert power == pytest.approx(sps.norm.sf(sps.norm.isf(0.05) - 1.0), abs=4 * 0.001 + 0.0048 * sps.norm.pdf(0.645))


def test_per_zone_thresholds():
    """Two zones with null widths 1 and 2 (2:1 mix): per-zone thresholds are 1.645 and 3.29;
    the pooled one lies between and is the 95th percentile of the mixture (solved with
    brentq); a zone without a threshold is an error naming it."""
    rng = np.random.default_rng(2)
    n = 150_000
    values = np.concatenate([rng.standard_normal(2 * n), 2 * rng.standard_normal(n)])
    zones = np.array(["high"] * (2 * n) + ["low"] * n)
    per = thresholds(values, zones, significance=0.05, per_zone=True)
    assert per["high"] == pytest.approx(1.645, abs=0.03) and per["low"] == pytest.approx(3.29, abs=0.06)
    from scipy.optimize import brentq

    mixture = brentq(lambda x: (2 * sps.norm.sf(x) + sps.norm.sf(x / 2)) / 3 - 0.05, 0, 10)
    pooled = thresholds(values, zones, significance=0.05, per_zone=False)
    assert pooled["high"] == pooled["low"] == pytest.approx(mixture, abs=0.03)
    with pytest.raises(ValueError, match="low"):
        exceeds([1.0], ["low"], {"high": 0.0})


@pytest.mark.parametrize("k, n", [(0, 1000), (1, 1000), (50, 1000), (130, 1000), (550, 1000), (1000, 1000), (3, 9)])
@pytest.mark.parametrize("method, scipy_name", [("wilson", "wilson"), ("clopper-pearson", "exact")])
def test_binomial_intervals_match_scipy(k, n, method, scipy_name):
    """Our closed forms against scipy.stats.binomtest(...).proportion_ci (to rounding)."""
    lo, hi = binomial_interval(k, n, confidence=0.68, method=method)
    ref = sps.binomtest(k, n).proportion_ci(0.68, scipy_name)
    assert float(lo) == pytest.approx(ref.low, abs=1e-12)
    assert float(hi) == pytest.approx(ref.high, abs=1e-12)


def test_half_sky_matches_the_papers_example():
    """Section 3: with 126 patches a Gaussian sky has more than 10 exceedances with probability
    0.05, and a case of power 0.13 (70 GHz, 0.4 Jy, MHW2 kurtosis) with probability 0.95.
    Exact binomial tails: 0.0516 and 0.947, which the paper rounds to two figures."""
    assert half_sky_critical_count(126, p_null=0.05, alpha=0.05, rule="nearest") == 10
    assert sps.binom.sf(10, 126, 0.05) == pytest.approx(0.05, abs=0.005)
    assert float(half_sky_detection(0.13, 126, p_null=0.05, alpha=0.05, rule="nearest")) == pytest.approx(0.95, abs=0.005)
    # the pipeline's config calls the paper's example a detection, as
    # the paper does; a literal 0.95 would not (0.947 < 0.95)
    cfg = load_config(Path(__file__).parents[1] / "config/config.yaml")["tests"]
    p = float(
        half_sky_detection(PAPER_EXAMPLE_POWER, 126, p_null=cfg["significance"], alpha=cfg["significance"], rule=cfg["half_sky_rule"])
    )
    assert p >= cfg["half_sky_detection_probability"] and p < 0.95
    assert paper_example_detection(126, cfg["significance"], cfg["half_sky_rule"]) == pytest.approx(p, rel=1e-15)
    # the strict rule keeps the false alarm at or below alpha
    c = half_sky_critical_count(126, p_null=0.05, alpha=0.05, rule="strict")
    assert c == 11 and sps.binom.sf(c, 126, 0.05) <= 0.05 < sps.binom.sf(c - 1, 126, 0.05)


def test_fisher_discriminant_recovers_the_optimal_direction():
    """Two Gaussian populations with covariance S and mean shift d: Fisher's direction is
    S^-1 d, and the power of the 5% test on it is 1 - Phi(1.645 - sqrt(d S^-1 d)) (here
    sqrt(d S^-1 d) = 1.5275: power 0.4681).  n = 100000 per sample; 4-sigma tolerances."""
    rng = np.random.default_rng(3)
    cov = np.array([[1.0, 0.6], [0.6, 2.0]])
    d = np.array([0.5, 1.5])
    chol = np.linalg.cholesky(cov)
    null = rng.standard_normal((100_000, 2)) @ chol.T
    alt = d + rng.standard_normal((100_000, 2)) @ chol.T
    fisher = FisherDiscriminant.fit(null, alt)
    expected = np.linalg.solve(cov, d)
    cosine = fisher.weights @ expected / np.linalg.norm(fisher.weights) / np.linalg.norm(expected)
    assert cosine == pytest.approx(1.0, abs=1e-3)
    calib = rng.standard_normal((100_000, 2)) @ chol.T
    test = d + rng.standard_normal((100_000, 2)) @ chol.T
    t = threshold(fisher(calib), significance=0.05)
    power = np.mean(fisher(test) > t)
    delta = np.sqrt(d @ np.linalg.solve(cov, d))
    assert power == pytest.approx(sps.norm.sf(sps.norm.isf(0.05) - delta), abs=0.01)


def _synthetic_rows(rng, sim_set, cases, n_high, n_low, shift):
    """Rows like the Monte Carlo's: total maps, MHW1-3 at the optimal scale and one DWT band,
    skewness N(shift, 1) and kurtosis 3 + N(2 shift, 1) for case shift."""
    out = []
    for case in cases:
        s = shift(case)
        for zone, n in (("high", n_high), ("low", n_low)):
            for patch in range(n):
                for filt, level, band in (("mhw1", None, None), ("mhw2", None, None), ("mhw3", None, None), ("db2", 1, "d")):
                    out.append(dict(sim_set=sim_set, channel="70GHz", case=case, zone=zone, patch=patch, component="total", filter=filt,
                                    scale_offset_arcmin=0.0 if level is None else np.nan, dwt_level=level, dwt_band=band,
                                    skewness=s + rng.standard_normal(), kurtosis=3 + 2 * s + rng.standard_normal()))  # fmt: skip
    return pd.DataFrame(out)


def test_power_table_on_synthetic_sets():
    """The table's power for a shift of 1 in the skewness is the analytic 0.2595 (n = 3000,
    3 sigma = 0.024, plus the threshold's error from 3000 null draws), nosources (shift 0)
    is at the 5% false-alarm level, the combined statistic beats each single test (its
    analytic power for six independent statistics with shifts 1, 2: 1 - Phi(1.645 - sqrt(15))
    = 0.987), and the intervals bracket the power."""
    rng = np.random.default_rng(4)
    shift = {"gaussian": 0.0, "nosources": 0.0, "1000mJy": 1.0}
    null = _synthetic_rows(rng, "gaussian", ["gaussian"], 2000, 1000, shift.get)
    power = _synthetic_rows(rng, "power", ["nosources", "1000mJy"], 2000, 1000, shift.get)
    fit = _synthetic_rows(rng, "fit", ["1000mJy"], 2000, 1000, shift.get)
    table = power_table(null, power, fit, **TESTS)
    row = table[(table.case == "1000mJy") & (table["filter"] == "mhw1") & (table.statistic == "skewness")].iloc[0]
    assert row.power == pytest.approx(0.2595, abs=0.035)
    assert row.power_lo < row.power < row.power_hi
    fa = table[(table.case == "nosources") & table["filter"].isin(MHW_FILTERS)].power
    assert np.all(np.abs(fa - 0.05) < 0.02)
    comb = table[(table["filter"] == COMBINED) & (table.case == "1000mJy")].iloc[0]
    assert comb.power == pytest.approx(sps.norm.sf(sps.norm.isf(0.05) - np.sqrt(15)), abs=0.02)
    assert comb.power > table[table.case == "1000mJy"].query(f"filter != '{COMBINED}'").power.max()
    head = headline(table)
    assert set(head["filter"]) == {*MHW_FILTERS, "db2", COMBINED}
    limits = detection_limits(head)
    assert limits.set_index("family").loc["MHW", "lowest_flux_jy"] == 1.0


def test_the_read_filter_keeps_every_row_the_tests_use(setup70, patch, tmp_path):
    """psng.analysis.power_table.TEST_ROWS (the filter table1 reads the patch files with, so that the other
    rows never take memory) keeps exactly the rows test_statistics uses: simulated gaussian and
    power patches (non-optimal scales, pixel and beam rows, other components, DWT rows), read
    with the filter and without, give the same wide table; a filter that drops the Daubechies
    rows, the deliberately wrong variant, does not."""
    from psng.io import write_table

    from .conftest import simulate

    for sim_set, case in (("gaussian", "gaussian"), ("power", "500mJy")):
        rows = simulate(setup70, patch, sim_set, case, range(3), daubechies=["db2"])
        write_table(pa.Table.from_pandas(rows, preserve_index=False), tmp_path / f"{sim_set}.parquet", {})
        path = tmp_path / f"{sim_set}.parquet"
        cols = list(table1.TEST_COLUMNS)
        whole = table1.test_statistics(pd.read_parquet(path, columns=cols))
        pd.testing.assert_frame_equal(table1.test_statistics(pd.read_parquet(path, columns=cols, filters=table1.TEST_ROWS)), whole)
        with pytest.raises(AssertionError):
            pd.testing.assert_frame_equal(table1.test_statistics(pd.read_parquet(path, columns=cols, filters=table1.TEST_ROWS[:1])), whole)


def test_duplicated_patch_rows_are_refused():
    """A chunk file copied over another puts the same patches in the dataset twice: the
    wide table of the tests must refuse it (naming the duplicated keys), not keep the first
    of each pair and quietly change Table 1."""
    rows = _synthetic_rows(np.random.default_rng(6), "power", ["1000mJy"], 4, 2, lambda case: 1.0)
    table1.test_statistics(rows)  # the clean set is accepted
    doubled = pd.concat([rows, rows[rows.patch < 2]], ignore_index=True)
    with pytest.raises(ValueError, match="duplicated patches"):
        table1.test_statistics(doubled)


def test_paper_comparison_reads_the_paper_layout():
    """The paper's wide layout (s_mhw1 ... k_mhw3) is matched to our tidy rows, in percent
    (the published 70 GHz, 1 Jy row of Table 1: 55 % for the MHW2 kurtosis).  Its rows are
    matched to our channels by frequency, whatever the channel's name; a paper row at a
    frequency we do not simulate (100 GHz here) is left out."""
    paper = pd.DataFrame(
        [
            dict(channel_ghz=70, flux_limit_jy=1.0, s_mhw1=33, s_mhw2=38, s_mhw3=36, k_mhw1=52, k_mhw2=55, k_mhw3=52),
            dict(channel_ghz=100, flux_limit_jy=1.0, s_mhw1=67, s_mhw2=75, s_mhw3=74, k_mhw1=82, k_mhw2=88, k_mhw3=89),
        ]
    )
    ours = pd.DataFrame(
        [
            dict(
                channel="70GHz",
                case="1000mJy",
                flux_limit_jy=1.0,
                filter="mhw2",
                statistic="kurtosis",
                power=0.5,
                power_lo=0.48,
                power_hi=0.52,
            )
        ]
    )
    comp = paper_comparison(ours, paper, [Channel("70GHz", 70.0, 14.0)])
    assert len(comp) == 1
    r = comp.iloc[0]
    assert (r.ours_pct, r.paper_pct, r.diff_pct) == (50.0, 55.0, -5.0)
    assert r.mc_halfwidth_pct == pytest.approx(2.0)
    renamed = paper_comparison(ours.assign(channel="lfi70"), paper, [Channel("lfi70", 70.0, 14.0)])
    assert list(renamed.channel) == ["lfi70"] and renamed.paper_pct.iloc[0] == 55.0


def test_paper_differences_in_combined_monte_carlo_errors():
    """Two Monte Carlos of the same size: the error of their difference is sqrt 2 times one's.
    A half-width of 2 points gives sigma 2.83: a difference of 5 points is within 2 sigma
    (5.66), one of 6 beyond; a row without a paper value is not beyond."""
    comp = pd.DataFrame(dict(diff_pct=[5.0, -6.0, np.nan], mc_halfwidth_pct=[2.0, 2.0, 2.0]))
    got = paper_differences(comp)
    assert got.combined_sigma_pct.to_numpy() == pytest.approx([2 * np.sqrt(2)] * 3)
    assert list(got.abs_diff_pct[:2]) == [5.0, 6.0] and list(got.beyond_2_sigma) == [False, True, False]
