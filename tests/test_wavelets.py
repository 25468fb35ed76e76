"""Beam, MHWF and optimal scales (eqs 3-7)."""

import numpy as np
import pytest

from psng.filters.wavelets import beam_sigma_arcmin, beam_transfer, mhw_transfer, peak_ratio
from psng.flatsky import forward, inverse
from psng.labels import MHW_ORDERS, mhw_label
from psng.units import arcmin_to_rad


def test_beam_sigma_eq4():
    # gamma = FWHM / sqrt(8 ln 2): 14' -> 5.945', 9.5' -> 4.034' (exact arithmetic).
    assert beam_sigma_arcmin(14.0) == pytest.approx(5.94525, rel=1e-5)
    assert beam_sigma_arcmin(9.5) == pytest.approx(4.03428, rel=1e-5)


@pytest.mark.parametrize("setup_name", ["setup70", "setup100"])
def test_optimal_scales_maximise_the_amplification(setup_name, request):
    # R_opt is a maximum of lambda (eq. 6): the neighbours R +- 1' of the cumulant fit have
    # lower amplification; MHW2 and MHW3 amplify more than MHW1 at their optimal scales,
    # the result of Gonzalez-Nuevo et al. (2006) that the paper builds on.
    scales = request.getfixturevalue(setup_name)[1].scales
    for n in MHW_ORDERS:
        entry = scales[mhw_label(n)]
        lo, mid, hi = entry["fit_amplification"]
        assert mid > lo and mid > hi
        assert entry["amplification"] > 1.0
    assert scales["mhw2"]["amplification"] > scales["mhw1"]["amplification"]
    assert scales["mhw3"]["amplification"] > scales["mhw1"]["amplification"]


@pytest.mark.parametrize("n", MHW_ORDERS)
def test_filtered_point_source_peak_on_the_grid_is_eq7(patch, n):
    # A point source on the pixel grid, filtered by beam and by beam + MHWn in Fourier
    # space: the ratio of the two peaks is eq. 7.  2 %: the pixel window of a 14' beam
    # on 3' pixels (the continuous transforms are sampled on a discrete grid).
    gamma = float(arcmin_to_rad(beam_sigma_arcmin(14.0)))
    beta = 1.3
    x = np.zeros((patch.npix, patch.npix))
    x[128, 128] = 1.0
    b = beam_transfer(patch.ell, gamma)
    spec = forward(x) * b
    peak_g = inverse(spec, patch.npix)[128, 128]
    peak_w = inverse(spec * mhw_transfer(patch.ell, n, beta * gamma), patch.npix)[128, 128]
    assert peak_w / peak_g == pytest.approx(peak_ratio(n, beta), rel=0.02)
