"""The flat-vs-sphere source response (psng.sphere.tables.source_response): eq. 14 on the flat
patches against the sphere's l-space kernel, the part of results/sphere/comparison.md that says
how much of the same sources each filtered map sees."""

import numpy as np
import pytest

from psng.sphere.healpix import pixel_side_arcmin
from psng.sphere.tables import source_response
from psng.sphere.windows import pixel_window
from psng.theory import mhw_cumulant_factor
from psng.units import arcmin_to_rad

NSIDE, LMAX, PIXEL_ARCMIN = 1024, 3071, 3.0
FWHM = {"70GHz": 14.0, "100GHz": 9.5}
SCALES = {"mhw1": 5.0, "mhw2": 7.0, "mhw3": 9.0}  # one R for both geometries: the scales' share is then none


def _gamma_arcmin(fwhm):
    return fwhm / np.sqrt(8.0 * np.log(2.0))


def _scale_files():
    per_filter = {k: {"scale_arcmin": r} for k, r in SCALES.items()}
    flat = {c: {"channel": c, "gamma_arcmin": _gamma_arcmin(f), **per_filter} for c, f in FWHM.items()}
    sphere = {c: {"channel": c, "lmax": LMAX, **per_filter} for c in FWHM}
    return flat, sphere


@pytest.fixture(scope="module")
def window1024():
    return pixel_window(NSIDE, LMAX, n_sample=512)


def _gaussian_pixel_prediction(row, pixel_side_rad):
    """The pixel window as a Gaussian of variance a^2/12 per axis (a: the pixel's side) added to the
    beam's: eq. 14 at gamma_eff^2 = gamma^2 + a^2/12 over eq. 14 at gamma."""
    gamma = float(arcmin_to_rad(_gamma_arcmin(FWHM[row["channel"]])))
    gamma_eff = np.sqrt(gamma**2 + pixel_side_rad**2 / 12.0)
    n, r, pixel = int(row["filter"][-1]), float(arcmin_to_rad(SCALES[row["filter"]])), float(arcmin_to_rad(PIXEL_ARCMIN))
    return {m: mhw_cumulant_factor(m, n, r, pixel, gamma_eff) / mhw_cumulant_factor(m, n, r, pixel, gamma) for m in (3, 4)}


def _worst_deviation_from_gaussian_pixel(response):
    side = float(arcmin_to_rad(pixel_side_arcmin(NSIDE)))
    deviations = []
    for _, row in response.iterrows():
        predicted = _gaussian_pixel_prediction(row, side)
        deviations += [abs(row[f"k{m}_ratio"] / predicted[m] - 1.0) for m in (3, 4)]
    return float(np.max(deviations))  # np.max, not max(): a NaN propagates


def test_without_the_pixel_window_the_sphere_kernel_gives_the_flat_eq14(window1024):
    """Eq. 14 (flat, beam alone) is the small-scale limit of the sphere's A_p^(m-1) int K^m dOmega with
    K from f_l b_l: at one R the ratios are 1. Tolerance 1e-4: the curvature's corrections are of
    order R^2 ~ 1e-5 (R ~ 9' = 2.6e-3 rad) and b_l beyond lmax = 3071 is below 1e-3 of b_0 for
    these beams, entering K3, K4 far below that."""
    flat, sphere = _scale_files()
    response = source_response(flat, sphere, FWHM, window1024, PIXEL_ARCMIN)
    assert len(response) == 6
    for m in (3, 4):
        assert response[f"k{m}_ratio_without_w_l"].to_numpy() == pytest.approx(np.ones(6), rel=1e-4)
        assert np.all(np.isfinite(response[f"d{m}_sphere"])) and np.all(response[f"d{m}_flat"] > 0)


def test_the_pixel_window_lowers_the_sources_as_a_gaussian_of_a2_over_12_predicts(window1024):
    """The pixel-averaged sphere's ratios against the Gaussian approximation of the HEALPix pixel
    window (variance a^2/12 per axis, a = 3.44' at nside 1024): within 2 %, the approximation's own
    accuracy here (a HEALPix pixel is no square and a top hat no Gaussian; measured 0.6-1.2 %).
    Wrong inputs fail by far more: the map without its pixel window (up to 18 % off) and the
    pixel window of nside 512 (its larger pixels: up to 42 %)."""
    flat, sphere = _scale_files()
    response = source_response(flat, sphere, FWHM, window1024, PIXEL_ARCMIN)
    assert _worst_deviation_from_gaussian_pixel(response) < 0.02
    assert np.all(response["k4_ratio"] < response["k3_ratio"]) and np.all(response["k3_ratio"] < 1.0)
    # the 100 GHz beam is narrower, so the pixel weighs more there
    by = response.set_index(["channel", "filter"])
    assert np.all(by.loc["100GHz", "k3_ratio"].to_numpy() < by.loc["70GHz", "k3_ratio"].to_numpy())

    no_window = source_response(flat, sphere, FWHM, np.ones(LMAX + 1), PIXEL_ARCMIN)
    assert _worst_deviation_from_gaussian_pixel(no_window) > 0.1
    coarse = pixel_window(NSIDE // 2, LMAX, n_sample=512)
    assert _worst_deviation_from_gaussian_pixel(source_response(flat, sphere, FWHM, coarse, PIXEL_ARCMIN)) > 0.1


def test_a_nan_response_fails_the_check(window1024):
    """A NaN ratio is not within 2 % of anything (the check's max() must not swallow it)."""
    flat, sphere = _scale_files()
    response = source_response(flat, sphere, FWHM, window1024, PIXEL_ARCMIN)
    response.loc[0, "k3_ratio"] = np.nan
    assert np.isnan(_worst_deviation_from_gaussian_pixel(response))  # NaN, so no tolerance passes it
