"""psng.filters.statistics: the moments (float64 power sums and the binomial conversion), by the compiled
kernel (psng.filters._moments) and by its numpy version, against a direct two-pass computation in
extended precision, and the two kernels against each other.

These are rounding-level checks: the reference centres each map on its exact mean in
np.longdouble before taking powers, so any disagreement beyond a few 1e-12 (relative to the
moment's natural scale, sigma^p) is an error of the fast path, not of sampling.  The large-mean
case is the one the centring guards (a source map's positive mean): without it the binomial
conversion cancels ~(mean/sigma)^4 = 1e8 and loses about half the digits of mu4, which the last
test shows by disabling the centring.
"""

import numpy as np
import pytest

import psng.filters.statistics
from psng.filters.statistics import STATISTICS, crop_border, cumulants, from_moments, moments, moments_of_each

#: Relative tolerance on mu_p / sigma^p: a few hundred units of float64 rounding over 65536 terms.
TOL = 1e-11


@pytest.fixture(params=["compiled", "numpy"])
def kernel(request, monkeypatch):
    """Each test that takes it runs with either kernel of psng.filters.statistics.moments."""
    if request.param == "compiled" and psng.filters.statistics._compiled is None:
        pytest.skip("psng.filters._moments was not built (no C compiler at install): only the numpy kernel runs")
    if request.param == "numpy":
        monkeypatch.setattr(psng.filters.statistics, "_compiled", None)
    return request.param


def reference(maps, border=0):
    """mu2, mu3, mu4 by two passes in np.longdouble."""
    x = crop_border(np.asarray(maps, dtype=np.longdouble), border)
    x = x.reshape(x.shape[:-2] + (-1,))
    d = x - x.mean(axis=-1, keepdims=True)
    return np.stack([(d**p).mean(axis=-1) for p in (2, 3, 4)], axis=-1).astype(np.float64)


def maps_of(mean, shape=(3, 128, 128), seed=5):
    rng = np.random.default_rng(seed)
    # skewed, heavy-tailed maps (k3, k4 far from zero) of rms ~ 1e-5, like the sky maps
    g = rng.standard_normal(shape)
    return mean + 1e-5 * (g + 0.3 * g**2 + 0.05 * g**3)


def scaled_error(got, want):
    sigma = np.sqrt(want[..., :1])
    return np.abs(got - want) / sigma ** np.array([2, 3, 4])


@pytest.mark.parametrize("mean", [0.0, 3e-6, 1e-2])  # none, below and far above the centring threshold
@pytest.mark.parametrize("border", [0, 7])
def test_moments_match_a_two_pass_extended_precision_reference(mean, border, kernel):
    maps = maps_of(mean)
    assert scaled_error(moments(maps, border), reference(maps, border)).max() < TOL


def test_float32_maps_are_accumulated_in_float64(kernel):
    """A float32 map gives the moments of its (exactly representable) float32 values."""
    maps = maps_of(0.0).astype(np.float32)
    assert scaled_error(moments(maps), reference(maps.astype(np.float64))).max() < TOL


def test_cumulants_skewness_and_kurtosis_from_the_moments():
    """k4 = mu4 - 3 mu2^2, skewness mu3 / mu2^1.5 (eq. 8), kurtosis mu4 / mu2^2 (eq. 9)."""
    m = np.array([[2.0, 1.0, 13.0]])
    k2, k3, k4, s, k = from_moments(m)[0]
    assert (k2, k3, k4) == (2.0, 1.0, 1.0) and s == pytest.approx(2**-1.5) and k == pytest.approx(13 / 4)
    maps = maps_of(1e-2)
    assert cumulants(maps).shape == (3, len(STATISTICS))
    np.testing.assert_array_equal(cumulants(maps), from_moments(moments(maps)))


def test_without_centring_a_large_mean_loses_the_fourth_moment(monkeypatch, kernel):
    """The deliberately wrong kernel: no centring on a map of mean 1e3 sigma fails the check."""
    maps = maps_of(1e-2)
    monkeypatch.setattr(psng.filters.statistics, "_CENTRE_ABOVE", np.inf)
    assert scaled_error(moments(maps), reference(maps)).max() > 1e3 * TOL


def test_the_two_kernels_agree_and_the_compiled_one_does_not_depend_on_memory_layout():
    """The compiled and the numpy kernels sum in different orders: they agree to rounding (TOL).
    The compiled kernel's order is fixed by each row's elements (lanes j mod 16, then the lanes
    in order), not by where the map lies in memory: a cropped view, its contiguous copy and a
    copy 8 bytes off the allocation's alignment give the same bits."""
    if psng.filters.statistics._compiled is None:
        pytest.skip("psng.filters._moments was not built")
    maps = maps_of(1e-2, shape=(4, 96, 90))  # 90 columns: rows end in a partial lane block
    compiled = moments(maps, border=3)
    np.testing.assert_array_equal(moments(np.ascontiguousarray(maps[..., 3:-3, 3:-3])), compiled)
    buffer = np.empty(maps.size + 1)
    shifted = buffer[1:].reshape(maps.shape)  # 8 bytes off the allocation's alignment
    shifted[...] = maps
    np.testing.assert_array_equal(moments(shifted, border=3), compiled)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(psng.filters.statistics, "_compiled", None)
        numpy_kernel = moments(maps, border=3)
    assert scaled_error(compiled, numpy_kernel).max() < TOL
    assert not np.array_equal(compiled, numpy_kernel)  # two kernels indeed (different orders)


def test_the_compiled_kernel_refuses_what_it_cannot_read():
    """psng.filters._moments.central_moments names the bad input rather than reading memory wrongly."""
    if psng.filters.statistics._compiled is None:
        pytest.skip("psng.filters._moments was not built")
    central = psng.filters.statistics._compiled.central_moments
    out = np.empty((2, 3))
    with pytest.raises(ValueError, match="3-D"):
        central(np.zeros((2, 8)), out, 1e-4)
    with pytest.raises(TypeError, match="float32 or float64"):
        central(np.zeros((2, 1, 8), dtype=np.int64), out, 1e-4)
    with pytest.raises(ValueError, match="rows must be contiguous"):
        central(np.zeros((2, 8, 8))[:, :, ::2], out, 1e-4)
    with pytest.raises(ValueError, match="2 x 3"):
        central(np.zeros((2, 1, 8)), np.empty((3, 3)), 1e-4)
    with pytest.raises(ValueError, match="no pixels"):
        central(np.zeros((2, 1, 0)), out, 1e-4)


def test_moments_of_any_strides_and_integer_maps(kernel):
    """Maps whose rows are not contiguous (a transposed or reversed view), views with negative
    strides and integer maps give the moments of the same values (copied, or converted to
    float64, where the kernel cannot read them as they are)."""
    maps = maps_of(0.0, shape=(2, 40, 40))
    np.testing.assert_array_equal(moments(maps.transpose(0, 2, 1)), moments(np.ascontiguousarray(maps.transpose(0, 2, 1))))
    for view in (maps[:, ::-1], maps[::-1, ::-2], maps[:, :, ::-1]):  # negative and non-unit strides
        assert scaled_error(moments(view), reference(view)).max() < TOL
    counts = np.random.default_rng(1).poisson(3.0, size=(40, 40))
    assert scaled_error(moments(counts), reference(counts.astype(np.float64))).max() < TOL


def test_the_moments_of_each_band_are_those_of_moments_bit_for_bit(kernel):
    """psng.filters.statistics.moments_of_each (the DWT bands' rows, one kernel call per band) gives
    each map's moments exactly as psng.filters.statistics.moments does, for float32 and float64 bands
    of different sizes, a band whose rows are not contiguous and an integer one; a band
    given in another order, the deliberately wrong variant, does not."""
    rng = np.random.default_rng(3)
    bands = [maps_of(1e-2, shape=(1, 64, 64))[0].astype(np.float32), maps_of(0.0, shape=(1, 8, 8))[0], maps_of(0.0, shape=(1, 16, 32))[0].T]
    bands.append(rng.poisson(3.0, size=(4, 4)))
    want = np.array([moments(b) for b in bands])
    np.testing.assert_array_equal(moments_of_each(bands), want)
    assert not np.array_equal(moments_of_each(bands[::-1]), want)


def test_source_map_moments_from_the_occupied_pixels_alone():
    """psng.sky.sources.PointSources.pixel_moments (the empty pixels added analytically) equals the
    moments of the dense pixel map to rounding, with sources sharing pixels and pixels left
    empty; the moments of the occupied pixels alone (the deliberately wrong variant, empty
    pixels forgotten) are far off."""
    from psng.flatsky import FlatPatch
    from psng.sky.counts import power_law
    from psng.sky.sources import draw_point_sources

    patch = FlatPatch(64, 3.0)  # 4096 pixels for ~3500 sources: many shared, many empty
    sources = draw_point_sources(np.random.default_rng(3), power_law(200.0, 2.3, 1e-3, 10.0), patch)
    per_pixel = np.bincount(sources.pixel, minlength=patch.n_pixels)
    assert sources.flux_jy.size > 1000 and per_pixel.max() >= 3 and (per_pixel == 0).sum() > 1000
    for limit in (0.01, 0.1, 1.0, 10.0):
        cut = sources.below(limit)
        dense = cut.pixel_map(patch, 70.0)
        np.testing.assert_allclose(cut.pixel_moments(patch, 70.0), moments(dense), rtol=1e-12)
    occupied = dense[dense != 0].reshape(1, -1)
    assert not np.allclose(moments(occupied), moments(dense), rtol=1e-3, atol=0)  # atol=0: the moments are 1e-8 ... 1e-12
