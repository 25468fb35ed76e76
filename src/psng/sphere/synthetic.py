"""A synthetic HEALPix map to try the map chain on (``python -m psng.sphere``): CMB, sources, noise.

Made as a Planck map sees the sky: the null's CMB and noise (:mod:`psng.sphere.null`) and
pixel-averaged Poisson sources.  The model: ``docs/models.md``, "A user's HEALPix map".
"""

from __future__ import annotations

import numpy as np

from psng.sphere.filters import map_window
from psng.sphere.healpix import lmax_of
from psng.sphere.null import observed_cl, source_sky

__all__ = ["synthetic_map"]


def synthetic_map(
    cl: np.ndarray,
    pixel_window: np.ndarray,
    fwhm_arcmin: float,
    frequency_ghz: float,
    nside: int,
    rms: np.ndarray | float,
    seed: int,
    counts=None,
    flux_limit_jy: float | None = None,
    sub_level: int = 2,
    nthreads: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """A map to try the analysis on, made as a Planck map is seen: CMB, pixel-averaged sources, noise.

    The CMB is a Gaussian a_lm of C_l b_l^2 w_l^2 at the pixel centres (the null's,
    :func:`psng.sphere.healpix.null_sky`, with white noise of ``rms`` per pixel); the sources
    (``counts`` below ``flux_limit_jy``, uniform on the sphere) are the means over each pixel of
    the beam-convolved sky (:func:`psng.sphere.null.source_sky`, ``pixel_averaged``).  Streams: ``SeedSequence(seed,
    (synthetic_map, cmb | noise | sources))`` via :func:`psng.seeds.stream`.

    Parameters
    ----------
    cl : numpy.ndarray
        CMB C_l to at least 3 nside - 1 ((Delta T / T)^2 sr).
    pixel_window : numpy.ndarray
        w_l of nside to at least 3 nside - 1.
    fwhm_arcmin : float
        Beam FWHM (arcmin).
    frequency_ghz : float
        The channel's frequency (GHz).
    nside : int
        The map's resolution.
    rms : numpy.ndarray or float
        Noise rms per pixel (Delta T / T).
    seed : int
        The map's seed.
    counts : psng.sky.counts.SourceCounts, optional
        The sources' counts (None: no sources).
    flux_limit_jy : float, optional
        S_lim (Jy), with ``counts``.
    sub_level : int, optional
        Sub-pixel level of the pixel averages (default 2).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    sky : numpy.ndarray
        The map (Delta T / T), RING.
    flux : numpy.ndarray
        The sources' fluxes (Jy; empty without sources).
    """
    from psng.seeds import stream
    from psng.sphere.healpix import null_sky

    lmax = lmax_of(nside)
    key = dict(seed=seed, purpose="synthetic_map", channel="map", zone="map", patch=0)
    window_l = map_window(fwhm_arcmin, lmax, pixel_window)
    sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), observed_cl(cl, window_l), nside, rms)
    if counts is None:
        return sky, np.empty(0)
    sources, flux, _ = source_sky(
        stream(component="sources", **key),
        counts,
        flux_limit_jy,
        frequency_ghz,
        nside,
        fwhm_arcmin=fwhm_arcmin,
        kind="pixel_averaged",
        sub_level=sub_level,
        nthreads=nthreads,
    )
    return sky + sources, flux
