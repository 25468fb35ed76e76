"""Table 1 explained (psng.analysis.power_prediction, issue #26): the power of a test predicted from
the filtered source cumulants (eqs 12-14, 18-23), on inputs with known answers."""

import numpy as np
import pandas as pd
import pytest

from psng.analysis.power_prediction import explain_power, predicted_statistic, source_design
from psng.filters.statistics import cumulants
from psng.labels import TEST_STATISTICS
from psng.sky.instrument import Channel
from psng.theory import mhw_cumulant_factor
from psng.units import arcmin_to_rad

UNIT = {2: 1.0, 3: 1.0, 4: 1.0}  # the pixel "filter": D_m = 1


def _k(x):
    """k2, k3, k4 of each map of x (shape (n, rows, cols)) as a dict of arrays."""
    c = cumulants(x)
    return {"k2": c[:, 0], "k3": c[:, 1], "k4": c[:, 2], "skewness": c[:, 3], "kurtosis": c[:, 4]}


def test_without_sources_the_statistic_is_the_backgrounds():
    """Eqs 18-23 with no sources: s = k3 / k2^1.5 and k = k4 / k2^2 + 3 of the background itself, to
    rounding (1e-12 relative); a wrong power of sigma (k2^2 for the skewness) would be off by a
    factor k2^0.5 ~ 1e-5."""
    rng = np.random.default_rng(3)
    bg = _k(1e-5 * rng.standard_normal((20, 64, 64)))
    none = {m: np.zeros(20) for m in ("k2", "k3", "k4")}
    for statistic in TEST_STATISTICS:
        np.testing.assert_allclose(predicted_statistic(statistic, bg, none, UNIT), bg[statistic], rtol=1e-12)


def test_cumulants_of_background_plus_sources_add():
    """The statistic of a Gaussian map plus sparse Poisson sources against the prediction from
    each part's own cumulants (the cross terms' sample moments have zero mean): over 300 maps
    of 64 x 64 pixels the mean difference of skewness (kurtosis) must lie within 3 errors of
    that mean (the check of the method itself; 3 errors: a 0.3 % false failure rate).  With the
    source cumulants scaled by 1.2 (a K_ps 20 % off), the same mean must lie beyond 3 errors:
    the source term is ~0.09 in skewness and ~0.3 in kurtosis, the scatter of the difference
    per map ~0.03 (0.15), so 20 % of the term is ~11 (7) errors of the mean away."""
    rng = np.random.default_rng(11)
    n, npix = 300, 64
    bg = 1e-5 * rng.standard_normal((n, npix, npix))
    src = np.zeros_like(bg)
    for i in range(n):  # ~160 sources per map, dn/dS ~ S^-2.5 from 0.3 to 4 times the background rms
        k = rng.poisson(160)
        s = 1e-5 * 0.3 * (1.0 - rng.random(k)) ** (-1.0 / 1.5)
        np.add.at(src[i], (rng.integers(0, npix, k), rng.integers(0, npix, k)), np.minimum(s, 4e-5))
    total, kb, ks = _k(bg + src), _k(bg), _k(src)
    for statistic in TEST_STATISTICS:
        for scale, must_pass in ((None, True), ({3: 1.2, 4: 1.2}, False)):
            d = predicted_statistic(statistic, kb, ks, UNIT, scale) - total[statistic]
            err = d.std(ddof=1) / np.sqrt(n)
            ok = bool(np.isfinite(d.mean()) and abs(d.mean()) <= 3 * err)
            assert ok is must_pass, (statistic, scale, d.mean(), err)


def test_source_design_is_eq14_at_the_optimal_scale():
    """D_m of each filter is psng.theory's eq. 14 at the scale of the scales file, for m = 2, 3, 4
    (exactly the same call: the function only gathers them)."""
    channel = Channel("100GHz", 100.0, 9.5)
    scales = {"mhw1": {"scale_arcmin": 3.46}, "mhw2": {"scale_arcmin": 5.04}, "mhw3": {"scale_arcmin": 6.26}}
    d = source_design(scales, channel, 3.0)
    want = mhw_cumulant_factor(4, 2, float(arcmin_to_rad(5.04)), float(arcmin_to_rad(3.0)), channel.gamma_rad)
    assert d["mhw2"][4] == want and set(d) == {"mhw1", "mhw2", "mhw3"} and set(d["mhw1"]) == {2, 3, 4}


def _toy(n=400, seed=5, k3_src=2.0, k4_src=3.0):
    """A one-channel, one-filter power set whose totals are exactly background + sources (D_m = 1),
    a Table 1 with its threshold, and the paper's Tables 1 and 3."""
    rng = np.random.default_rng(seed)
    zones = np.where(np.arange(n) % 3 == 0, "low", "high")
    bg = {"k2": 1.0 + 0.1 * rng.random(n), "k3": 0.3 * rng.standard_normal(n), "k4": 0.3 * rng.standard_normal(n)}
    src = {"k2": 0.1 * rng.random(n), "k3": k3_src * rng.exponential(1.0, n), "k4": k4_src * rng.exponential(1.0, n)}

    def frame(case, component, filt, k):
        out = pd.DataFrame({"channel": "70GHz", "case": case, "zone": zones, "patch": np.arange(n), "component": component})
        out = out.assign(filter=filt, **{m: k[m] for m in ("k2", "k3", "k4")})
        return out.assign(skewness=k["k3"] / k["k2"] ** 1.5, kurtosis=k["k4"] / k["k2"] ** 2 + 3.0)

    tot = {m: bg[m] + src[m] for m in ("k2", "k3", "k4")}
    parts = [frame("nosources", "total", f, bg) for f in ("mhw1", "mhw2", "mhw3")]
    parts += [frame("400mJy", "total", f, tot) for f in ("mhw1", "mhw2", "mhw3")]
    parts += [frame("400mJy", "sources", "pixel", src)]
    rows = pd.concat(parts, ignore_index=True)
    thr = {"skewness": 1.0, "kurtosis": 4.5}
    table1 = []
    for f in ("mhw1", "mhw2", "mhw3"):
        for s, t in thr.items():
            stat = tot["k3"] / tot["k2"] ** 1.5 if s == "skewness" else tot["k4"] / tot["k2"] ** 2 + 3.0
            p = float(np.mean(stat > t))
            table1.append(
                dict(channel="70GHz", case="400mJy", flux_limit_jy=0.4, filter=f, statistic=s, dwt_level=None, power=p)
                | dict(power_lo=p - 0.01, power_hi=p + 0.01, threshold_high=t, threshold_low=t)
            )
    table1 = pd.DataFrame(table1)
    paper1 = pd.DataFrame([{"channel_ghz": 70.0, "flux_limit_jy": 0.4} | {f"{s}_mhw{n}": 50.0 for s in "sk" for n in (1, 2, 3)}])
    mean = {m: float(np.mean(src[m])) for m in ("k3", "k4")}
    return table1, rows, paper1, mean


def test_explain_power_reproduces_an_additive_simulation_and_splits_the_counts():
    """Totals built as background + sources: the prediction with our sources is the simulated power
    exactly (pred_error 0); with the paper's K_ps equal to ours the counts explain nothing
    (counts_pct 0); with the paper's K_ps half ours the power falls, so counts_pct > 0; and
    every column is finite (a NaN would pass a comparison written as ``not x > tol``)."""
    channel = Channel("70GHz", 70.0, 14.0)
    table1, rows, paper1, mean = _toy()
    designs = {"70GHz": {f: UNIT for f in ("mhw1", "mhw2", "mhw3")}}
    same = pd.DataFrame([{"channel_ghz": 70.0, "flux_limit_jy": 0.4, "k3_ps_mean": mean["k3"], "k4_ps_mean": mean["k4"]}])
    out = explain_power(table1, rows, designs, paper1, same, [channel])
    assert len(out) == 6
    cols = ["power_pred", "power_pred_paper_kps", "power_high", "power_low", "diff_pct", "counts_pct", "residual_pct"]
    assert np.isfinite(out[cols].to_numpy(float)).all()
    np.testing.assert_allclose(out["pred_error_pct"], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["counts_pct"], 0.0, atol=1e-12)
    np.testing.assert_allclose(out["k3_ps_ratio"], 1.0, rtol=1e-12)
    assert bool(out.loc[out["filter"] == "mhw2", "paper_example"].tolist() == [False, True])  # 70 GHz, 0.4 Jy, MHW2 kurtosis
    half = same.assign(k3_ps_mean=mean["k3"] / 2, k4_ps_mean=mean["k4"] / 2)
    low = explain_power(table1, rows, designs, paper1, half, [channel])
    assert (low["counts_pct"] > 0).all() and (low["power_pred_paper_kps"] < low["power"]).all()
    np.testing.assert_allclose(low["residual_pct"] + low["counts_pct"], low["diff_pct"], atol=1e-12)


def test_explain_power_needs_the_nosources_backgrounds():
    """Without the nosources case there is no background: refused, naming the case."""
    table1, rows, paper1, mean = _toy()
    rows = rows[rows["case"] != "nosources"]
    designs = {"70GHz": {f: UNIT for f in ("mhw1", "mhw2", "mhw3")}}
    paper3 = pd.DataFrame([{"channel_ghz": 70.0, "flux_limit_jy": 0.4, "k3_ps_mean": 1.0, "k4_ps_mean": 1.0}])
    with pytest.raises(ValueError, match="nosources"):
        explain_power(table1, rows, designs, paper1, paper3, [Channel("70GHz", 70.0, 14.0)])
