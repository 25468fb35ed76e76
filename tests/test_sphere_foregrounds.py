"""The Galactic foregrounds on the sphere (psng.sphere.foregrounds) against the flat model
(psng.sky.foregrounds): the latitude law against the flat band factor, the fields' rms against
the flat box's, the band variance, the per-pixel log-normal moments and the cumulants after a
beam against the flat regions' expectation, the calibration read as the flat pool reads it, and
the seeds.  Each statistical check states its error (of the mean over independent skies or
patches) and is shown to fail on a deliberately wrong input."""

import json

import healpy as hp
import numpy as np
import pytest
from scipy import integrate

from psng.config.models import foreground_model_of
from psng.flatsky import FlatPatch, forward, inverse
from psng.sky.foreground_calibration import model_calibration, model_pool
from psng.sky.foregrounds import (
    ForegroundComponent,
    RegionFields,
    high_latitude_regions,
    latitude_power,
    latitude_power_factor,
    lognormal_fluctuation,
    lognormal_moments,
)
from psng.sphere.filters import analysis, synthesis
from psng.sphere.foregrounds import (
    SPHERE_ZONE,
    FullSkyFields,
    field_cl,
    field_rms_uk,
    flat_matched_ell_min,
    foreground_alm,
    foreground_fields,
    foreground_map,
    pixel_latitude_power,
)
from psng.sphere.healpix import gaussian_alm
from psng.sphere.windows import beam_window
from psng.units import T_CMB_K

from .test_foregrounds import DUST

#: The fast Monte Carlo of the statistical checks: nside 64 (55' pixels, lmax 191), the paper's
#: three components with the flat box's rms (ell_min from flat_matched_ell_min: 20), 70 GHz, a
#: paper_table2-like calibration (one contrast for every component, an amplitude factor).
NSIDE, LMAX, SKIES, SEED = 64, 191, 160, 7
CALIBRATION = {"model": "paper_table2", "channel": "70GHz", "frequency_ghz": 70.0, "contrast": 0.5, "amplitude_factor": 1.3}
B_MIN = 30.0
#: Gaussian beam of the cumulants after the beam: 2.2 pixels at nside 64 (a flat box's lattice of
#: 12.8 deg differs from the sphere's continuum of multipoles at l ~ 30, where a 4 deg beam acts).
FWHM_ARCMIN = 120.0
#: Flat patches of the same side (12.8 deg) and nearly the sphere's pixel (54.9' vs 55.0').
FLAT_PATCH = FlatPatch(14, 12.8 * 60 / 14)
#: Half-width of the acceptance, in errors of the mean: 6e-5 false failures per Gaussian statistic.
Z_MAX = 4.0


def to_map(component, frequency_ghz, amplitude_factor, sigma_uk):
    """(dT_CMB / dT_c) a sigma: a field's rms at the channel (Delta T / T), as RegionFields.maps."""
    return component.thermodynamic_ratio(frequency_ghz) * 1e-6 / T_CMB_K * amplitude_factor * sigma_uk


def expected_rms(fields, frequency_ghz, calibration, b_min_deg=B_MIN):
    """Per pixel, each component's expected rms s_c(p) = (dT_CMB / dT_c) a sigma_c sqrt(P_c(b)) (Delta T / T): shape (n_c, npix)."""
    a = calibration["amplitude_factor"]
    return np.array(
        [
            to_map(c, frequency_ghz, a, s) * np.sqrt(pixel_latitude_power(fields.nside, c.f_sky, c.latitude_exponent, b_min_deg))
            for c, s in zip(fields.components, fields.sigma_uk, strict=True)
        ]
    )


def band_mean(f_sky, exponent, b_low_deg, b_high_deg):
    """The mean of latitude_power over |b| in [b_low, b_high] with the sphere's measure cos b db (quadrature)."""
    total, _ = integrate.quad(
        lambda b: latitude_power(b, f_sky, exponent) * np.cos(np.radians(b)), b_low_deg, b_high_deg, epsabs=0, epsrel=1e-12
    )
    return total / np.degrees(np.sin(np.radians(b_high_deg)) - np.sin(np.radians(b_low_deg)))


def abs_latitude(nside):
    return np.abs(hp.pix2ang(nside, np.arange(12 * nside * nside), lonlat=True)[1])


def z_scores(mean, err, expected):
    return (np.asarray(mean) - np.asarray(expected)) / np.asarray(err)


def jackknife(raw: np.ndarray):
    """K2, K3, K4 = m2, m3, m4 - 3 m2^2 of the mean raw moments (rows: independent samples), and
    their delete-one jackknife errors."""

    def cumulants_of(m):
        return np.array([m[0], m[1], m[2] - 3 * m[0] ** 2])

    n, total = len(raw), raw.sum(axis=0)
    full = cumulants_of(total / n)
    reps = np.array([cumulants_of((total - row) / (n - 1)) for row in raw])
    return full, np.sqrt((n - 1) / n * ((reps - reps.mean(axis=0)) ** 2).sum(axis=0))


@pytest.fixture(scope="module")
def components(paper_config):
    return foreground_model_of(paper_config["foregrounds"])[0]


@pytest.fixture(scope="module")
def calibration_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("foregrounds") / "70GHz_calibration.json"  # as rule foreground_calibration writes it
    path.write_text(json.dumps(CALIBRATION))
    return path


@pytest.fixture(scope="module")
def monte_carlo(components, calibration_file):
    """SKIES independent foreground skies at 70 GHz, calibrated, and per sky: the raw moments
    mean(m^k), k = 2, 3, 4, of the map in each latitude class (the mask |b| < 30 and the six
    bands of 10 deg, both hemispheres), and the raw moments over |b| >= 30 of the map after the
    beam, standardised per pixel by its expected rms.  ~6 s."""
    calibration = model_calibration("paper_table2", [calibration_file])
    ell_min = flat_matched_ell_min(components, FLAT_PATCH, 1, LMAX)
    b = abs_latitude(NSIDE)
    edges = [0.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.01]
    classes = [(b >= lo) & (b < hi) for lo, hi in zip(edges[:-1], edges[1:], strict=True)]
    keep = b >= B_MIN
    beam = beam_window(FWHM_ARCMIN, LMAX)
    pixel, beamed = [], []
    for sky in range(SKIES):
        fields = foreground_fields(SEED, components, NSIDE, LMAX, ell_min=ell_min, sky=sky)
        m = foreground_map(fields, 70.0, B_MIN, calibration)
        pixel.append([[np.mean(m[c] ** k) for c in classes] for k in (2, 3, 4)])
        s = np.sqrt((expected_rms(fields, 70.0, calibration) ** 2).sum(axis=0))
        y = synthesis(foreground_alm(m, LMAX, iterations=1, window_l=beam), NSIDE, LMAX)[keep] / s[keep]
        beamed.append([np.mean(y**2), np.mean(y**3), np.mean(y**4)])
    rms = expected_rms(fields, 70.0, calibration)
    return dict(
        ell_min=ell_min,
        classes=classes,
        rms=rms,
        sigma_uk=fields.sigma_uk,
        pixel=np.array(pixel),
        beamed=np.array(beamed),
        calibration=calibration,
    )


def test_latitude_law_averages_to_the_flat_band_factor():
    """P(b) = csc^(2p)|b| / <csc^(2p)|b|>_(f_sky) (latitude_power) averaged over each band
    with the sphere's measure cos b db is the flat latitude_power_factor of its region, for
    p = 0.5 (the logarithmic case), 1 and 1.7 (quadrature to 1e-9 relative), its mean over the
    measured sky |b| > b_0 is 1, and the mean of the pixel map (pixel_latitude_power, nside 256)
    over the pixels whose centres lie in a band is the factor to the band edges' pixelisation
    (< 0.5 %: a band's rings end within half a ring, 0.12 deg, of its edges; 0.4 % measured at
    nside 64).  A latitude exponent off by 20 % moves the factors of the six bands by up to 6.6 %
    (p = 0.5) to 41 % (p = 1.7; 14 % for p = 1, f_sky = 0.5), far outside both tolerances (one band
    near the pivot where P is 1 moves by < 0.1 %: the check is over the bands).  Inside the mask |b| < b_min the pixel law is the
    frozen P(b_min), equal on both sides of the edge."""
    regions = high_latitude_regions(30.0, 10.0)
    for p in (0.5, 1.0, 1.7):
        for f_sky in (0.5, 0.66):
            means = [band_mean(f_sky, p, r.b_low_deg, r.b_high_deg) for r in regions[:6]]
            np.testing.assert_allclose(means, [latitude_power_factor(r, f_sky, p) for r in regions[:6]], rtol=1e-9, atol=0)
            wrong = np.array([latitude_power_factor(r, f_sky, 1.2 * p) for r in regions[:6]])
            assert np.max(np.abs(np.array(means) / wrong - 1)) > 0.06
            assert band_mean(f_sky, p, np.degrees(np.arcsin(1 - f_sky)), 90.0) == pytest.approx(1.0, rel=1e-9)
    nside, f_sky, p = 256, 0.5, 1.0
    power, b = pixel_latitude_power(nside, f_sky, p, B_MIN), abs_latitude(nside)
    pixel_means = np.array([power[(b >= r.b_low_deg) & (b < r.b_high_deg)].mean() for r in regions[:6]])
    np.testing.assert_allclose(pixel_means, [latitude_power_factor(r, f_sky, p) for r in regions[:6]], rtol=5e-3, atol=0)
    assert np.max(np.abs(pixel_means / [latitude_power_factor(r, f_sky, 1.2 * p) for r in regions[:6]] - 1)) > 0.1
    edge = latitude_power(B_MIN, f_sky, p)
    assert np.all(power[b < B_MIN] == edge)
    just_outside = power[(b >= B_MIN) & (b < B_MIN + 0.3)]
    assert just_outside.size and np.all(np.abs(just_outside / edge - 1) < 0.02)  # d ln P / db = 2 cot 30 deg: 2 % per 0.3 deg
    with pytest.raises(ValueError, match="b = 0"):
        pixel_latitude_power(nside, f_sky, p, 0.0)
    with pytest.raises(ValueError, match="f_sky"):
        latitude_power(45.0, 1.0, p)


def test_field_rms_is_the_flat_box_rms(components):
    """The sphere field's rms sigma_c^2 = sum_(l >= ell_min) (2l + 1) / (4 pi) C_l
    (field_rms_uk) with the ell_min of flat_matched_ell_min is the flat region maps' rms
    (RegionFields.draw's sigma_uk / sqrt(latitude_power_factor): (1/L^2) sum_k C(k) on the
    periodic box) for the paper's patch (256 x 3') at nside 1024's lmax 3071: ell_min = 20,
    about 0.71 x the box's fundamental 2 pi / L = 28.1.  A deterministic sum: the tolerance
    1.5 % in variance is the lattice's difference from the continuum (0.9 % for alpha = 2.9,
    1.4 % for 3.0).  The box's fundamental itself as ell_min gives 27 % less and l >= 2 (the
    whole sky's multipoles) 11 times more: both fail.  With a box twice the patch the matched
    ell_min about halves (11)."""
    patch, lmax = FlatPatch(256, 3.0), 3071
    ell_min = flat_matched_ell_min(components, patch, 1, lmax)
    assert ell_min == 20
    assert flat_matched_ell_min(components, patch, 2, lmax) in (10, 11)  # ~0.71 x 14.06
    region = high_latitude_regions(30.0, 10.0)[:1]
    flat = RegionFields.draw(components, region, patch, 1, 1, 1)
    for c, sigma_region in zip(components, flat.sigma_uk[:, 0], strict=True):
        box = sigma_region**2 / latitude_power_factor(region[0], c.f_sky, c.latitude_exponent)
        assert field_rms_uk(c, ell_min, lmax) ** 2 == pytest.approx(box, rel=0.015)
        assert abs(field_rms_uk(c, 28, lmax) ** 2 / box - 1) > 0.2
        assert field_rms_uk(c, 2, lmax) ** 2 / box > 10
    cl = field_cl(components[0], ell_min, lmax)
    assert cl[:ell_min].sum() == 0 and np.all(cl[ell_min:] == components[0].cl_uk2(np.arange(ell_min, lmax + 1)))
    with pytest.raises(ValueError, match="ell_min"):
        field_cl(components[0], 0, lmax)


def test_same_seed_same_sky_and_channels_share_the_fields(components):
    """The fields depend on the seed and sky index only: the same (seed, sky) gives bit-identical
    fields and maps; another sky or seed other fields.  Each component comes from its own named
    stream (seed, "foregrounds", "sky", component, SPHERE_ZONE, sky), so drawing it alone gives
    the same field, and the map of a channel is the sum of the single-component maps; every
    channel sees the same fields: a single component's 100 GHz map is its 70 GHz map times
    the ratio of its SEDs, pixel for pixel (to rounding, 1e-12).  A Generator instead of a seed is
    drawn from in order."""
    a = foreground_fields(3, components, 16, 47, ell_min=20)
    b = foreground_fields(3, components, 16, 47, ell_min=20)
    assert np.array_equal(a.gaussian, b.gaussian)
    assert np.array_equal(foreground_map(a, 70.0, B_MIN), foreground_map(b, 70.0, B_MIN))
    assert not np.any(foreground_fields(3, components, 16, 47, ell_min=20, sky=1).gaussian == a.gaussian)
    assert not np.any(foreground_fields(4, components, 16, 47, ell_min=20).gaussian == a.gaussian)
    alone = [foreground_fields(3, [c], 16, 47, ell_min=20) for c in components]
    for i, f in enumerate(alone):
        assert np.array_equal(f.gaussian[0], a.gaussian[i])
    for nu in (70.0, 100.0):
        total = sum(foreground_map(f, nu, B_MIN, CALIBRATION | {"frequency_ghz": nu}) for f in alone)
        np.testing.assert_allclose(foreground_map(a, nu, B_MIN, CALIBRATION | {"frequency_ghz": nu}), total, rtol=1e-12, atol=0)
    for c, f in zip(components, alone, strict=True):
        ratio = c.thermodynamic_ratio(100.0) / c.thermodynamic_ratio(70.0)
        np.testing.assert_allclose(foreground_map(f, 100.0, B_MIN), ratio * foreground_map(f, 70.0, B_MIN), rtol=1e-12, atol=0)
    from psng.seeds import stream

    rng = stream(3, "foregrounds", "sky", components[0].name, SPHERE_ZONE, 0)
    alm = gaussian_alm(rng, field_cl(components[0], 20, 47) / field_rms_uk(components[0], 20, 47) ** 2, 47)
    assert np.array_equal(synthesis(alm, 16, 47), a.gaussian[0])
    g1 = foreground_fields(np.random.default_rng(5), components, 16, 47, ell_min=20)
    g2 = foreground_fields(np.random.default_rng(5), components, 16, 47, ell_min=20)
    assert np.array_equal(g1.gaussian, g2.gaussian)
    with pytest.raises(ValueError, match="shape"):
        FullSkyFields(tuple(components), 16, 47, 20, a.gaussian[:2])


def test_band_variance_is_the_flat_regions_expectation(monte_carlo, components):
    """In each latitude band (both hemispheres) the sphere map's variance <m^2> (its expected mean
    is 0) equals the flat RegionFields' expectation for the band's region with the same
    components, contrast and amplitude factor, sum_c ((dT_CMB / dT_c) a sigma_uk[c, r])^2 with
    sigma_uk[c, r] = sigma_c sqrt(latitude_power_factor(r)) (the log-normal has unit variance
    whatever the contrast; sigma_c the fields' rms, the flat box's to 0.4 % at nside 64's
    lmax, test_field_rms_is_the_flat_box_rms).  Error: the standard error of the mean over the
    160 independent skies (1-3 %); the pixelisation of the band edges (< 0.4 % at nside 64) is
    below it.  Accepted within 4 errors; the latitude exponent off by 20 % misses by > 5 errors
    (in the bands at b > 40 deg) and the amplitude factor off by 20 % by > 10."""
    stats = monte_carlo["pixel"][:, 0, 1:]  # <m^2> per sky and band
    mean, err = stats.mean(axis=0), stats.std(axis=0, ddof=1) / np.sqrt(SKIES)
    assert np.all(err / mean < 0.04)
    regions = high_latitude_regions(30.0, 10.0)[:6]

    def flat_expectation(components, amplitude_factor, exponent_factor=1.0):
        out = []
        for r in regions:
            total = 0.0
            for c, sigma in zip(components, monte_carlo["sigma_uk"], strict=True):
                sigma_region = sigma * np.sqrt(latitude_power_factor(r, c.f_sky, exponent_factor * c.latitude_exponent))
                total += to_map(c, 70.0, amplitude_factor, sigma_region) ** 2
            out.append(total)
        return np.array(out)

    a = CALIBRATION["amplitude_factor"]
    assert np.all(np.abs(z_scores(mean, err, flat_expectation(components, a))) < Z_MAX)
    assert np.max(np.abs(z_scores(mean, err, flat_expectation(components, a, exponent_factor=1.2)))) > 5
    assert np.min(np.abs(z_scores(mean, err, flat_expectation(components, 1.2 * a)))) > 10


def test_lognormal_moments_hold_per_pixel_class(monte_carlo):
    """The fields have unit variance, so the log-normal's skewness c^3 + 3c and excess kurtosis
    c^8 + 6c^6 + 15c^4 + 16c^2 (lognormal_moments) hold at every pixel: with independent
    components (cumulants add), K3 = sum_c s_c(p)^3 (c^3 + 3c) and
    K4 = sum_c s_c(p)^4 kappa(c), s_c(p) the component's expected rms at the pixel.  Checked per
    pixel class (the mask |b| < 30 deg, with its frozen latitude law, and the six bands):
    <m^3> / <sum_c s_c^3> and (<m^4> - 3 <(sum_c s_c^2)^2>) / <sum_c s_c^4> against c = 0.5.
    Error: the standard error of the mean over the 160 skies (1-9 % for the skewness, 2-35 % for
    the kurtosis; the polar caps hold few independent pixels).  Accepted within 4 errors; a
    contrast off by 20 % (skewness 2.02, kurtosis 7.6 instead of 1.63, 5.04) misses by > 8 errors
    in the mask and the low bands."""
    rms, c = monte_carlo["rms"], monte_carlo["calibration"]["contrast"]
    s2, s3, s4 = ((rms**k).sum(axis=0) for k in (2, 3, 4))
    m2, m3, m4 = (monte_carlo["pixel"][:, k] for k in range(3))
    skew = np.array([m3[:, i] / s3[cls].mean() for i, cls in enumerate(monte_carlo["classes"])]).T
    kurt = np.array([(m4[:, i] - 3 * (s2[cls] ** 2).mean()) / s4[cls].mean() for i, cls in enumerate(monte_carlo["classes"])]).T
    variance = np.array([m2[:, i] / s2[cls].mean() for i, cls in enumerate(monte_carlo["classes"])]).T
    for stat, expected, wrong in (
        (variance, 1.0, None),
        (skew, lognormal_moments(c)[0], lognormal_moments(1.2 * c)[0]),
        (kurt, lognormal_moments(c)[1], lognormal_moments(1.2 * c)[1]),
    ):
        mean, err = stat.mean(axis=0), stat.std(axis=0, ddof=1) / np.sqrt(SKIES)
        assert np.all(np.abs(z_scores(mean, err, expected)) < Z_MAX)
        if wrong is not None:
            assert np.min(np.abs(z_scores(mean, err, wrong))[:3]) > 8


def test_cumulants_after_a_beam_are_the_flat_models(monte_carlo, components):
    """After a Gaussian beam (120', in harmonic space: foreground_alm with W_l = b_l, then the
    synthesis), the map standardised by its expected rms per pixel has the K2, K3, K4 of the
    flat RegionFields' region maps after the same beam (beam_transfer on 14 x 54.9' patches of
    12.8 deg, standardised by the region's rms): the same components, contrast and amplitude
    factor, and the matched spectrum (the flat box's rms, ell_min = 20), give the same
    non-Gaussianity at the beam's scales.  Sphere: |b| >= 30 deg of the 160 skies; flat: 8000
    independent patches; the cumulants of the mean raw moments over them, the error of each by
    the delete-one jackknife (0.5-6 %), the two combined in quadrature; accepted within 4 errors.
    A wrong flat reference fails: the Gaussian field (contrast 0: K3 = K4 = 0) and a box
    twice the patch (modes down to l = 14, whose share of the variance the beam keeps: K2 off by
    > 6 errors)."""
    from psng.filters.wavelets import beam_sigma_arcmin, beam_transfer

    sphere, sphere_err = jackknife(monte_carlo["beamed"])
    beam = beam_transfer(FLAT_PATCH.ell, np.radians(beam_sigma_arcmin(FWHM_ARCMIN) / 60))
    region = high_latitude_regions(30.0, 10.0)[:1]
    calibration = monte_carlo["calibration"]

    def flat(box_factor=1, contrast=calibration["contrast"]):
        fields = RegionFields.draw(components, region, FLAT_PATCH, SEED, 8000, box_factor)
        maps = fields.maps(70.0, contrast=contrast, amplitude_factor=calibration["amplitude_factor"])
        a = calibration["amplitude_factor"]
        rms = np.sqrt(sum(to_map(c, 70.0, a, s) ** 2 for c, s in zip(components, fields.sigma_uk[:, 0], strict=True)))
        y = inverse(beam * forward(maps), FLAT_PATCH.npix) / rms
        return jackknife(np.column_stack([(y**k).mean(axis=(1, 2)) for k in (2, 3, 4)]))

    def z(reference):
        value, err = reference
        return (sphere - value) / np.hypot(sphere_err, err)

    assert np.all(np.abs(z(flat())) < Z_MAX)
    assert np.all(np.abs(z(flat(contrast=0.0))[1:]) > 8)
    assert np.abs(z(flat(box_factor=2))[0]) > 6


def test_calibration_is_read_as_the_flat_pool_reads_it(components, calibration_file):
    """model_calibration is how model_pool (rule foreground_pool) reads the channel's file
    (results/foregrounds/{channel}_calibration.json, rule foreground_calibration): the record for
    paper_table2, None for literature.  With it, the sphere map is the map of the components with
    the record's contrast for every component times its amplitude factor (to rounding, 1e-13 of
    its largest value), and without it each component's own contrast; a record of another channel's
    frequency is refused, and the flat pool of the same file is the flat fields' maps with the
    same contrast and amplitude factor (model_pool unchanged)."""
    from dataclasses import replace

    record = model_calibration("paper_table2", [calibration_file])
    assert record == CALIBRATION and model_calibration("literature", []) is None
    fields = foreground_fields(2, components, 16, 47, ell_min=20)
    calibrated = foreground_map(fields, 70.0, B_MIN, record)
    same = replace(fields, components=tuple(replace(c, contrast=record["contrast"]) for c in components))
    scale = np.abs(calibrated).max()  # rounding of a sum of components: 1e-13 of the map's largest value
    np.testing.assert_allclose(calibrated, record["amplitude_factor"] * foreground_map(same, 70.0, B_MIN), rtol=0, atol=1e-13 * scale)
    assert not np.allclose(foreground_map(fields, 70.0, B_MIN), foreground_map(same, 70.0, B_MIN), atol=0)  # Delta T / T: up to ~1e-5
    with pytest.raises(ValueError, match="100.0 GHz"):
        foreground_map(fields, 100.0, B_MIN, record)
    with pytest.raises(ValueError, match="contrast"):
        foreground_map(fields, 70.0, B_MIN, record | {"contrast": -1.0})
    flat = RegionFields.draw(components, high_latitude_regions(30.0, 10.0), FlatPatch(16, 3.0), 1, 1, 1)
    pool = model_pool(flat, 70.0, "paper_table2", [calibration_file])
    assert np.array_equal(pool.maps, flat.maps(70.0, contrast=record["contrast"], amplitude_factor=record["amplitude_factor"]))


def test_foreground_alm_is_the_analysis_times_the_window():
    """foreground_alm is psng.sphere.filters.analysis with the caller's iterations, times W_l
    where given (healpy's almxfl), and a window shorter than lmax is refused.  Exact (the same
    operations)."""
    dust = ForegroundComponent.from_config("dust", DUST)
    m = foreground_map(foreground_fields(1, [dust], 16, 47, ell_min=10), 100.0, B_MIN)
    for iterations in (0, 3):
        assert np.array_equal(foreground_alm(m, 47, iterations), analysis(m, 47, iterations))
    window = beam_window(300.0, 47)
    assert np.array_equal(foreground_alm(m, 47, 1, window_l=window), hp.almxfl(analysis(m, 47, 1), window))
    with pytest.raises(ValueError, match="window_l"):
        foreground_alm(m, 47, window_l=window[:40])
    assert np.array_equal(lognormal_fluctuation(np.zeros(3), 0.0), np.zeros(3))
