"""Sky components on the flat patch: CMB variance, noise, beam normalisation."""

import numpy as np
import pytest

from psng.filters.statistics import cumulants
from psng.filters.wavelets import beam_transfer
from psng.flatsky import cl_on_grid, forward, inverse
from psng.seeds import stream
from psng.sky.noise import noise_map
from psng.units import arcmin_to_rad

from .conftest import sem


def test_cmb_pixel_variance_matches_the_cl_sum(patch, cl):
    # The mean pixel variance of the unconvolved CMB over 800 patches against
    # (1/L^2) sum_k C_|k| over the patch's Fourier grid.  The issue asks for 1 %; the
    # standard error of the mean over 800 patches is ~0.25 % (asserted below), so 1 % is >= 3.3 sigma
    # and a factor-of-two or aliasing error fails by far.
    power = cl_on_grid(cl, patch.ell)
    expected = patch.variance_of(power)
    sqrt_p = np.sqrt(power)
    var = [
        cumulants(inverse(patch.gaussian_field_spectrum(stream(3, "test", "70GHz", "cmb", "high", i), sqrt_p), patch.npix))[0]
        for i in range(800)
    ]
    assert sem(var) / expected < 0.003
    assert np.mean(var) == pytest.approx(expected, rel=0.01)


def test_cmb_rms_is_the_expected_order(patch, cl):
    # Sanity of units: the unconvolved CMB rms on 12.8 deg patches is ~100 uK / 2.725 K
    # ~ 4e-5 (WMAP-1 amplitude, no l < 28 modes); the beam-convolved variance is smaller.
    power = cl_on_grid(cl, patch.ell)
    rms = np.sqrt(patch.variance_of(power))
    assert 2.5e-5 < rms < 6e-5
    b = beam_transfer(patch.ell, float(arcmin_to_rad(14.0 / np.sqrt(8 * np.log(2)))))
    assert patch.variance_of(power * b**2) < patch.variance_of(power)


def test_noise_is_white_with_the_zone_rms(patch):
    # Per-pixel rms 3.51e-5 (70 GHz high-noise zone): sample variance of 65536 pixels is
    # within 4 sqrt(2/N) = 2.2 % of rms^2, kurtosis within 4 sqrt(24/N) of 3.
    rms = np.full((patch.npix, patch.npix), 3.51e-5)
    k = cumulants(noise_map(stream(1, "test", "70GHz", "noise", "high", 0), rms))
    assert k[0] == pytest.approx(3.51e-5**2, rel=4 * np.sqrt(2 / patch.n_pixels))
    assert abs(k[4] - 3) < 4 * np.sqrt(24 / patch.n_pixels)


def test_fft_round_trip_and_beam_preserves_flux(patch):
    # inverse(forward(x)) == x, and the unit-integral beam keeps the sum of a point source.
    x = np.zeros((patch.npix, patch.npix))
    x[10, 20] = 1.0
    assert np.allclose(inverse(forward(x), patch.npix), x, atol=1e-15)
    b = beam_transfer(patch.ell, float(arcmin_to_rad(9.5 / np.sqrt(8 * np.log(2)))))
    assert inverse(b * forward(x), patch.npix).sum() == pytest.approx(1.0, rel=1e-12)


def test_a_cut_carries_the_draws_distinct_pixels_bit_for_bit():
    """PointSources.below on a draw whose distinct pixels are known (as read from the
    background files of psng.simulation.simulate) renumbers them instead of calling np.unique again: the
    cut's distinct pixels, each source's place, pixel map and pixel moments are those of the
    same cut computed afresh, bit for bit (the simulation's rows may not change).  The draw's
    own distinct pixels, the deliberately wrong carry-over (pixels emptied by the cut kept), are
    not the cut's."""
    from psng.flatsky import FlatPatch
    from psng.sky.counts import power_law
    from psng.sky.sources import PointSources, draw_point_sources

    patch = FlatPatch(64, 3.0)
    draw = draw_point_sources(np.random.default_rng(5), power_law(200.0, 2.3, 1e-3, 10.0), patch)
    known = PointSources.with_distinct_pixels(draw.flux_jy, draw.pixel, *np.unique(draw.pixel, return_inverse=True))
    for limit in (0.003, 0.1, 10.0):
        carried, fresh = known.below(limit), PointSources(draw.flux_jy, draw.pixel).below(limit)
        assert "distinct_pixels" in carried.__dict__ and "distinct_pixels" not in fresh.__dict__
        for got, want in zip(carried.distinct_pixels, fresh.distinct_pixels, strict=True):
            assert got.dtype == want.dtype and np.array_equal(got, want)
        assert np.array_equal(carried.pixel_map(patch, 70.0), fresh.pixel_map(patch, 70.0))
        assert np.array_equal(carried.pixel_moments(patch, 70.0), fresh.pixel_moments(patch, 70.0))
        assert np.array_equal(
            known.values_at_distinct_pixels(limit, patch, 70.0)[np.isin(known.distinct_pixels[0], carried.distinct_pixels[0])],
            carried.pixel_map(patch, 70.0).reshape(-1)[carried.distinct_pixels[0]],
        )
    assert known.distinct_pixels[0].size > known.below(0.003).distinct_pixels[0].size  # the cut empties pixels
