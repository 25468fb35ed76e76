"""Point sources on the sphere: Poisson sources at uniform random directions, as HEALPix maps.

A source of flux S at n_0 is g S delta(n, n_0) (eq. 28), of harmonic coefficients
g S Y*_lm(n_0) (:func:`point_source_alm`, exact positions); after the beam, the map is
``pixel_averaged``, ``pixel_centres`` or ``binned``: ``docs/models.md``, "Point sources on the
sphere".
"""

from __future__ import annotations

import numpy as np

from psng.sphere.filters import analysis, healpix_geometry, synthesis
from psng.sphere.healpix import lmax_of

__all__ = [
    "MAP_KINDS",
    "uniform_directions",
    "point_source_alm",
    "subpixel_means",
    "richardson",
    "pixel_average",
    "beam_lmax",
    "source_map",
]

#: How a map saw its sources (``docs/models.md``, "Point sources on the sphere").
MAP_KINDS = ("pixel_averaged", "pixel_centres", "binned")

#: Fine pixels per chunk of :func:`pixel_average` (2^23 float64 values: 64 MiB a chunk).
_CHUNK = 1 << 23


def uniform_directions(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` directions uniform on the sphere: colatitude theta = arccos(u), u uniform in
    [-1, 1], and longitude phi uniform in [0, 2 pi), radians, drawn from ``rng``."""
    u = rng.uniform(-1.0, 1.0, size=n)
    phi = rng.uniform(0.0, 2.0 * np.pi, size=n)
    return np.arccos(u), phi


def point_source_alm(
    theta: np.ndarray, phi: np.ndarray, amplitude: np.ndarray, lmax: int, nthreads: int = 1, epsilon: float = 1e-10
) -> np.ndarray:
    """a_lm = sum_i A_i Y*_lm(theta_i, phi_i), l <= lmax (healpy's layout, m >= 0): the sky of
    point sources of amplitudes ``amplitude`` (g S for Delta T / T, sr) at exact positions
    (radians), by ducc0's adjoint non-uniform transform to relative accuracy ``epsilon``."""
    import ducc0

    loc = np.column_stack([theta, phi]).astype(np.float64)
    values = np.asarray(amplitude, dtype=np.float64).reshape(1, -1)
    return ducc0.sht.adjoint_synthesis_general(map=values, loc=loc, lmax=int(lmax), spin=0, epsilon=epsilon, nthreads=nthreads)[0]


def _children_mean(alm: np.ndarray, nside: int, lmax: int, level: int, nthreads: int) -> np.ndarray:
    """The mean over each RING pixel of ``nside`` of the band-limited sky at the centres of its
    4^level nested sub-pixels, synthesised ring by ring in chunks of about :data:`_CHUNK` values."""
    import ducc0

    if level == 0:
        return synthesis(alm, nside, lmax, nthreads)
    fine = nside << level
    geometry = healpix_geometry(fine)
    fine_base, base = ducc0.healpix.Healpix_Base(fine, "RING"), ducc0.healpix.Healpix_Base(nside, "RING")
    npix = 12 * nside * nside
    total = np.zeros(npix)
    alm2 = np.asarray(alm, dtype=np.complex128)[None, :]
    ring_end = np.append(geometry["ringstart"][1:], 12 * fine * fine).astype(np.int64)
    n_rings = geometry["theta"].size
    first = 0
    while first < n_rings:
        start = int(geometry["ringstart"][first])
        last = min(max(int(np.searchsorted(ring_end, start + _CHUNK, side="right")), first + 1), n_rings)
        rings = slice(first, last)
        values = ducc0.sht.synthesis(
            alm=alm2,
            lmax=int(lmax),
            spin=0,
            nthreads=nthreads,
            theta=geometry["theta"][rings],
            phi0=geometry["phi0"][rings],
            nphi=geometry["nphi"][rings],
            ringstart=(geometry["ringstart"][rings] - start).astype(np.uint64),
        )[0]
        parent_nest = fine_base.ring2nest(np.arange(start, int(ring_end[last - 1]), dtype=np.int64), nthreads=nthreads) >> (2 * level)
        total += np.bincount(base.nest2ring(parent_nest, nthreads=nthreads), weights=values, minlength=npix)
        first = last
    return total / 4**level


def subpixel_means(alm: np.ndarray, nside: int, lmax: int, levels=(0, 1, 2), nthreads: int = 1) -> dict:
    """For each k of ``levels``: the RING map of ``nside`` whose pixel p holds the mean of the
    band-limited sky ``alm`` (l <= lmax) at the centres of the 4^k nested sub-pixels of p
    (nside 2^k nside; k = 0: the sky at the pixel centres).  Synthesised in chunks of rings
    (memory: a few hundred MiB at any nside)."""
    return {int(k): _children_mean(alm, nside, lmax, int(k), nthreads) for k in levels}


def richardson(fine: np.ndarray, coarse: np.ndarray) -> np.ndarray:
    """The area mean from the sub-pixel means of levels k (``fine``) and k - 1 (``coarse``):
    fine + (fine - coarse) / 3, the error of a mean over 4^k sub-pixels falling as 4^-k (as in
    :func:`psng.sphere.windows.pixel_window`)."""
    return fine + (fine - coarse) / 3.0


def pixel_average(alm: np.ndarray, nside: int, lmax: int, sub_level: int = 2, nthreads: int = 1) -> np.ndarray:
    """Each RING pixel of ``nside``: the mean over its area of the band-limited sky ``alm``
    (l <= lmax), :func:`richardson` of the :func:`subpixel_means` of levels ``sub_level`` - 1
    and ``sub_level``.  Costs a synthesis at nside 2^k nside and one at 2^(k-1) nside."""
    if sub_level < 1:
        raise ValueError(f"sub_level must be >= 1 (got {sub_level})")
    means = subpixel_means(alm, nside, lmax, (sub_level - 1, sub_level), nthreads)
    return richardson(means[sub_level], means[sub_level - 1])


def beam_lmax(fwhm_arcmin: float, floor: float = 1e-8) -> int:
    """The multipole where the Gaussian beam b_l = exp(-l (l + 1) gamma^2 / 2) falls to
    ``floor``: a sky convolved with the beam is band-limited there to that accuracy."""
    from psng.filters.wavelets import beam_sigma_arcmin
    from psng.units import arcmin_to_rad

    gamma = float(arcmin_to_rad(beam_sigma_arcmin(fwhm_arcmin)))
    return int(np.ceil(np.sqrt(-2.0 * np.log(floor)) / gamma))


def source_map(
    theta: np.ndarray,
    phi: np.ndarray,
    amplitude: np.ndarray,
    nside: int,
    fwhm_arcmin: float,
    kind: str,
    *,
    sub_level: int = 2,
    iterations: int = 0,
    nthreads: int = 1,
    alm: np.ndarray | None = None,
) -> np.ndarray:
    """A RING map of point sources seen through a Gaussian beam, made as ``kind`` says
    (:data:`MAP_KINDS`; ``docs/models.md``, "Point sources on the sphere").

    Parameters
    ----------
    theta, phi : numpy.ndarray
        Source directions, radians (colatitude, longitude).
    amplitude : numpy.ndarray
        g S of each source (sr for a map in Delta T / T: g in sr / Jy, S in Jy).
    nside : int
        The map's nside.
    fwhm_arcmin : float
        Beam FWHM, arcmin.
    kind : str
        ``pixel_averaged``, ``pixel_centres`` or ``binned``.
    sub_level : int
        Sub-pixel level of ``pixel_averaged`` (:func:`pixel_average`).
    iterations : int
        Jacobi iterations of the analysis of a ``binned`` map (0: the quadrature, sources at
        the pixel centres exactly).
    nthreads : int
        Threads of ducc0.
    alm : numpy.ndarray, optional
        :func:`point_source_alm` of the sources (reused across kinds and beams; its lmax
        should reach :func:`beam_lmax`); computed to :func:`beam_lmax` when not given.

    Returns
    -------
    numpy.ndarray
        The map, (12 nside^2,), in the units of ``amplitude`` per sr.
    """
    from psng.sphere.windows import beam_window

    if kind not in MAP_KINDS:
        raise ValueError(f"kind {kind!r} not known (known: {', '.join(MAP_KINDS)})")
    npix = 12 * nside * nside
    if kind == "binned":
        import healpy as hp

        pix = hp.ang2pix(nside, theta, phi)
        binned = np.bincount(pix, weights=amplitude, minlength=npix) / (4.0 * np.pi / npix)
        lmax = lmax_of(nside)
        return synthesis(hp.almxfl(analysis(binned, lmax, iterations, nthreads), beam_window(fwhm_arcmin, lmax)), nside, lmax, nthreads)
    import healpy as hp

    if alm is None:
        alm = point_source_alm(theta, phi, amplitude, beam_lmax(fwhm_arcmin), nthreads)
    lmax = hp.Alm.getlmax(alm.size)
    sky = hp.almxfl(alm, beam_window(fwhm_arcmin, lmax))
    if kind == "pixel_centres":
        return synthesis(sky, nside, lmax, nthreads)
    return pixel_average(sky, nside, lmax, sub_level, nthreads)
