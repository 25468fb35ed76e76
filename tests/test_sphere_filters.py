"""The MHW family on the sphere (psng.sphere.filters) and point sources on HEALPix maps
(psng.sphere.sources): the kernel against the flat closed forms (eqs 3, 5, 7, 14), its
real-space profile and quadrature, the transforms against healpy, and the filtered cumulants
of simulated source-only maps against eq. 14 on the sphere, made two ways (pixel-averaged,
at pixel centres), with the wrong inputs that the check must reject."""

from math import factorial

import numpy as np
import pytest

from psng.analysis.verify import within
from psng.filters.statistics import cumulants
from psng.filters.wavelets import beam_sigma_arcmin, mhw_transfer, peak_ratio
from psng.labels import MHW_ORDERS
from psng.sphere.filters import (
    SphereKernel,
    analysis,
    filter_map,
    legendre_series,
    map_window,
    mhw_window,
    multipole_variable,
    optimal_scale,
    resize_alm,
    synthesis,
)
from psng.sphere.healpix import lmax_of, pixel_side_arcmin
from psng.sphere.sources import beam_lmax, point_source_alm, richardson, source_map, subpixel_means, uniform_directions
from psng.sphere.windows import beam_window, pixel_window
from psng.theory import mhw_cumulant_factor
from psng.units import arcmin_to_rad


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_mhw_window_is_the_flat_transform_at_sqrt_l_l_plus_1(n):
    # eqs 3 and 5 with L = sqrt(l (l + 1)) for the flat wavenumber: the same function and
    # normalisation as the flat filter, zero at l = 0, and beam x MHWn is
    # (L R)^2n exp(-L^2 (R^2 + gamma^2) / 2) / (2^n n!), the product behind eqs 7 and 14
    # (healpy's beam is exp(-l (l + 1) gamma^2 / 2)).  Rounding only: 1e-12.
    lmax, scale = 4000, float(arcmin_to_rad(5.0))
    gamma = float(arcmin_to_rad(beam_sigma_arcmin(9.5)))
    ell = np.arange(lmax + 1)
    f = mhw_window(n, scale, lmax)
    assert f[0] == 0.0
    np.testing.assert_allclose(f, mhw_transfer(np.sqrt(ell * (ell + 1.0)), n, scale), rtol=1e-12, atol=0)
    product = f * beam_window(9.5, lmax)
    closed = (ell * (ell + 1.0) * scale**2) ** n * np.exp(-ell * (ell + 1.0) * (scale**2 + gamma**2) / 2) / (2**n * factorial(n))
    np.testing.assert_allclose(product, closed, rtol=1e-10, atol=1e-300)
    np.testing.assert_allclose(multipole_variable(3), [0.0, np.sqrt(2), np.sqrt(6), np.sqrt(12)])


def test_profile_is_the_legendre_sum():
    # K(theta) = sum_l (2l + 1) / (4 pi) k_l P_l(cos theta): Bonnet's recursion against
    # scipy's P_l term by term (lmax 300) and healpy's bl2beam (lmax 3071, the nside-1024
    # kernel).  Rounding grows like sqrt(l): 1e-11 of the peak.
    from healpy.sphtfunc import bl2beam
    from scipy.special import eval_legendre

    coeff = np.random.default_rng(3).standard_normal(301)
    x = np.linspace(-1.0, 1.0, 41)
    direct = sum(c * eval_legendre(ell, x) for ell, c in enumerate(coeff))
    np.testing.assert_allclose(legendre_series(coeff, x), direct, rtol=0, atol=1e-11 * np.abs(direct).max())
    kernel = SphereKernel.mhw(2, 5.0, map_window(9.5, 3071))
    theta = np.radians(np.linspace(0.0, 1.0, 61))
    np.testing.assert_allclose(kernel.profile(theta), bl2beam(kernel.k_l, theta), rtol=0, atol=1e-11 * kernel.peak)
    assert kernel.profile(np.array([0.0]))[0] == pytest.approx(kernel.peak, rel=1e-12)


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_flat_limit_peak_is_eq7_and_cumulant_factors_are_eq14(n):
    # A small beam and filter (gamma = 4.03', the 100 GHz beam; R = 1.25 gamma) with no pixel
    # window and lmax far beyond the beam (b_l < 1e-12): the sphere's I_w / I_g is eq. 7 and
    # int K^m dOmega is eq. 14's K^w_m / K_m (psng.theory.mhw_cumulant_factor with a
    # unit pixel: A_p^(m-1) = 1).  The sphere differs from the plane by O((R^2 + gamma^2) / 3)
    # (~1e-6 sr) and the sum over l from the integral over k by O(1 / l^2): 1e-4.
    gamma_arcmin = beam_sigma_arcmin(9.5)
    gamma, beta = float(arcmin_to_rad(gamma_arcmin)), 1.25
    window = map_window(9.5, int(7.5 / gamma))
    kernel = SphereKernel.mhw(n, beta * gamma_arcmin, window)
    assert kernel.peak / SphereKernel.window_only(window).peak == pytest.approx(peak_ratio(n, beta), rel=1e-4)
    for m in (2, 3, 4):
        assert kernel.cumulant_factor(m) == pytest.approx(mhw_cumulant_factor(m, n, beta * gamma, 1.0, gamma), rel=1e-4)


def test_cumulant_factor_quadrature_is_exact_for_a_band_limited_kernel(window256):
    # int K^m dOmega by Gauss-Legendre in cos theta: K^m has degree m lmax, so (m lmax + 1) / 2
    # nodes integrate it exactly: m = 2 equals the Parseval sum, twice the nodes change nothing,
    # and the trapezoid rule on a uniform theta grid (Richardson of 16 and 32 points per
    # kernel width) agrees (1e-6: the grid's O(h^4) remainder).  Far fewer nodes do not
    # (the check can fail).  The nside-256 kernel with pixel window, where the kernel reaches lmax.
    lmax = 767
    kernel = SphereKernel.mhw(2, 16.0, map_window(37.9, lmax, window256))
    parseval = np.sum((2 * np.arange(lmax + 1) + 1) / (4 * np.pi) * kernel.k_l**2)
    assert kernel.cumulant_factor(2) == pytest.approx(parseval, rel=1e-10)
    width = float(arcmin_to_rad(16.0))
    for m in (3, 4):
        exact = kernel.cumulant_factor(m)
        assert kernel.cumulant_factor(m, 2 * ((m * lmax) // 2 + 1)) == pytest.approx(exact, rel=1e-10)
        assert abs(kernel.cumulant_factor(m, (m * lmax) // 4) / exact - 1) > 1e-3
        grid = []
        for per_width in (16, 32):
            theta = np.linspace(0.0, 40 * width, 40 * per_width + 1)
            grid.append(2 * np.pi * np.trapezoid(kernel.profile(theta) ** m * np.sin(theta), theta))
        assert (4 * grid[1] - grid[0]) / 3 == pytest.approx(exact, rel=1e-6)


def test_transforms_match_healpy_and_the_source_alm_is_conjugate_ylm():
    # The ducc0 analysis (quadrature + 3 Jacobi iterations) is healpy's map2alm(iter=3), the
    # synthesis its alm2map (rounding: 1e-10); a source's a_lm is Y*_lm(n_0) (the non-uniform
    # transform's epsilon, 1e-10); resize_alm keeps the l <= lmax entries.
    import healpy as hp
    from scipy.special import sph_harm_y

    nside, lmax = 64, 191
    sky = np.random.default_rng(1).standard_normal(12 * nside * nside)
    alm = hp.map2alm(sky, lmax=lmax, iter=3)
    np.testing.assert_allclose(analysis(sky, lmax, 3), alm, rtol=0, atol=1e-10 * np.abs(alm).max())
    np.testing.assert_allclose(synthesis(alm, nside, lmax), hp.alm2map(alm, nside, lmax=lmax), rtol=0, atol=1e-10)
    small = resize_alm(alm, 40)  # to a smaller lmax and back: the l <= 40 entries kept, zeros beyond
    np.testing.assert_array_equal(hp.alm2cl(small), hp.alm2cl(alm)[:41])
    assert np.all(resize_alm(small, lmax)[hp.Alm.getlm(lmax)[0] > 40] == 0)
    theta, phi = np.array([0.7, 2.1]), np.array([1.3, 5.0])
    source = point_source_alm(theta, phi, np.array([1.0, 0.5]), lmax)
    for ell, m in ((0, 0), (10, 3), (150, 77), (191, 191)):
        expected = sum(a * np.conj(sph_harm_y(ell, m, t, p)) for a, t, p in zip((1.0, 0.5), theta, phi, strict=True))
        assert source[hp.Alm.getidx(lmax, ell, m)] == pytest.approx(expected, abs=1e-9)


def test_optimal_scale_is_an_interior_maximum_of_eq6():
    # eq. 6 on the sphere for a CMB-like background (C_l ~ l^-2 beam-convolved, plus white
    # noise): the optimal scale is an interior maximum (lambda at 0.9 R and 1.1 R lower), and
    # lambda > 1 (the filter amplifies); with no filter lambda is 1 exactly.
    lmax = 3071
    ell = np.arange(lmax + 1)
    window = map_window(9.5, lmax, pixel_window(1024, n_sample=512))
    cl = np.where(ell >= 2, 1e-9 / np.maximum(ell, 1.0) ** 2, 0.0)
    background = cl * window**2 + 1e-16
    gamma = beam_sigma_arcmin(9.5)
    assert SphereKernel.window_only(window).amplification(background) == pytest.approx(1.0, rel=1e-12)
    for n in MHW_ORDERS:
        best = optimal_scale(n, window, background, gamma)
        lam = best["amplification"]
        assert lam > 1.0
        for f in (0.9, 1.1):
            assert SphereKernel.mhw(n, f * best["scale_arcmin"], window).amplification(background) < lam


# --- filtered cumulants of source-only maps (eq. 14 on the sphere) -------------------------

#: The test sky: nside 256 with the beam as many pixels wide as the 100 GHz beam at nside
#: 1024 (9.5' / 3.44' = 2.76 pixels), so the pixel window does to it what it does there.
NSIDE = 256
FWHM = 9.5 * pixel_side_arcmin(NSIDE) / pixel_side_arcmin(1024)
#: R / gamma of the three filters: the flat optimal scales of the 100 GHz channel.
BETA = {1: 0.857, 2: 1.248, 3: 1.552}
#: Skies made into maps and filtered, skies whose exact filtered field alone is synthesised, sources per sky.
MAP_SKIES, EXACT_SKIES, SOURCES = 2, 24, 20_000
#: The target: measured / predicted K3, K4 within 2 %, with an error that resolves it.
TARGET = 0.02


def within_target(ratio: float, error: float, target: float = TARGET) -> bool:
    """The check: |ratio - 1| <= target (psng.analysis.verify.within: NaN fails), the error of the
    mean small enough (< target / 3) that the target is resolved."""
    return within(ratio, 1.0, target, 1.0) and bool(error < target / 3.0)


@pytest.fixture(scope="module")
def window256():
    """The pixel window of nside 256 (2048 pixels sampled: within 4e-4 of the 16384 default)."""
    return pixel_window(NSIDE, n_sample=2048)


@pytest.fixture(scope="module")
def source_skies(window256):
    """K3, K4 of filtered source-only maps, per sky, for the two map kinds; the same of the
    exact filtered field of each sky (its a_lm times k_l, at pixel centres); and the predictions.

    One flux (amplitude 1: g S = 1 sr), uniform random directions.  Pixel-averaged maps:
    Richardson of the 16 and 4 sub-pixel means (psng.sphere.sources.pixel_average); maps at
    pixel centres: the beam-convolved sky sampled there.  Each map filtered by MHW1-3 (analysis
    with 3 Jacobi iterations, f_l, synthesis).  About 25 s of one core.
    """
    lmax = lmax_of(NSIDE)
    gamma = beam_sigma_arcmin(FWHM)
    windows = {"pixel_averaged": map_window(FWHM, lmax, window256), "pixel_centres": map_window(FWHM, lmax)}
    kernels = {kind: [SphereKernel.mhw(n, BETA[n] * gamma, w) for n in MHW_ORDERS] for kind, w in windows.items()}
    factors = {kind: np.array([[k.cumulant_factor(m) for m in (3, 4)] for k in ks]) for kind, ks in kernels.items()}
    rng = np.random.default_rng([25, 1])
    lsky = beam_lmax(FWHM)
    beam = beam_window(FWHM, lsky)
    measured = {kind: [] for kind in windows}
    exact = {kind: [] for kind in windows}
    for sky in range(EXACT_SKIES):
        theta, phi = uniform_directions(rng, SOURCES)
        if sky < MAP_SKIES:  # the sky to where the beam is 1e-8, for the maps
            alm = point_source_alm(theta, phi, np.ones(SOURCES), lsky)
            truncated = resize_alm(alm, lmax)
            means = subpixel_means(_almxfl(alm, beam), NSIDE, lsky, (0, 1, 2))
            maps = {"pixel_averaged": richardson(means[2], means[1]), "pixel_centres": means[0]}
            for kind, sky_map in maps.items():
                filtered = filter_map(sky_map, kernels[kind])
                measured[kind].append([cumulants(f.reshape(1, -1))[1:3] for f in filtered])
        else:  # the exact field alone needs l <= lmax
            truncated = point_source_alm(theta, phi, np.ones(SOURCES), lmax)
        for kind, ks in kernels.items():
            fields = [synthesis(_almxfl(truncated, k.k_l), NSIDE, lmax) for k in ks]
            exact[kind].append([cumulants(f.reshape(1, -1))[1:3] for f in fields])
    density = SOURCES / (4 * np.pi)  # int S^m dn/dS dS with S^m g^m = 1
    return {
        "measured": {k: np.array(v) for k, v in measured.items()},  # (sky, filter, m = 3, 4)
        "exact": {k: np.array(v) for k, v in exact.items()},
        "prediction": {k: density * f for k, f in factors.items()},  # (filter, m)
    }


def _almxfl(alm, fl):
    import healpy as hp

    return hp.almxfl(alm, fl)


def ratio_to_prediction(skies: dict, kind: str, prediction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """measured K_m / prediction (filter, m) and its error: the paired ratio of each map's K_m to
    its sky's exact field (nearly free of the sky's sampling noise: the same sources) over the
    map skies, times exact field / prediction over all skies (the control variate: the exact
    field costs one synthesis a sky, so it is averaged over many)."""
    n_maps = skies["measured"][kind].shape[0]
    paired = skies["measured"][kind] / skies["exact"][kind][:n_maps]
    exact = skies["exact"][kind] / prediction
    ratio = paired.mean(axis=0) * exact.mean(axis=0)
    error = ratio * np.hypot(
        paired.std(axis=0, ddof=1) / paired.mean(axis=0) / np.sqrt(n_maps), exact.std(axis=0, ddof=1) / np.sqrt(len(exact))
    )
    return ratio, error


@pytest.mark.parametrize("kind", ["pixel_averaged", "pixel_centres"])
def test_exact_filtered_field_has_the_cumulants_of_eq14_on_the_sphere(source_skies, kind):
    # eq. 12 / 14 on the sphere: uniform Poisson sources seen through the kernel k_l (the
    # field sum_i K(n . n_i) at pixel centres, synthesised from the sources' exact a_lm) have
    # K_m = (N / 4 pi) int K^m dOmega, exactly in expectation (each source's sum over pixel
    # centres averages to int K^m over its position).  The sampling noise of one sky is
    # 1 % (K3) and 2.5 % (K4) here (overlapping sources: ~sqrt(kernel area / 4 pi)); over 24
    # skies the error of the mean is 0.25 % and 0.5 %: the mean within 1.5 % (3 errors).
    exact = source_skies["exact"][kind] / source_skies["prediction"][kind]
    mean, error = exact.mean(axis=0), exact.std(axis=0, ddof=1) / np.sqrt(len(exact))
    assert np.all(error < TARGET / 3), error
    np.testing.assert_allclose(mean, 1.0, atol=0.015)


@pytest.mark.parametrize("kind", ["pixel_averaged", "pixel_centres"])
def test_filtered_maps_match_the_one_kernel(source_skies, kind):
    # The map made and filtered (pixel averaging or sampling at pixel centres, analysis,
    # filter) against the exact field of the same sources through the kernel: f_l b_l w_l for
    # pixel-averaged maps (the pixel window is what the averaging does), f_l b_l at pixel
    # centres.  Paired on the same sources, so the sampling noise cancels (the ratio scatters
    # by < 0.1 % between skies); 1 % covers the pixel window's anisotropy (w_l is the mean
    # over pixels of a window that varies with a pixel's shape) and the analysis at l near
    # 3 nside; a missing pixel window is 20-30 % off in K3, K4.
    paired = source_skies["measured"][kind] / source_skies["exact"][kind][:MAP_SKIES]
    assert np.all(paired.std(axis=0, ddof=1) < 0.005)
    np.testing.assert_allclose(paired.mean(axis=0), 1.0, atol=0.01)


@pytest.mark.parametrize("kind", ["pixel_averaged", "pixel_centres"])
def test_filtered_source_cumulants_are_within_2_percent_of_eq14(source_skies, kind):
    # The target of issue #25 item 1: measured K3, K4 of the filtered maps / the prediction
    # (N / 4 pi) int K^m dOmega from the same kernel within 2 %, judged with the error of the
    # mean (which must resolve the 2 %: below 2/3 %).
    ratio, error = ratio_to_prediction(source_skies, kind, source_skies["prediction"][kind])
    for i, n in enumerate(MHW_ORDERS):
        for j, m in enumerate((3, 4)):
            assert within_target(ratio[i, j], error[i, j]), f"MHW{n} K{m}: {ratio[i, j]:.4f} +- {error[i, j]:.4f}"


def test_the_check_fails_on_wrong_inputs(source_skies):
    # The same check, given wrong inputs, must fail: pixel-averaged maps against the kernel
    # without the pixel window (20-30 % low), maps at pixel centres against the kernel with it,
    # a prediction 20 % off, and NaN.
    lmax, gamma = lmax_of(NSIDE), beam_sigma_arcmin(FWHM)
    no_window = [SphereKernel.mhw(n, BETA[n] * gamma, map_window(FWHM, lmax)) for n in MHW_ORDERS]
    density = SOURCES / (4 * np.pi)
    wrong = density * np.array([[k.cumulant_factor(m) for m in (3, 4)] for k in no_window])
    cases = {
        "pixel-averaged maps, kernel without w_l": ("pixel_averaged", wrong),
        "maps at pixel centres, kernel with w_l": ("pixel_centres", source_skies["prediction"]["pixel_averaged"]),
        "prediction 20 % high": ("pixel_averaged", 1.2 * source_skies["prediction"]["pixel_averaged"]),
    }
    for name, (kind, prediction) in cases.items():
        ratio, error = ratio_to_prediction(source_skies, kind, prediction)
        assert not any(within_target(r, e) for r, e in zip(ratio.ravel(), error.ravel(), strict=True)), name
    assert not within_target(float("nan"), 0.001)
    assert not within_target(1.0, float("nan"))
    assert not within_target(1.0, 0.01)  # an error that cannot resolve 2 %


def test_binned_sources_see_no_pixel_window(window256):
    # A binned map (each flux in the pixel that holds it, then the beam in harmonic space) is,
    # to the analysis, sources at the
    # pixel centres: its filtered variance (K2, eq. 12 with m = 2) follows f_l b_l, not
    # f_l b_l w_l (which is ~10 % lower here).  2 %: the sky's sampling noise of K2 (~0.3 %)
    # and the lattice of source positions.
    lmax, gamma = lmax_of(NSIDE), beam_sigma_arcmin(FWHM)
    rng = np.random.default_rng([25, 2])
    theta, phi = uniform_directions(rng, SOURCES)
    sky = source_map(theta, phi, np.ones(SOURCES), NSIDE, FWHM, "binned")
    no_window = SphereKernel.mhw(2, BETA[2] * gamma, map_window(FWHM, lmax))
    with_window = SphereKernel.mhw(2, BETA[2] * gamma, map_window(FWHM, lmax, window256))
    k2 = cumulants(filter_map(sky, no_window).reshape(1, -1))[0]
    density = SOURCES / (4 * np.pi)
    assert k2 / (density * no_window.cumulant_factor(2)) == pytest.approx(1.0, abs=0.02)
    assert k2 / (density * with_window.cumulant_factor(2)) > 1.08
