"""The Galactic-foreground model (psng.sky.foregrounds): unit conversions, spectra, regions, the
log-normal transform, and how the pool enters the simulated patches."""

import numpy as np
import pandas as pd
import pytest

from psng.flatsky import FlatPatch
from psng.sky.foregrounds import (
    ForegroundComponent,
    ForegroundPool,
    high_latitude_regions,
    latitude_power_factor,
    lognormal_fluctuation,
    lognormal_moments,
    region_maps,
    rj_to_thermodynamic,
)
from psng.units import C_LIGHT, H_PLANCK, K_BOLTZMANN, T_CMB_K

DUST = dict(
    frequency_ghz=100.0,
    alpha=2.9,
    amplitude={"units": "K_CMB", "f_sky": 0.66, "d_ell_uk2": 7.0, "ell_pivot": 200},
    sed={"kind": "modified_blackbody", "beta": 1.9, "t_dust_k": 18.0},
    contrast=0.5,
    latitude_exponent=1.0,
)


def test_rj_to_thermodynamic_is_the_planck_derivative():
    """dT_CMB/dT_RJ = (2 k nu^2 / c^2) / (dB_nu/dT at T_CMB): checked against a centred finite
    difference of the Planck function (relative step 1e-5: error ~1e-10)."""
    for nu_ghz in (30.0, 70.0, 100.0, 353.0):
        nu = nu_ghz * 1e9

        def planck(t, nu=nu):
            return 2 * H_PLANCK * nu**3 / C_LIGHT**2 / np.expm1(H_PLANCK * nu / (K_BOLTZMANN * t))

        dt = 1e-5 * T_CMB_K
        db_dt = (planck(T_CMB_K + dt) - planck(T_CMB_K - dt)) / (2 * dt)
        expected = (2 * K_BOLTZMANN * nu**2 / C_LIGHT**2) / db_dt
        assert rj_to_thermodynamic(nu_ghz) == pytest.approx(expected, rel=1e-8)


def test_amplitudes_reproduce_their_definitions():
    """D_l at the pivot is the configured D (exact); an rms-in-a-beam amplitude gives back its
    rms through sigma^2 = sum (2l+1)/(4 pi) C_l B_l^2 (same sum: exact to rounding)."""
    dust = ForegroundComponent.from_config("dust", DUST)
    assert dust.cl_uk2(200.0) * 200 * 201 / (2 * np.pi) == pytest.approx(7.0, rel=1e-12)
    assert dust.cl_uk2(0.0) == 0.0
    ff = ForegroundComponent.from_config(
        "freefree",
        dict(
            frequency_ghz=53.0,
            alpha=3.0,
            amplitude={"units": "K_RJ", "f_sky": 0.5, "rms_uk": 5.3, "fwhm_deg": 7.0, "ell_min": 2},
            sed={"kind": "power_law", "beta": -2.15},
            contrast=0.5,
            latitude_exponent=1.0,
        ),
    )
    ell = np.arange(2, 20001, dtype=float)
    sigma_b = np.radians(7.0) / np.sqrt(8 * np.log(2))
    var = np.sum((2 * ell + 1) / (4 * np.pi) * ff.cl_uk2(ell) * np.exp(-ell * (ell + 1) * sigma_b**2))
    assert np.sqrt(var) == pytest.approx(5.3, rel=1e-10)


def test_sed_scaling():
    """The SED is 1 at its reference frequency; the modified black body tends to the power law
    nu^(beta) in antenna temperature in the Rayleigh-Jeans limit (T_d = 1e6 K: h nu / k T ~ 5e-6,
    so agreement to 1e-5); a K_CMB amplitude is unchanged at its own frequency."""
    dust = ForegroundComponent.from_config("dust", DUST)
    assert dust.antenna_ratio(100.0) == pytest.approx(1.0, rel=1e-14)
    assert dust.thermodynamic_ratio(100.0) == pytest.approx(1.0, rel=1e-14)
    hot = ForegroundComponent.from_config("hot", {**DUST, "sed": {"kind": "modified_blackbody", "beta": 1.9, "t_dust_k": 1e6}})
    assert hot.antenna_ratio(70.0) == pytest.approx((70 / 100) ** 1.9, rel=1e-5)
    # thermal dust falls from 100 to 70 GHz, and more in thermodynamic units
    assert dust.thermodynamic_ratio(70.0) < dust.antenna_ratio(70.0) < 1


def test_regions_are_area_weighted_and_normalised():
    """12 regions above 30 deg, weights = area share (sum 1; the 30-40 deg band has
    (sin 40 - sin 30) / (2 (1 - sin 30)) of the area); with f_sky = 0.5 (|b| > 30 deg) the
    weighted mean of the power factors is exactly 1 (the amplitude is the mean over that sky)."""
    regions = high_latitude_regions(30.0, 10.0)
    assert len(regions) == 12
    w = np.array([r.weight for r in regions])
    assert w.sum() == pytest.approx(1.0, rel=1e-14)
    s = np.sin(np.radians([30.0, 40.0]))
    assert regions[0].weight == pytest.approx((s[1] - s[0]) / (2 * (1 - s[0])), rel=1e-12)
    for p in (0.5, 1.0, 1.5):
        mean = sum(r.weight * latitude_power_factor(r, 0.5, p) for r in regions)
        assert mean == pytest.approx(1.0, rel=1e-12)
    # power falls towards the pole (csc^2 |b|)
    factors = [latitude_power_factor(r, 0.66, 1.0) for r in regions[:6]]
    assert all(a > b for a, b in zip(factors, factors[1:], strict=False))
    with pytest.raises(ValueError, match="f_sky"):
        latitude_power_factor(regions[0], 1.0, 1.0)


def test_lognormal_moments():
    """The transform has zero mean, unit variance, and the log-normal skewness c^3 + 3c and
    excess kurtosis of relative rms c = 0.5 (1.625 and 5.04).  n = 4e6 iid draws: the sample
    skewness and kurtosis of a log-normal this wide have standard errors ~0.005 and ~0.06, so
    tolerances of 3% and 10%."""
    g = np.random.default_rng(3).standard_normal(4_000_000)
    x = lognormal_fluctuation(g, 0.5)
    skew, kurt = lognormal_moments(0.5)
    assert skew == pytest.approx(1.625)
    assert abs(x.mean()) < 3e-3 and x.var() == pytest.approx(1.0, rel=1e-2)
    z = (x - x.mean()) / x.std()
    assert (z**3).mean() == pytest.approx(skew, rel=0.03)
    assert (z**4).mean() - 3 == pytest.approx(kurt, rel=0.10)
    assert np.array_equal(lognormal_fluctuation(g[:10], 0.0), g[:10])


def test_region_maps_are_one_sky_seen_at_two_frequencies():
    """The fields are shared by the channels: with one component the 70 GHz maps are the
    100 GHz maps times the SED ratio (to rounding); different regions are different maps."""
    patch = FlatPatch(64, 3.0)
    dust = ForegroundComponent.from_config("dust", DUST)
    regions = high_latitude_regions(30.0, 30.0)
    m100 = region_maps([dust], regions, 100.0, patch, seed=5, realisations=1, box_factor=1)
    m70 = region_maps([dust], regions, 70.0, patch, seed=5, realisations=1, box_factor=1)
    np.testing.assert_allclose(m70, m100 * dust.thermodynamic_ratio(70.0), rtol=1e-12, atol=0)
    assert not np.allclose(m100[0] / m100[0].std(), m100[1] / m100[1].std())
    # skewed to positive values, as emission is
    assert all(((m - m.mean()) ** 3).mean() > 0 for m in m100)


def test_pool_draws_follow_the_weights():
    """Draws from a pool with weights (0.7, 0.2, 0.1): 20000 draws, frequencies within 4 sigma
    of the binomial expectation; bad weights are refused."""
    pool = ForegroundPool(np.zeros((3, 4, 4)), np.array([0.7, 0.2, 0.1]))
    rng = np.random.default_rng(11)
    draws = np.array([pool.draw(rng) for _ in range(20000)])
    for k, p in enumerate(pool.weights):
        assert abs(np.mean(draws == k) - p) < 4 * np.sqrt(p * (1 - p) / draws.size)
    with pytest.raises(ValueError, match="sum to 1"):
        ForegroundPool(np.zeros((2, 4, 4)), np.array([0.7, 0.7]))


# --- the paper_table2 calibration (psng.sky.foreground_calibration) -------------------------------

LITERATURE = {  # the components of config/config.yaml, model literature
    "synchrotron": dict(
        frequency_ghz=23.0,
        alpha=2.9,
        amplitude={"units": "K_RJ", "f_sky": 0.5, "rms_uk": 20.0, "fwhm_deg": 1.0, "ell_min": 2},
        sed={"kind": "power_law", "beta": -3.0},
        contrast=0.3,
        latitude_exponent=1.0,
    ),
    "freefree": dict(
        frequency_ghz=53.0,
        alpha=3.0,
        amplitude={"units": "K_RJ", "f_sky": 0.5, "rms_uk": 5.3, "fwhm_deg": 7.0, "ell_min": 2},
        sed={"kind": "power_law", "beta": -2.15},
        contrast=0.5,
        latitude_exponent=1.0,
    ),
    "dust": DUST,
}


def _small_sky(seed=3):
    """The literature components on 12 regions of a 64 x 3' patch, and a 14' beam."""
    from psng.filters.wavelets import beam_sigma_arcmin, beam_transfer
    from psng.sky.foregrounds import RegionFields

    patch = FlatPatch(64, 3.0)
    comps = [ForegroundComponent.from_config(n, s) for n, s in LITERATURE.items()]
    fields = RegionFields.draw(comps, high_latitude_regions(30.0, 10.0), patch, seed, 1, 1)
    beam = beam_transfer(patch.ell, np.radians(beam_sigma_arcmin(14.0) / 60))
    return patch, comps, fields, beam


def test_literature_model_is_unchanged():
    """The literature model (each component its own contrast, amplitude factor 1) gives the
    maps of the original algorithm bit for bit: per (component, region) a field from its own
    stream, scaled to the region's rms, log-normal transformed, summed in component order
    (reference implementation below, the code before the calibration was added)."""
    from psng.flatsky import inverse
    from psng.seeds import stream

    patch, comps, fields, _ = _small_sky()
    regions = high_latitude_regions(30.0, 10.0)
    expected = np.zeros((len(regions), patch.npix, patch.npix))
    for comp in comps:
        cl = comp.cl_uk2(patch.ell)
        sigma_full = np.sqrt(patch.variance_of(cl))
        to_map = comp.thermodynamic_ratio(70.0) * 1e-6 / T_CMB_K
        for r, region in enumerate(regions):
            sigma = sigma_full * np.sqrt(latitude_power_factor(region, comp.f_sky, comp.latitude_exponent))
            g = inverse(
                patch.gaussian_field_spectrum(stream(3, "foregrounds", "sky", comp.name, region.name, 0), np.sqrt(cl) / sigma_full),
                patch.npix,
            )
            expected[r] += to_map * sigma * lognormal_fluctuation(g, comp.contrast)
    assert np.array_equal(fields.maps(70.0), expected)
    assert np.array_equal(region_maps(comps, regions, 70.0, patch, 3, 1, 1), expected)
    assert np.array_equal(fields.maps(70.0, amplitude_factor=1.0), expected)


def test_calibration_recovers_a_known_contrast_and_amplitude():
    """Known answer: the targets are the pool expectation (K3, K4 after the beam) of the same
    fields with contrast 1.0 and amplitude factor 1.7.  K3 ∝ a^3 and K4 ∝ a^4, so
    |K3| / K4^(3/4) fixes the contrast (one root: the ratio falls with the contrast) and K4 then
    the amplitude.  Brent's method to 1e-13 in ln c: the recovered values and the pool's K3, K4
    agree with the truth to 1e-8 (rounding of the cumulant sums, ~1e-12, propagated)."""
    from psng.sky.foreground_calibration import calibrate, pool_cumulants

    _, _, fields, beam = _small_sky()
    _, (_, k3, k4) = pool_cumulants(fields.maps(70.0, contrast=1.0, amplitude_factor=1.7), fields.weights, beam)
    assert k3 > 0 and k4 > 0
    cal = calibrate(fields, 70.0, beam, k3, k4, (0.05, 10.0), k3_tolerance=1.0)
    assert cal.exact and len(cal.roots) == 1
    assert cal.contrast == pytest.approx(1.0, rel=1e-8)
    assert cal.amplitude_factor == pytest.approx(1.7, rel=1e-8)
    assert cal.k3 == pytest.approx(k3, rel=1e-8) and cal.k4 == pytest.approx(k4, rel=1e-8)
    assert cal.k3_sign == "matches the paper"


def test_calibration_matches_abs_k3_and_reports_the_sign():
    """A negative target K3 (the paper's sign): the log-normal pool stays positively skewed,
    |K3| and K4 are matched (to 1e-8, as above) and the sign mismatch is reported."""
    from psng.sky.foreground_calibration import calibrate, pool_cumulants

    _, _, fields, beam = _small_sky()
    _, (_, k3, k4) = pool_cumulants(fields.maps(100.0, contrast=2.0, amplitude_factor=0.6), fields.weights, beam)
    cal = calibrate(fields, 100.0, beam, -k3, k4, (0.05, 10.0), k3_tolerance=1.0)
    assert cal.k3 == pytest.approx(k3, rel=1e-8) and cal.k4 == pytest.approx(k4, rel=1e-8)
    assert cal.k3 > 0 and "sign not" in cal.k3_sign


def test_calibration_refuses_unreachable_targets():
    """A log-normal has K4 > 0 and K3 != 0: K4 <= 0 or K3 = 0 are refused; so is a ratio
    |K3| / K4^(3/4) far outside what contrasts in the bounds give (1e-3: |K3| would be a
    factor >100 off), with a message naming the value."""
    from psng.sky.foreground_calibration import calibrate

    _, _, fields, beam = _small_sky()
    with pytest.raises(ValueError, match=r"K4 = -1e-21"):
        calibrate(fields, 70.0, beam, -4.5e-17, -1e-21, (0.05, 10.0), k3_tolerance=1.5)
    with pytest.raises(ValueError, match=r"K4 = 0"):
        calibrate(fields, 70.0, beam, -4.5e-17, 0.0, (0.05, 10.0), k3_tolerance=1.5)
    with pytest.raises(ValueError, match=r"K3 = 0"):
        calibrate(fields, 70.0, beam, 0.0, 1e-21, (0.05, 10.0), k3_tolerance=1.5)
    with pytest.raises(ValueError, match=r"K3\|/K4\^\(3/4\) = 0\.001 .* not reached"):
        calibrate(fields, 70.0, beam, 1e-3 * (1e-21) ** 0.75, 1e-21, (0.05, 10.0), k3_tolerance=1.5)


def test_calibration_closest_contrast_within_tolerance():
    """Bounds [0.05, 1] exclude the truth (contrast 2): no root; the closest contrast is the
    upper bound, K4 is still fitted (to 1e-8) and |K3| is off by the factor the bound leaves,
    accepted under a tolerance of 2 and refused under 1 (exact only)."""
    from psng.sky.foreground_calibration import calibrate, pool_cumulants

    _, _, fields, beam = _small_sky()
    _, (_, k3, k4) = pool_cumulants(fields.maps(70.0, contrast=2.0), fields.weights, beam)
    _, (_, k3_1, k4_1) = pool_cumulants(fields.maps(70.0, contrast=1.0), fields.weights, beam)
    factor = (k3_1 / k4_1**0.75) / (k3 / k4**0.75)
    assert 1 < factor < 2
    cal = calibrate(fields, 70.0, beam, k3, k4, (0.05, 1.0), k3_tolerance=2.0)
    assert not cal.exact and cal.contrast == pytest.approx(1.0, rel=1e-6)
    assert cal.k4 == pytest.approx(k4, rel=1e-8)
    assert cal.k3 / k3 == pytest.approx(factor, rel=1e-5)
    with pytest.raises(ValueError, match="beyond the tolerance 1"):
        calibrate(fields, 70.0, beam, k3, k4, (0.05, 1.0), k3_tolerance=1.0)


def test_table2_target_rows():
    """The targets are the paper's Table 2 galactic_foregrounds means (K3 < 0, K4 > 0)."""
    from psng.sky.foreground_calibration import read_table2_target

    from .conftest import REPO

    path = REPO / "data" / "paper" / "table2_component_cumulants.csv"
    assert read_table2_target(path, 70.0) == (-4.5e-17, 1.5e-21)
    assert read_table2_target(path, 100.0) == (-4.0e-17, 1.4e-21)
    with pytest.raises(ValueError, match="143 GHz"):
        read_table2_target(path, 143.0)


def test_component_reads_every_key_it_needs():
    """The schema fills the optional keys (latitude_exponent, ell_min) when the configuration
    is validated; a block without a key the component reads is refused with its name, never
    given a default here."""
    with pytest.raises(KeyError, match="latitude_exponent"):
        ForegroundComponent.from_config("dust", {k: v for k, v in DUST.items() if k != "latitude_exponent"})
    no_units = {**DUST, "amplitude": {k: v for k, v in DUST["amplitude"].items() if k != "units"}}
    with pytest.raises(ValueError, match="amplitude needs units"):
        ForegroundComponent.from_config("dust", no_units)
    with pytest.raises(ValueError, match="ell_min"):
        ForegroundComponent.from_config("ff", {**DUST, "amplitude": {"units": "K_RJ", "f_sky": 0.5, "rms_uk": 5.3, "fwhm_deg": 7.0}})
    with pytest.raises(ValueError, match="sed needs kind"):
        ForegroundComponent.from_config("dust", {**DUST, "sed": {"beta": 1.9}})


def test_pool_check_against_the_pool_the_patches_and_table2():
    """The foreground check (rule foreground_check): with a transfer of 1 (no beam) the pool
    expectation is the probability-weighted mean of each region map's K3, K4 (psng.filters.statistics
    cumulants, weights 0.25 and 0.75), the region range their min and max, the rms the square
    root of the weighted K2 in uK, and the ratio to the paper that expectation over the paper's
    Table 2 foreground mean at 70 GHz (-4.5e-17, 1.5e-21).  The patches' half-sky means of
    K3 = 1, 3 (half sky 0) and 5 (half sky 1) are 2 and 5: mean 3.5, rms 3/sqrt(2).  All exact
    to rounding (1e-12).  At 143 GHz, where the paper has no row, the paper's columns are NaN."""
    from psng.filters.statistics import cumulants
    from psng.sky.foreground_calibration import pool_check

    from .conftest import REPO

    rng = np.random.default_rng(8)
    maps = np.exp(rng.standard_normal((2, 16, 16)))  # skewed, K4 > 0
    weights = np.array([0.25, 0.75])
    patch = FlatPatch(16, 3.0)
    sims = pd.DataFrame(dict(half_sky=[0, 0, 1], k3=[1.0, 3.0, 5.0], k4=[1.0, 1.0, 1.0]))
    paper = pd.read_csv(REPO / "data" / "paper" / "table2_component_cumulants.csv", comment="#")
    table = pool_check(ForegroundPool(maps, weights), np.ones(patch.ell.shape), sims, paper, 70.0).set_index("statistic")
    per_map = cumulants(maps)
    for j, stat, paper_mean in ((1, "k3", -4.5e-17), (2, "k4", 1.5e-21)):
        r = table.loc[stat]
        assert r.pool_expectation == pytest.approx(weights @ per_map[:, j], rel=1e-12)
        assert (r.pool_region_min, r.pool_region_max) == pytest.approx((per_map[:, j].min(), per_map[:, j].max()), rel=1e-12)
        assert r.paper_mean == paper_mean
        assert r.ratio_to_paper == pytest.approx(r.pool_expectation / paper_mean, rel=1e-12)
        assert r.pool_rms_uk == pytest.approx(np.sqrt(weights @ per_map[:, 0]) * T_CMB_K * 1e6, rel=1e-12)
    assert table.loc["k3", "sim_half_sky_mean"] == pytest.approx(3.5, rel=1e-12)
    assert table.loc["k3", "sim_half_sky_rms"] == pytest.approx(3 / np.sqrt(2), rel=1e-12)
    assert (table.n_half_skies == 2).all()
    # a frequency the paper did not simulate: no paper value (NaN), the pool's columns as ever
    other = pool_check(ForegroundPool(maps, weights), np.ones(patch.ell.shape), sims, paper, 143.0)
    assert other.paper_mean.isna().all() and other.ratio_to_paper.isna().all()
    assert np.allclose(other.pool_expectation, table.pool_expectation.to_numpy(), rtol=1e-12, atol=0)


def test_a_channels_pool_under_each_model(tmp_path):
    """psng.config.models.region_fields_of (rules foreground_calibration, foreground_pool) is
    RegionFields.draw of the foregrounds slice; psng.sky.foreground_calibration.model_pool gives
    the literature maps as configured, and for paper_table2 the maps of the calibration file's
    contrast and amplitude factor: bit for bit, with the fields' weights and names.
    foreground_check puts each channel's pool_check under its model and name."""
    import json

    from psng.config.models import region_fields_of
    from psng.sky.foreground_calibration import foreground_check, model_pool, pool_check
    from psng.sky.foregrounds import RegionFields
    from psng.sky.instrument import Channel

    from .conftest import REPO

    patch, comps, fields, _ = _small_sky()
    sky = {"components": LITERATURE, "regions": {"b_min_deg": 30.0, "band_deg": 10.0, "box_factor": 1}, "realisations_per_region": 1}
    drawn = region_fields_of(sky, patch, 3)
    assert isinstance(drawn, RegionFields) and all((a == b).all() for a, b in zip(drawn.maps(70.0), fields.maps(70.0), strict=True))
    literature = model_pool(drawn, 70.0, "literature")
    assert (literature.maps == fields.maps(70.0)).all() and (literature.weights == fields.weights).all()
    (tmp_path / "cal.json").write_text(json.dumps({"contrast": 0.8, "amplitude_factor": 1.5}))
    calibrated = model_pool(drawn, 70.0, "paper_table2", [tmp_path / "cal.json"])
    assert (calibrated.maps == fields.maps(70.0, contrast=0.8, amplitude_factor=1.5)).all()
    assert list(calibrated.names) == list(fields.names)
    literature.save(tmp_path / "pool.npz", {"channel": "70GHz"})
    sims = pd.DataFrame(dict(channel="70GHz", half_sky=[0, 1], k3=[1.0, 3.0], k4=[1.0, 1.0]))
    paper = pd.read_csv(REPO / "data" / "paper" / "table2_component_cumulants.csv", comment="#")
    beam = {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0}
    table = foreground_check(["70GHz"], {"70GHz": beam}, {"70GHz": "literature"}, [tmp_path / "pool.npz"], sims, paper, patch)
    assert list(table.columns[:2]) == ["model", "channel"] and set(table.model) == {"literature"}
    alone = pool_check(literature, Channel.from_config("70GHz", beam).beam_transfer(patch), sims, paper, 70.0)
    assert np.allclose(table.pool_expectation, alone.pool_expectation, rtol=1e-12, atol=0)  # K3, K4 of Delta T / T: ~1e-19
