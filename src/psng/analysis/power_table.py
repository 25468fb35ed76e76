"""Table 1 and Figure 2: the power of the skewness and kurtosis tests (section 3).

From the Monte Carlo's per-patch rows (``results/patches``): the ``gaussian`` set gives the
null and the thresholds, the ``power`` set each case's statistics, the independent ``fit``
set trains the combined statistic.  A *test* is a filter and a statistic (MHW1-3 at the
optimal scale, a Daubechies detail band, or ``combined``); the engine is
:mod:`psng.analysis.power`, the method ``docs/models.md``, "The tests of section 3".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from psng.analysis.power import (
    PAPER_EXAMPLE_POWER,
    CombinedTest,
    half_sky_detection,
    half_sky_verdict,
    optimal_mhw,
    run_tests,
    wide_statistics,
)
from psng.labels import CASE_NOSOURCES, COMBINED, MHW_FILTERS, NOISE_ZONES, TEST_STATISTICS, case_flux_limit, case_label

__all__ = [
    "TEST_COLUMNS",
    "TEST_ROWS",
    "test_statistics",
    "power_table",
    "headline",
    "paper_comparison",
    "PAPER_SIMULATIONS",
    "paper_differences",
    "paper_example_detection",
    "detection_limits",
]

#: The patch columns that :func:`test_statistics` reads (with ``component``, ``filter`` and the
#: DWT level and band of each statistic).
TEST_COLUMNS = (
    "sim_set",
    "channel",
    "case",
    "zone",
    "patch",
    "component",
    "filter",
    "scale_offset_arcmin",
    "dwt_level",
    "dwt_band",
    *TEST_STATISTICS,
)
#: The rows that :func:`test_statistics` keeps, as a filter of the Parquet readers (pyarrow's
#: disjunctive form): the total's MHW rows at the optimal scale (the only rows with a scale
#: offset of 0) and its Daubechies rows, so that a reader never holds the others.
TEST_ROWS = [[("component", "==", "total"), ("scale_offset_arcmin", "==", 0.0)], [("component", "==", "total"), ("dwt_level", ">", 0)]]
_KEYS = ["channel", "case", "zone", "patch"]


def test_statistics(rows: pd.DataFrame) -> pd.DataFrame:
    """The flat sample of the tests: one row per (channel, case, zone, patch), one column per
    (filter, dwt_level, dwt_band, statistic) of the total maps (:func:`psng.analysis.power.wide_statistics`);
    MHW at the optimal scale only (:func:`psng.analysis.power.optimal_mhw`; level and band -1 / "" for MHW)."""
    tested = optimal_mhw(rows) | ((rows["component"] == "total") & rows["dwt_level"].notna())
    labels = ["filter", "dwt_level", "dwt_band"]
    parts = rows.loc[tested, _KEYS + labels + list(TEST_STATISTICS)]
    parts = parts.assign(dwt_level=parts["dwt_level"].fillna(-1).astype(int), dwt_band=parts["dwt_band"].fillna(""))
    return wide_statistics(parts, _KEYS, labels)


def power_table(
    null_rows: pd.DataFrame,
    case_rows: pd.DataFrame,
    train_rows: pd.DataFrame | None,
    *,
    significance: float,
    per_zone: bool,
    confidence: float,
    interval: str,
    half_sky_patches: int,
    half_sky_rule: str,
    detection_probability: float,
) -> pd.DataFrame:
    """Tidy power table: one row per channel, case and test (:func:`psng.analysis.power.run_tests`).

    ``null_rows``: the gaussian set; ``case_rows``: the power set; ``train_rows``: the fit set
    (for the combined statistic; None: no combined rows).  The combined statistic's
    direction at flux limit S is learnt from the fit set's patches at S against the even
    patches of each zone of the gaussian set; its threshold comes from the odd patches only, so
    direction, threshold and power use three independent samples.  The ``nosources`` case is
    tested with the direction of the lowest flux limit.  The keyword arguments are the config's
    ``tests`` block (``per_zone``: ``per_zone_thresholds``, ``detection_probability``:
    ``half_sky_detection_probability``) and the patches of a half sky.
    """
    null = test_statistics(null_rows)
    cases = test_statistics(case_rows)
    train = test_statistics(train_rows) if train_rows is not None else None
    out = []
    for channel in sorted(cases.index.get_level_values("channel").unique()):
        null_ch = null.xs(channel, level="channel").droplevel("case")
        combined = _combined_tests(null_ch, train.xs(channel, level="channel") if train is not None else None)
        cases_ch = cases.xs(channel, level="channel")
        for case in _case_order(cases_ch.index.get_level_values("case").unique()):
            block = cases_ch.xs(case, level="case")
            flux = case_flux_limit(case)
            key = (min(combined) if flux is None else flux) if combined else None
            results = run_tests(
                null_ch, block, significance=significance, per_zone=per_zone, zone="zone", combined=combined.get(key) if combined else None
            )
            out += [_row(channel, case, r, confidence, interval) for r in results]
    table = pd.DataFrame(out)
    verdict = half_sky_verdict(
        table["power"].to_numpy(),
        half_sky_patches,
        significance=significance,
        rule=half_sky_rule,
        detection_probability=detection_probability,
    )
    for name, value in verdict.items():
        table[name] = value
    table["threshold_mode"] = "per_zone" if per_zone else "pooled"
    return table


def _combined_tests(null_ch: pd.DataFrame, train_ch: pd.DataFrame | None) -> dict:
    """flux limit -> the combined test trained at it (:class:`psng.analysis.power.CombinedTest`)."""
    if train_ch is None:
        return {}
    out = {}
    for case in train_ch.index.get_level_values("case").unique():
        flux = case_flux_limit(case)
        if flux is None:
            continue
        out[flux] = CombinedTest.train(null_ch, train_ch.xs(case, level="case"), group="zone", trained_at_jy=flux)
    return out


def _row(channel, case, result, confidence, interval) -> dict:
    filt, statistic = result.test[0], result.test[-1]
    level, band = (result.test[1], result.test[2]) if len(result.test) == 4 else (-1, "")
    lo, hi = result.interval(confidence=confidence, method=interval)
    return dict(
        channel=channel,
        case=case,
        flux_limit_jy=case_flux_limit(case),
        filter=filt,
        statistic=statistic,
        dwt_level=None if level < 0 else int(level),
        dwt_band=band or None,
        **{f"threshold_{zone}": float(result.thresholds.get(zone, np.nan)) for zone in NOISE_ZONES},
        n_null=result.n_null,
        n_sims=result.n,
        n_exceed=result.n_exceed,
        power=result.power,
        power_lo=lo,
        power_hi=hi,
        trained_at_jy=result.trained_at_jy,
    )


def _case_order(cases) -> list:
    """The cases without sources first, then by flux limit."""
    return sorted(cases, key=lambda c: -1.0 if case_flux_limit(c) is None else case_flux_limit(c))


def headline(table: pd.DataFrame, daubechies: str | None = "db2") -> pd.DataFrame:
    """The rows of Table 1 and Figure 2: MHW1-3, the combined statistic, and for each
    Daubechies wavelet its best detail band per case and statistic (as the paper plotted:
    the band of highest power, a maximum over 3 x levels noisy powers, so biased upwards
    near the false-alarm rate)."""
    keep = table[table["dwt_level"].isna()]
    dwt = table[table["dwt_level"].notna()]
    if len(dwt):
        best = dwt.loc[dwt.groupby(["channel", "case", "filter", "statistic"])["power"].idxmax()]
        keep = pd.concat([keep, best], ignore_index=True)
    return keep.reset_index(drop=True)


def paper_comparison(table: pd.DataFrame, paper: pd.DataFrame, channels) -> pd.DataFrame:
    """Our MHW powers (percent) next to the paper's Table 1: one row per channel, case, filter,
    statistic, with the difference and our 68% half-width (Monte Carlo uncertainty).
    ``channels``: our channels (:class:`psng.sky.instrument.Channel`), in order, matched to the
    paper's rows by frequency (:meth:`~psng.sky.instrument.Channel.paper_rows`); the paper's rows of
    other frequencies are left out.  A channel the paper did not simulate gets a row for each
    of our cases with ``paper_pct`` and ``diff_pct`` NaN (no paper value)."""
    rows = []
    for channel in channels:
        ours_ch = table[(table.channel == channel.name) & table["filter"].isin(MHW_FILTERS)]
        refs = channel.paper_rows(paper)
        if refs.empty:
            cases = [(case, None) for case in _case_order(ours_ch.case.unique())]
        else:
            cases = [(CASE_NOSOURCES if pd.isna(p.flux_limit_jy) else case_label(p.flux_limit_jy), p) for _, p in refs.iterrows()]
        for case, p in cases:
            for f in MHW_FILTERS:
                for s in TEST_STATISTICS:
                    prefix = s[0]  # the paper's columns: s_mhwN, k_mhwN
                    ours = ours_ch[(ours_ch.case == case) & (ours_ch["filter"] == f) & (ours_ch.statistic == s)]
                    if ours.empty:
                        continue
                    o = ours.iloc[0]
                    paper_pct = np.nan if p is None else float(p[f"{prefix}_{f}"])
                    rows.append(
                        dict(
                            channel=channel.name,
                            case=case,
                            flux_limit_jy=o.flux_limit_jy,
                            filter=f,
                            statistic=s,
                            ours_pct=100 * o.power,
                            paper_pct=paper_pct,
                            diff_pct=100 * o.power - paper_pct,
                            mc_halfwidth_pct=50 * (o.power_hi - o.power_lo),
                        )
                    )
    columns = ["channel", "case", "flux_limit_jy", "filter", "statistic", "ours_pct", "paper_pct", "diff_pct", "mc_halfwidth_pct"]
    return pd.DataFrame(rows, columns=columns)


#: the size of the paper's Monte Carlo behind each power of its Table 1 (section 3: about 1000
#: simulations per case)
PAPER_SIMULATIONS = 1000


def paper_differences(comparison: pd.DataFrame) -> pd.DataFrame:
    """How far each of our powers is from the paper's, in Monte Carlo errors.

    The difference of two Monte Carlo powers of the same size has about sqrt 2 times the error
    of one: ``combined_sigma_pct`` is our 68% half-width (``mc_halfwidth_pct``) times sqrt 2,
    taking the paper's Monte Carlo (:data:`PAPER_SIMULATIONS`) as the size of ours.

    Parameters
    ----------
    comparison : pandas.DataFrame
        :func:`paper_comparison` (columns ``diff_pct``, ``mc_halfwidth_pct``, in percentage points).

    Returns
    -------
    pandas.DataFrame
        ``comparison`` with ``abs_diff_pct`` = |ours - paper| and ``combined_sigma_pct`` (percentage
        points), and ``beyond_2_sigma`` (bool: the difference exceeds twice that sigma; False where
        the paper has no value).
    """
    d = comparison.diff_pct.abs()
    sigma = comparison.mc_halfwidth_pct * np.sqrt(2)  # ours and the paper's, each about one Monte Carlo of our size
    return comparison.assign(abs_diff_pct=d, combined_sigma_pct=sigma, beyond_2_sigma=d > 2 * sigma)


def paper_example_detection(half_sky_patches: int, significance: float, rule: str) -> float:
    """The paper's half-sky example under our rule: the probability that a half sky of
    ``half_sky_patches`` patches detects a case of per-patch power :data:`~psng.analysis.power.PAPER_EXAMPLE_POWER`
    (section 3: 70 GHz, 0.4 Jy, MHW2 kurtosis; the paper quotes 0.95 for its 126 patches).

    Parameters
    ----------
    half_sky_patches : int
        Patches of one half sky.
    significance : float
        The tests' false-alarm rate, also the half sky's (``tests.significance``).
    rule : str
        The critical count's rule (``tests.half_sky_rule``: ``nearest`` or ``strict``).

    Returns
    -------
    float
        P(X > c), X ~ Binomial(half_sky_patches, 0.13) (:func:`~psng.analysis.power.half_sky_detection`).
    """
    return float(half_sky_detection(PAPER_EXAMPLE_POWER, half_sky_patches, p_null=significance, alpha=significance, rule=rule))


def detection_limits(table: pd.DataFrame) -> pd.DataFrame:
    """Per channel and test family, the lowest flux limit a half sky detects (None if none),
    with the test that does it."""
    out = []
    for channel, block in table.groupby("channel"):
        for family, sel in (
            ("MHW", block["filter"].isin(MHW_FILTERS)),
            (COMBINED, block["filter"] == COMBINED),
            ("Daubechies", block["dwt_level"].notna()),
        ):
            hits = block[sel & block["half_sky_detects"] & block["flux_limit_jy"].notna()]
            if hits.empty:
                out.append(dict(channel=channel, family=family, lowest_flux_jy=None, test=None, detection_prob=None))
                continue
            best = hits.sort_values(["flux_limit_jy", "half_sky_detection_prob"], ascending=[True, False]).iloc[0]
            test = f"{best['filter']} {best.statistic}" + (f" L{int(best.dwt_level)}{best.dwt_band}" if pd.notna(best.dwt_level) else "")
            out.append(
                dict(
                    channel=channel,
                    family=family,
                    lowest_flux_jy=best.flux_limit_jy,
                    test=test,
                    detection_prob=best.half_sky_detection_prob,
                )
            )
    return pd.DataFrame(out)
