"""HEALPix pixels and Gaussian skies.

Resolution, pixel size, band limit, the channel's noise zones per pixel, and the Gaussian full
skies of a map's null (:func:`null_sky`).

FITS files are :mod:`psng.sphere.fitsio`, the windows :mod:`psng.sphere.windows`, a user's
map's checks :mod:`psng.sphere.checks`, its analysis :mod:`psng.sphere.maps`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "lmax_of",
    "nside_of",
    "pixel_side_arcmin",
    "gaussian_alm",
    "low_zone_map",
    "zone_rms_map",
    "null_sky",
]


def lmax_of(nside: int) -> int:
    """The band limit 3 nside - 1 of a HEALPix map's harmonic transforms (healpy's default).

    Parameters
    ----------
    nside : int
        The HEALPix resolution.

    Returns
    -------
    int
        lmax = 3 nside - 1.

    Examples
    --------
    >>> from psng.sphere.healpix import lmax_of
    >>> lmax_of(1024)
    3071
    """
    return 3 * int(nside) - 1


def nside_of(sky: np.ndarray) -> int:
    """The nside of a full-sky HEALPix array (healpy refuses a size that is none).

    Parameters
    ----------
    sky : array_like
        A full-sky map, 12 nside^2 pixels.

    Returns
    -------
    int
        Its nside.

    Examples
    --------
    >>> import numpy as np
    >>> from psng.sphere.healpix import nside_of
    >>> nside_of(np.zeros(12 * 16**2))
    16
    """
    import healpy as hp

    return int(hp.npix2nside(np.asarray(sky).size))


def pixel_side_arcmin(nside: int) -> float:
    """The side sqrt(4 pi / N_pix) of a HEALPix pixel, arcmin.

    Parameters
    ----------
    nside : int
        The HEALPix resolution.

    Returns
    -------
    float
        The pixel side (arcmin).

    Examples
    --------
    >>> from psng.sphere.healpix import pixel_side_arcmin
    >>> round(pixel_side_arcmin(1024), 2)
    3.44
    """
    return float(np.degrees(np.sqrt(4.0 * np.pi / (12 * nside * nside))) * 60.0)


def gaussian_alm(rng: np.random.Generator, cl: np.ndarray, lmax: int) -> np.ndarray:
    """a_lm of an isotropic Gaussian sky with power ``cl``, in healpy's layout.

    a_l0 real of variance C_l, real and imaginary parts of a_lm (m > 0) each of variance
    C_l / 2.

    Parameters
    ----------
    rng : numpy.random.Generator
        The stream drawn from (two standard normals per a_lm).
    cl : numpy.ndarray
        C_l for l = 0 ... at least lmax ((Delta T / T)^2 sr).
    lmax : int
        The highest multipole.

    Returns
    -------
    numpy.ndarray
        The a_lm, complex, healpy's ``Alm`` layout of ``lmax`` (Delta T / T sr^1/2).
    """
    import healpy as hp

    ell, m = hp.Alm.getlm(lmax)
    sigma = np.sqrt(np.asarray(cl, dtype=float)[: lmax + 1])[ell]
    re = rng.standard_normal(ell.size)
    im = rng.standard_normal(ell.size)
    half = np.where(m == 0, 1.0, np.sqrt(0.5))
    return sigma * half * (re + 1j * np.where(m == 0, 0.0, im))


#: HEALPix pixels rotated to the coarse map at a time by :func:`low_zone_map` (memory only).
_ZONE_BLOCK = 1 << 22


def low_zone_map(coarse_hits_ecliptic: np.ndarray, low_zone_fraction: float, nside: int) -> np.ndarray:
    """The low-noise zone of the coarse hit map as a bool mask of a Galactic map.

    The one definition of the zones on the sphere: the low zone is the ``low_zone_fraction`` of
    the coarse map's pixels with most hits (:func:`psng.sky.scanning.zone_masks`, ecliptic);
    each pixel of the Galactic map belongs to the zone of the coarse pixel that holds its centre
    (rotated from Galactic to ecliptic with healpy's ``Rotator(coord=["G", "E"])``), in blocks of
    :data:`_ZONE_BLOCK` pixels.

    Parameters
    ----------
    coarse_hits_ecliptic : numpy.ndarray
        The coarse hit map (ecliptic, RING; :func:`psng.sky.scanning.coarse_hit_map`).
    low_zone_fraction : float
        The fraction of the coarse map's pixels in the low-noise zone, in [0, 1].
    nside : int
        The HEALPix resolution of the Galactic map.

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,), bool: True in the low-noise zone; Galactic, RING.
    """
    import healpy as hp

    from psng.sky.scanning import zone_masks

    low_coarse = zone_masks(coarse_hits_ecliptic, low_zone_fraction)["low"]
    coarse = hp.npix2nside(coarse_hits_ecliptic.size)
    rotator = hp.Rotator(coord=["G", "E"])
    npix = 12 * nside * nside
    low = np.empty(npix, dtype=bool)
    for start in range(0, npix, _ZONE_BLOCK):
        vec = np.array(hp.pix2vec(nside, np.arange(start, min(start + _ZONE_BLOCK, npix))))
        low[start : start + vec.shape[1]] = low_coarse[hp.vec2pix(coarse, *rotator(vec))]
    return low


def zone_rms_map(hits_ecliptic: np.ndarray, low_zone_fraction: float, noise_rms: dict, nside: int, pixel_arcmin: float) -> np.ndarray:
    """The channel's two noise zones as an rms per HEALPix pixel of a Galactic map.

    The zones of the coarse hit map (:func:`low_zone_map`), each with its mean rms per
    ``pixel_arcmin`` pixel scaled to the HEALPix pixel (white noise: rms x side constant).
    :func:`psng.sphere.noise.rms_map` is the anisotropic version, from the channel's own scan.

    Parameters
    ----------
    hits_ecliptic : numpy.ndarray
        The coarse hit map (ecliptic, RING; :func:`psng.sky.scanning.coarse_hit_map`).
    low_zone_fraction : float
        The fraction of the sky in the low-noise zone.
    noise_rms : dict
        ``"high"`` and ``"low"`` -> the zone's noise rms per ``pixel_arcmin`` pixel
        (Delta T / T).
    nside : int
        The HEALPix resolution of the map.
    pixel_arcmin : float
        The side of the pixel ``noise_rms`` is for (arcmin).

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,): the noise rms per HEALPix pixel (Delta T / T), Galactic, RING.
    """
    low = low_zone_map(hits_ecliptic, low_zone_fraction, nside)
    scale = pixel_arcmin / pixel_side_arcmin(nside)
    return np.where(low, noise_rms["low"], noise_rms["high"]) * scale


def null_sky(
    rng_cmb: np.random.Generator, rng_noise: np.random.Generator, cl_observed: np.ndarray, nside: int, rms: np.ndarray
) -> np.ndarray:
    """One Gaussian full sky as the map saw it: CMB with C_l b_l^2 w_l^2 plus white noise.

    Parameters
    ----------
    rng_cmb : numpy.random.Generator
        The CMB's stream (:func:`gaussian_alm`).
    rng_noise : numpy.random.Generator
        The noise's stream (one standard normal per pixel).
    cl_observed : numpy.ndarray
        C_l b_l^2 w_l^2 for l = 0 ... lmax, its length - 1 ((Delta T / T)^2 sr).
    nside : int
        The HEALPix resolution.
    rms : numpy.ndarray or float
        The noise rms per HEALPix pixel (Delta T / T), RING.

    Returns
    -------
    numpy.ndarray
        The sky (Delta T / T), RING, shape (12 nside^2,).
    """
    import healpy as hp

    lmax = cl_observed.size - 1
    sky = hp.alm2map(gaussian_alm(rng_cmb, cl_observed, lmax), nside, lmax=lmax)
    sky += rms * rng_noise.standard_normal(sky.size)
    return sky
