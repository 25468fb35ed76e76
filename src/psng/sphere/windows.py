"""The windows of a HEALPix map in harmonic space: the pixel window w_l and the Gaussian beam b_l.

``healpy.pixwin`` downloads its tables at run time; :func:`pixel_window` computes the window
from the pixelisation itself instead (no network), and is tested against a Monte Carlo of
pixel-averaged skies.
"""

from __future__ import annotations

import numpy as np

from psng.sphere.healpix import lmax_of, pixel_side_arcmin

__all__ = ["pixel_window", "pixel_window_record", "beam_window"]


def pixel_window(nside: int, lmax: int | None = None, sub_level: int = 3, n_sample: int = 16384) -> np.ndarray:
    """The HEALPix pixel window w_l, l = 0..lmax (default 3 nside - 1), from the pixelisation.

    A pixel p averages the sky over its area, so a multipole l of the sky reaches it times
    w_l(p)^2 = (4 pi / (2l + 1)) sum_m |<Y_lm>_p|^2 = <<P_l(cos theta_ij)>>_p, the mean of the
    Legendre polynomial over pairs of points i, j of the pixel (addition theorem).  The points
    are the 4^k sub-pixels of p at nside 2^k nside (equal areas, so their mean is the area
    mean up to O(4^-k)), extrapolated from k = ``sub_level`` - 1 and ``sub_level`` to the
    continuum (Richardson: w^2 = w_k^2 + (w_k^2 - w_(k-1)^2) / 3); the pixels are ``n_sample``
    pixels spread evenly in RING order (so over every ring), and w_l = sqrt(mean_p w_l(p)^2),
    the definition of healpy's tables.  The pair angles are histogrammed finely (10^4 bins up
    to four pixel sides) before the Legendre sums.

    Parameters
    ----------
    nside : int
        The HEALPix resolution.
    lmax : int, optional
        The highest multipole (default 3 nside - 1).
    sub_level : int, optional
        k of the finer sub-pixelisation, nside 2^k nside (default 3; >= 1).
    n_sample : int, optional
        The number of pixels averaged over (default 16384; all where the map has fewer).

    Returns
    -------
    numpy.ndarray
        w_l, l = 0 ... lmax (dimensionless).
    """
    import healpy as hp

    lmax = lmax_of(nside) if lmax is None else int(lmax)
    npix = 12 * nside * nside
    nested = hp.ring2nest(nside, np.unique(np.linspace(0, npix - 1, min(n_sample, npix)).round().astype(np.int64)))
    bins = 10_000
    top = 4.0 * np.radians(pixel_side_arcmin(nside) / 60.0)  # beyond any pixel's diameter
    centres = (np.arange(bins) + 0.5) * top / bins

    def window2(level: int) -> np.ndarray:
        n_sub = 4**level
        counts = np.zeros(bins)
        for p in nested:
            vec = np.array(hp.pix2vec(nside << level, p * n_sub + np.arange(n_sub), nest=True)).T
            theta = np.arccos(np.clip(vec @ vec.T, -1.0, 1.0))
            counts += np.histogram(theta, bins=bins, range=(0.0, top))[0]
        use = counts > 0
        x, w = np.cos(centres[use]), counts[use] / counts.sum()
        out = np.empty(lmax + 1)
        p_prev, p_curr = np.ones_like(x), x.copy()  # P_0, P_1 (Bonnet's recursion, stable for |x| <= 1)
        out[0] = w.sum()
        for ell in range(1, lmax + 1):
            out[ell] = w @ p_curr
            p_prev, p_curr = p_curr, ((2 * ell + 1) * x * p_curr - ell * p_prev) / (ell + 1)
        return out

    fine = window2(sub_level)
    w2 = fine + (fine - window2(sub_level - 1)) / 3.0
    return np.sqrt(np.clip(w2, 0.0, None))


def pixel_window_record(nside: int) -> tuple[np.ndarray, str]:
    """The pixel window of ``nside`` as rule pixel_window writes it, logged.

    :func:`pixel_window`, logged with its time and a few values.

    Parameters
    ----------
    nside : int
        The HEALPix resolution.

    Returns
    -------
    window : numpy.ndarray
        w_l, l = 0 ... 3 nside - 1 (dimensionless).
    header : str
        The file header: what it is.
    """
    import time

    t0 = time.perf_counter()
    window = pixel_window(nside)
    lmax = window.size - 1
    print(f"pixel window of nside {nside}, l = 0..{lmax}, in {time.perf_counter() - t0:.1f} s")
    print(f"w_l at l = nside, 2 nside, 3 nside - 1: {window[nside]:.6f} {window[2 * nside]:.6f} {window[-1]:.6f}")
    return window, f"HEALPix pixel window w_l, nside {nside}, l = 0..{lmax} (psng.sphere.windows.pixel_window)"


def beam_window(fwhm_arcmin: float, lmax: int) -> np.ndarray:
    """The circular Gaussian beam b_l = exp(-l (l + 1) gamma^2 / 2) on the sphere (healpy).

    Parameters
    ----------
    fwhm_arcmin : float
        The beam's FWHM (arcmin); gamma = FWHM / sqrt(8 ln 2).
    lmax : int
        The highest multipole.

    Returns
    -------
    numpy.ndarray
        b_l, l = 0 ... lmax (dimensionless).

    Examples
    --------
    >>> from psng.sphere.windows import beam_window
    >>> b = beam_window(13.0, 2000)
    >>> b.shape, float(b[0]), round(float(b[1000]), 4)
    ((2001,), 1.0, 0.2751)
    """
    import healpy as hp

    return hp.gauss_beam(np.radians(fwhm_arcmin / 60.0), lmax=lmax)
