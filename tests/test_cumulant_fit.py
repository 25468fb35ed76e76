"""Section 4: the GLS cumulant fit (eqs 24-25), eqs 32-34, and the known-power-law recovery."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from psng.analysis.cumulant_fit import (
    FitInputs,
    design_report,
    fit_design,
    fit_inputs,
    fit_inputs_report,
    gls_error,
    gls_fit,
    half_sky_summary,
    powerlaw_half_skies,
)
from psng.config.schema import load as load_config
from psng.labels import MHW_FILTERS
from psng.sky.instrument import Channel
from psng.theory import powerlaw_from_cumulants, powerlaw_k3, powerlaw_k4
from psng.units import arcmin_to_rad, flux_to_temperature_factor

from .conftest import simulate


def test_gls_matches_the_closed_form():
    """K = g^T C^-1 c / g^T C^-1 g and sigma = (g^T C^-1 g)^-1/2 (minimum of eq. 24), against
    an explicit minimisation of chi^2 on a grid and the closed form written out; and on
    synthetic data with known covariance the estimate is unbiased with the predicted scatter
    (20000 draws: mean within 4 sigma/sqrt(n), scatter within 3%)."""
    rng = np.random.default_rng(0)
    p = 5
    a = rng.standard_normal((p, p))
    cov = a @ a.T + p * np.eye(p)
    g = rng.uniform(0.5, 2.0, p)
    c = 3.0 * g + rng.multivariate_normal(np.zeros(p), cov)
    fit = gls_fit(c, g, cov)
    k, sigma = fit.estimate, fit.error
    inv = np.linalg.inv(cov)
    assert k[0] == pytest.approx((g @ inv @ c) / (g @ inv @ g), rel=1e-12)
    assert sigma == pytest.approx((g @ inv @ g) ** -0.5, rel=1e-12)
    grid = np.linspace(k[0] - 1, k[0] + 1, 20001)
    chi2 = [(c - t * g) @ inv @ (c - t * g) for t in grid]
    assert grid[int(np.argmin(chi2))] == pytest.approx(k[0], abs=1e-4)
    # the residual chi^2 at the estimate (eq. 24's minimum) and K = w . c
    assert fit.chi2[0] == pytest.approx(min(chi2), rel=1e-6)
    assert fit.weights @ c == pytest.approx(k[0], rel=1e-12) and fit.weights @ g == pytest.approx(1.0, rel=1e-12)
    draws = 3.0 * g + rng.multivariate_normal(np.zeros(p), cov, size=20000)
    ks = gls_fit(draws, g, cov).estimate
    assert abs(ks.mean() - 3.0) < 4 * sigma / np.sqrt(ks.size)
    assert ks.std() == pytest.approx(sigma, rel=0.03)
    with pytest.raises(ValueError, match="shapes"):
        gls_fit(c[:3], g, cov)
    assert gls_error(g, cov) == sigma


def test_fit_inputs_report_gives_each_zones_gls_error():
    """The log of a channel's fit: with C = 4 I over two columns and g = (1, 1), the GLS error
    of one patch is (g^T C^-1 g)^-1/2 = (2 / 4)^-1/2 = 1.41 and the condition number 1."""
    cov = {("high", 3): 4.0 * np.eye(2)}
    inputs = FitInputs((("mhw1", 0.0), ("mhw2", 0.0)), {}, cov, {3: np.ones(2)}, {"high": 10}, {})
    text = fit_inputs_report("70GHz", inputs)
    assert text.splitlines()[1] == "  high K3: covariance condition number 1, GLS error 1.41"
    assert design_report(pd.DataFrame(dict(ratio=[0.99, 1.02]))) == "design vs simulation: ratio 0.9900 - 1.0200"


def test_eqs_32_to_34_round_trip():
    """(A, alpha) -> K3, K4 (eqs 30-31) -> (A, alpha) (eqs 32-34), exact to rounding, for
    the paper's range of slopes and flux limits."""
    g = flux_to_temperature_factor(70.0)
    ap = (3.0 * np.pi / 180 / 60) ** 2
    for amplitude, alpha, s in ((22.1, 2.32, 1.0), (20.0, 2.35, 0.7), (30.0, 1.8, 0.3), (5.0, 3.1, 0.1)):
        k3 = powerlaw_k3(amplitude, alpha, s, g, ap)
        k4 = powerlaw_k4(amplitude, alpha, s, g, ap)
        a2, amp2, reason = powerlaw_from_cumulants(k3, k4, s, g, ap)
        assert reason == ""
        assert a2 == pytest.approx(alpha, rel=1e-12)
        assert amp2 == pytest.approx(amplitude, rel=1e-10)


def test_half_sky_aggregation_and_powerlaw_half_skies():
    """Half-sky means, mean and rms over half skies, and relative errors |K - K_ps| / K_ps in
    percent, on a hand-made table; eqs 32-34 per half sky give back the power law from
    exact cumulants (relative error 0)."""
    from psng.sky.instrument import Channel

    g = flux_to_temperature_factor(100.0)
    ap = (3.0 * np.pi / 180 / 60) ** 2
    k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, g, ap), powerlaw_k4(20.0, 2.3, 1.0, g, ap)
    rows = []
    for half, factor in ((0, 1.1), (1, 0.9)):
        for patch in range(4):
            rows.append(
                dict(
                    estimator="gaussian_total",
                    flux_limit_jy=1.0,
                    half_sky=half,
                    patch=patch,
                    k3=k3 * factor,
                    k4=k4 * factor,
                    k3_ps=k3,
                    k4_ps=k4,
                )
            )
    agg, per_half = half_sky_summary(pd.DataFrame(rows))
    r = agg.iloc[0]
    assert r.k3_mean == pytest.approx(k3) and r.k3_rms == pytest.approx(np.std([1.1 * k3, 0.9 * k3], ddof=1))
    assert r.dk3_mean == pytest.approx(10.0) and r.dk3_rms == pytest.approx(0.0, abs=1e-9)
    table, _ = powerlaw_half_skies(per_half, Channel("100GHz", 100.0, 9.5), ap)
    t = table.iloc[0]
    assert t.alpha_ps_mean == pytest.approx(2.3, rel=1e-12) and t.a_ps_mean == pytest.approx(20.0, rel=1e-10)
    assert t.n_defined == 2 and t.n_excluded == 0 and t.excluded_half_skies == ""


def test_fit_bias_error_adds_the_common_offset_error():
    """The bias of the fit over n half skies, mean(K - K_ps), has the error
    (rms^2 / n + e_0^2)^1/2: the half skies' scatter averages down, the error e_0 of the
    gaussian-set mean that all of them subtracted does not.  Hand-made numbers: rms 2, n 4,
    e_0 1.5: error (1 + 2.25)^1/2 = 1.803; without an offset column e_0 = 0."""
    from psng.analysis.cumulant_fit import fit_bias

    z = np.array([-1.5, 0.5, 0.5, 0.5])
    z = z / z.std(ddof=1)  # unit rms, mean 0
    per_half = pd.DataFrame(
        dict(estimator="gaussian_total", flux_limit_jy=1.0, half_sky=range(4), k3=1.0, k3_ps=1.0, dk3=0.0, k4_ps=10.0, dk4=0.0)
    ).assign(k4=10.0 + 0.5 + 2.0 * z, k4_offset_error=1.5, k3_offset_error=0.0)
    row = fit_bias(per_half).iloc[0]
    assert row.k4_bias_mean == pytest.approx(0.5)
    assert row.k4_bias_error == pytest.approx(np.sqrt(2.0**2 / 4 + 1.5**2))
    assert row.k4_bias_in_errors == pytest.approx(0.5 / np.sqrt(1 + 2.25))
    plain = fit_bias(per_half.drop(columns=["k4_offset_error", "k3_offset_error"])).iloc[0]
    assert plain.k4_bias_error == pytest.approx(1.0) and plain.k4_offset_error == 0.0


def test_half_skies_outside_eqs_32_34_are_counted_not_dropped():
    """Eqs 32-34 define a power law only for K3, K4 > 0 and c < 1 (eq. 34): a half sky with
    K4 < 0 (noise-dominated, as below 0.6 Jy at 70 GHz) and one with c >= 1 (K4 too large
    for its K3) give NaN, and both are listed with the reason, beside the n kept."""
    from psng.sky.instrument import Channel

    g = flux_to_temperature_factor(70.0)
    ap = (3.0 * np.pi / 180 / 60) ** 2
    k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, g, ap), powerlaw_k4(20.0, 2.3, 1.0, g, ap)
    c_one = g * k3 * 1.0 / ap  # the K4 at which c = 1 (eq. 34)
    per_half = pd.DataFrame(
        dict(
            estimator="noise_only",
            flux_limit_jy=1.0,
            half_sky=[0, 1, 2, 3],
            k3=[k3, k3, k3, k3],
            k4=[k4, -k4, 1.5 * c_one, 0.9 * k4],
            k3_ps=k3,
            k4_ps=k4,
        )
    )
    table, rows = powerlaw_half_skies(per_half, Channel("70GHz", 70.0, 14.0), ap)
    t = table.iloc[0]
    assert t.n_defined == 2 and t.n_excluded == 2
    assert t.excluded_half_skies == "1:k4<=0 2:c>=1"
    assert list(rows.excluded) == ["", "k4<=0", "c>=1", ""]


def test_recovery_judged_against_the_error_of_the_mean_fails_a_10_percent_bias():
    """The known-answer check judges a mean over n half skies against rms / sqrt(n).  With the
    configured half skies (50) scattering as the paper's Table 5 at 100 GHz and 1 Jy (alpha rms
    0.19), that error is 0.027: an unbiased set passes (offset 0), and a set biased by +10 % in
    alpha (0.23, 8.6 errors) fails under the configured tolerance (4 errors); so does one of the
    old ten half skies only beyond 3.8 errors, under that tolerance not (shown).  The scatter is
    exactly the paper's (standardised draws), so the outcome does not hang on a random draw."""
    from psng.analysis.recovery import judge_recovery

    paper = pd.read_csv(Path(__file__).parents[1] / "data/paper/table5_powerlaw_fit.csv", comment="#")
    rms = float(paper[(paper.channel_ghz == 100) & (paper.flux_limit_jy == 1.0)].alpha_rms.iloc[0])
    check = load_config(Path(__file__).parents[1] / "config/config.yaml")["powerlaw_check"]
    tolerance = check["tolerance_errors"]

    def judged(bias, n):
        z = np.random.default_rng(5).standard_normal(n)
        values = 2.3 * (1 + bias) + rms * (z - z.mean()) / z.std(ddof=1)
        per_half = pd.DataFrame(dict(estimator="gaussian_total", flux_limit_jy=1.0, half_sky=range(n), alpha=values, alpha_ps=2.3))
        out = judge_recovery(per_half, {1.0: {"alpha": 2.3}}, tolerance)
        return out[out.source == "mhwf"].iloc[0]

    n = check["half_skies"]
    fair, biased = judged(0.0, n), judged(0.10, n)
    assert fair.recovered and fair.offset_in_errors == pytest.approx(0.0, abs=1e-9)
    assert fair.error_of_mean == pytest.approx(rms / np.sqrt(n))
    assert not biased.recovered and biased.offset_in_errors == pytest.approx(0.23 / (rms / np.sqrt(n)))
    assert judged(0.10, 10).recovered  # ten half skies: 3.8 errors, inside 4


@pytest.fixture(scope="module")
def small_null(setup100, patch, cl):
    """A gaussian (CMB + noise) set of 40 + 20 patches at 100 GHz: C and D for the fit."""
    tables = [simulate(setup100, patch, "gaussian", "gaussian", range(n), zone=z, seed=21) for z, n in (("high", 40), ("low", 20))]
    return pd.concat(tables, ignore_index=True)


def test_fit_is_unbiased_on_source_only_maps(setup100, patch, cl, small_null):
    """With no CMB, noise or foregrounds in the fitted maps (the source rows of the fit set
    filtered as the total would be), the GLS estimate of each patch equals its pixel K3, K4
    up to the pixelisation of eq. 14 (the design's <= 1.5 % residual): the half-sky mean of
    the estimate over the half-sky mean of K_ps is 1 within 3 %."""
    from psng.analysis.cumulant_fit import estimate_patches

    channel, sky = setup100
    inputs = fit_inputs(small_null, sky.scales, channel, patch.pixel_rad)
    zero = {k: 0 * v for k, v in inputs.offset.items()}
    zero_cov = {k: 0 * v for k, v in inputs.offset_covariance.items()}
    inputs = type(inputs)(inputs.columns, zero, inputs.covariance, inputs.design, inputs.n_null, zero_cov)
    parts = [simulate(setup100, patch, "fit", "1000mJy", range(n), zone=z, seed=22, half_sky_size=n) for z, n in (("high", 12), ("low", 6))]
    rows = pd.concat(parts, ignore_index=True)
    src = rows[rows.component == "sources"].copy()
    src["component"] = "total"  # fit the source maps alone
    est = estimate_patches(pd.concat([src, rows[rows.component == "sources"]]), inputs)
    for m in ("k3", "k4"):
        assert est[m].mean() / est[f"{m}_ps"].mean() == pytest.approx(1.0, abs=0.03)


def test_known_power_law_is_recovered(setup100, patch, cl, small_null):
    """Reduced scale: sources from dn/dS = 20 S^-2.3 at 100 GHz, 4 half skies of 12 + 6
    patches at 1 Jy, with CMB and noise.  K3, K4 from the MHWF fit (both estimators) and from
    the source-only maps, and alpha and A from eqs 32-34, must lie within 2 errors of the mean
    over the 4 half skies (rms / 2) of the truth: the check's default tolerance, a 95 % band
    for an unbiased estimate."""
    from psng.analysis.recovery import powerlaw_recovery

    channel, sky = setup100
    inputs = fit_inputs(small_null, sky.scales, channel, patch.pixel_rad)
    result = powerlaw_recovery(
        amplitude=20.0, alpha=2.3, flux_limits_jy=[1.0], half_skies=4, patches_per_zone={"high": 12, "low": 6}, fit_inputs=inputs,
        channel=channel, patch=patch, sky=sky, seed=23, s_min_jy=1e-3, s_max_jy=10.0, tolerance=2.0,
    )  # fmt: skip
    assert set(result.quantity) == {"k3", "k4", "alpha", "a"}
    print(result[["estimator", "quantity", "source", "bias_pct", "offset_in_errors"]].to_string())
    bad = result[~result.recovered]
    assert bad.empty, bad.to_string()
    assert set(result.estimator) == {"gaussian_total", "noise_only"}
    truth = result[result.estimator == "gaussian_total"].set_index(["quantity", "source"]).truth
    assert truth["alpha", "mhwf"] == 2.3 and truth["a", "mhwf"] == 20.0
    json.dumps(result.to_dict())  # plain types: writable as the check's CSV


@pytest.mark.parametrize("geometry", ["flat", "sphere"])
def test_the_one_gls_recovers_a_known_k_through_each_geometrys_design(geometry):
    """Eqs 24-25 through the design each geometry gives the one engine (gls_fit): the flat patches'
    eq. 14 (fit_design: mhw_cumulant_factor at R_opt - 1', R_opt, R_opt + 1' of MHW1-3, 70 GHz,
    3' pixels) and the sphere's (design_matrix: A_p^(m-1) int K^m dOmega of the l-space kernel,
    nside-256 window).  Values c = g K + noise of a known covariance C, 4000 draws: the mean
    estimate is within 4 errors of the mean (psng.analysis.verify.within; at 4, a correct engine
    fails one time in 16000), its scatter the GLS error within 5 % (4000 draws: 1.1 % sd), and the
    mean chi^2 p - 1 within 5 %.  The same draws fitted with the design 20 % high fail the judge
    (K 1/1.2 low: thousands of errors of the mean)."""
    from psng.analysis.verify import within

    channel, pixel_arcmin = Channel("70GHz", 70.0, 14.0), 3.0
    r_opt = {"mhw1": 6.0, "mhw2": 9.0, "mhw3": 11.0}
    columns = [(f, o) for f in MHW_FILTERS for o in (-1.0, 0.0, 1.0)]
    if geometry == "flat":
        scales = {f: {"scale_arcmin": r, "fit_scales_arcmin": [r - 1, r, r + 1]} for f, r in r_opt.items()}
        design = fit_design(3, scales, channel, float(arcmin_to_rad(pixel_arcmin)), columns)
    else:
        from psng.labels import mhw_order
        from psng.sphere.filters import SphereKernel, map_window
        from psng.sphere.tables import design_matrix
        from psng.sphere.windows import pixel_window

        window = map_window(channel.fwhm_arcmin, 767, pixel_window(256, n_sample=2048))
        cols = pd.DataFrame({"filter": [f for f, _ in columns], "scale_arcmin": [r_opt[f] + o for f, o in columns]})
        kernels = {(f, r): SphereKernel.mhw(mhw_order(f), r, window) for f, r in zip(cols["filter"], cols["scale_arcmin"], strict=True)}
        design = design_matrix(cols, kernels, pixel_arcmin)["d3"].to_numpy()
    rng = np.random.default_rng(3)
    p, k_true = design.size, 7e-14
    scale = np.abs(design) * k_true
    a = rng.standard_normal((p, p))
    cov = np.outer(scale, scale) * (0.3 * (a @ a.T) / p + 0.2 * np.eye(p))
    values = k_true * design + rng.multivariate_normal(np.zeros(p), cov, size=4000)
    fit = gls_fit(values, design, cov)
    error_of_mean = fit.estimate.std(ddof=1) / np.sqrt(fit.estimate.size)
    assert within(fit.estimate.mean(), k_true, error_of_mean, 4.0), (fit.estimate.mean(), k_true, error_of_mean)
    assert fit.estimate.std(ddof=1) == pytest.approx(fit.error, rel=0.05)
    assert fit.chi2.mean() == pytest.approx(p - 1, rel=0.05)
    wrong = gls_fit(values, 1.2 * design, cov)
    assert not within(wrong.estimate.mean(), k_true, wrong.estimate.std(ddof=1) / np.sqrt(wrong.estimate.size), 4.0)
