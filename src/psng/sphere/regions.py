"""The regions of a full-sky map where the statistics are taken: the kept sky and its superpixels.

The kept sky is the map outside the Galactic mask |b| < ``b_min_deg``; its regions are the
HEALPix pixels of ``region_nside`` wholly inside it, each of (nside / region_nside)^2 pixels, in
one order (:attr:`Regions.order`) whose reshape is the stack of regions for
:func:`psng.filters.statistics.moments`.  Their sizes against the paper's patches:
``docs/models.md``, "The whole sphere".
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from psng.filters.statistics import from_moments, moments
from psng.labels import NOISE_ZONES

__all__ = ["WHOLE_SKY", "WHOLE_SKY_ZONE", "Regions", "region_statistics"]

#: The ``region`` of the rows of the whole kept sky.
WHOLE_SKY = -1
#: The ``zone`` of the rows of the whole kept sky (it holds both noise zones).
WHOLE_SKY_ZONE = "all"


@dataclass(frozen=True)
class Regions:
    """The kept sky of a RING map of ``nside`` and its regions.

    Made by :meth:`build`; the fields are what it computes.

    Parameters
    ----------
    nside : int
        The map's HEALPix resolution (a power of 2).
    region_nside : int
        The resolution whose pixels are the regions (a power of 2, <= nside; 4: 214.9 deg^2
        each).
    b_min_deg : float
        The Galactic mask (deg): pixels with |b| < b_min_deg are not kept.
    order : numpy.ndarray
        Shape (n_kept,), int64: RING indices of the kept pixels, region by region (regions
        in increasing superpixel number, each region's pixels in NESTED order, so every region
        holds the same number of pixels and none overlap), then the kept pixels outside any
        region.
    superpixels : numpy.ndarray
        Shape (n_regions,), int64: the NESTED superpixel number (of ``region_nside``) of each
        region, increasing.
    zones : tuple of str
        The noise zone of each region (``low`` or ``high``: the zone of most of its pixels).

    Examples
    --------
    At b_min = 30 deg, half the sky, with 80 superpixels of nside 4 wholly inside it:

    >>> import numpy as np
    >>> regions = Regions.build(16, 30.0)
    >>> regions.n_regions, regions.region_pixels, round(regions.region_area_deg2, 1)
    (80, 16, 214.9)
    >>> sky = np.random.default_rng(0).standard_normal(12 * 16**2)
    >>> region_statistics(regions.kept(sky), regions).shape  # each region, then the whole kept sky
    (81, 5)
    """

    nside: int
    region_nside: int
    b_min_deg: float
    order: np.ndarray
    superpixels: np.ndarray
    zones: tuple

    @classmethod
    def build(cls, nside: int, b_min_deg: float, region_nside: int = 4, low_zone: np.ndarray | None = None) -> Regions:
        """The regions of a Galactic RING map of ``nside`` outside |b| < ``b_min_deg``.

        Parameters
        ----------
        nside : int
            The map's resolution (a power of 2).
        b_min_deg : float
            Galactic latitude cut (degrees, 0 <= b_min < 90): a pixel is kept if |b| >= b_min
            at its centre.
        region_nside : int, optional
            Resolution of the regions (default 4: 214.9 deg^2 each).
        low_zone : numpy.ndarray, optional
            Bool per RING pixel: in the low-noise zone (None: every region ``high``).

        Returns
        -------
        Regions
            The kept sky, its regions (in increasing superpixel number) and their zones.

        Raises
        ------
        ValueError
            If ``region_nside`` is not a power of 2 at most ``nside`` (a power of 2), no region
            lies wholly in the kept sky, or ``low_zone`` is not one value per pixel.
        """
        import healpy as hp

        nside, region_nside = int(nside), int(region_nside)
        if region_nside < 1 or region_nside & (region_nside - 1) or region_nside > nside or nside & (nside - 1):
            raise ValueError(f"region_nside {region_nside} must be a power of 2 at most nside {nside} (a power of 2)")
        shift = 2 * (int(np.log2(nside)) - int(np.log2(region_nside)))
        npix = 12 * nside * nside
        nest = np.arange(npix, dtype=np.int64)
        ring = hp.nest2ring(nside, nest)
        z = hp.pix2vec(nside, ring)[2]  # Galactic map: z = sin b
        kept_nest = np.abs(z) >= np.sin(np.radians(b_min_deg))
        parent = nest >> shift
        children = 1 << shift
        whole = kept_nest.reshape(-1, children).all(axis=1)
        superpixels = np.flatnonzero(whole)
        if superpixels.size == 0:
            raise ValueError(f"no superpixel of nside {region_nside} lies wholly at |b| >= {b_min_deg} deg")
        in_region = whole[parent]
        order = np.concatenate([ring[in_region], ring[kept_nest & ~in_region]]).astype(np.int32)  # < 2^31 pixels to nside 8192
        if low_zone is None:
            zones = (NOISE_ZONES[0],) * superpixels.size
        else:
            low = np.asarray(low_zone, dtype=bool)
            if low.shape != (npix,):
                raise ValueError(f"low_zone has {low.shape} pixels, the map {npix}")
            share = low[ring[in_region]].reshape(superpixels.size, children).mean(axis=1)
            zones = tuple("low" if s > 0.5 else "high" for s in share)
        return cls(nside, region_nside, float(b_min_deg), order, superpixels, zones)

    @property
    def n_regions(self) -> int:
        """The number of regions."""
        return int(self.superpixels.size)

    @property
    def region_pixels(self) -> int:
        """Pixels per region, (nside / region_nside)^2."""
        return (self.nside // self.region_nside) ** 2

    @property
    def n_kept(self) -> int:
        """Pixels of the kept sky."""
        return int(self.order.size)

    @property
    def kept_fraction(self) -> float:
        """The kept sky's share of the sphere."""
        return self.n_kept / (12.0 * self.nside**2)

    @property
    def region_area_deg2(self) -> float:
        """The area of one region (deg^2)."""
        return float(4.0 * np.pi / (12 * self.region_nside**2) * np.degrees(1.0) ** 2)

    def kept(self, sky: np.ndarray) -> np.ndarray:
        """The kept pixels of a RING map, in :attr:`order` (a copy, float64).

        Parameters
        ----------
        sky : numpy.ndarray
            Shape (..., 12 nside^2): one or more RING maps of ``nside``, in units u (here
            Delta T / T).

        Returns
        -------
        numpy.ndarray
            Shape (..., n_kept), float64, C-contiguous: the kept values, in u.

        Raises
        ------
        ValueError
            If the maps' last axis is not 12 nside^2 pixels.
        """
        sky = np.asarray(sky)
        if sky.shape[-1] != 12 * self.nside**2:
            raise ValueError(f"map of {sky.shape[-1]} pixels, the regions are for nside {self.nside}")
        return np.ascontiguousarray(sky[..., self.order], dtype=np.float64)

    @cached_property
    def kept_rings(self) -> tuple[np.ndarray, np.ndarray]:
        """The rings that hold kept pixels, and where each kept pixel is in a map of those rings.

        A filtered map is needed only at the kept pixels: synthesised on these rings alone
        (:func:`psng.sphere.filters.synthesis` with ``rings``), the map costs the kept rings'
        share of a full-sky synthesis (62 % of the rings, 50 % of the pixels at b_min = 30 deg)
        and gives the same values there.

        Returns
        -------
        rings : numpy.ndarray
            Shape (n_rings_kept,), int64: the RING rings (0 ... 4 nside - 2) holding at least one
            kept pixel, increasing.
        position : numpy.ndarray
            Shape (n_kept,), int32: for each kept pixel, in :attr:`order`, its index in the
            map of those rings (the rings one after the other, each in RING order).
        """
        from psng.sphere.filters import healpix_geometry

        geometry = healpix_geometry(self.nside)
        start = np.asarray(geometry["ringstart"], dtype=np.int64)
        ring_of = np.searchsorted(start, self.order, side="right") - 1
        rings = np.unique(ring_of)
        nphi = np.asarray(geometry["nphi"], dtype=np.int64)[rings]
        new_start = np.zeros(self.nside * 4, dtype=np.int64)
        new_start[rings] = np.concatenate([[0], np.cumsum(nphi[:-1])])
        position = new_start[ring_of] + (self.order - start[ring_of])
        return rings, position.astype(np.int32)  # < 2^31 pixels to nside 8192

    def kept_index(self) -> np.ndarray:
        """Per RING pixel its position in :attr:`order`, or -1 outside the kept sky.

        Returns
        -------
        numpy.ndarray
            Shape (12 nside^2,), int32 (< 2^31 kept pixels at any nside up to 8192): the
            index into :meth:`kept`'s values, -1 where the pixel is not kept.
        """
        index = np.full(12 * self.nside**2, -1, dtype=np.int32)
        index[self.order] = np.arange(self.order.size, dtype=np.int32)
        return index


def region_statistics(kept: np.ndarray, regions: Regions) -> np.ndarray:
    """k2, k3, k4, skewness (eq. 8) and kurtosis (eq. 9) of each region and of the whole kept sky.

    Parameters
    ----------
    kept : numpy.ndarray
        A map's kept values in :attr:`Regions.order` (:meth:`Regions.kept`), in units u
        (here Delta T / T).
    regions : Regions
        The regions.

    Returns
    -------
    numpy.ndarray
        Shape (n_regions + 1, 5): each region in order, then the whole kept sky; the
        columns of :func:`psng.filters.statistics.from_moments` (u^2, u^3, u^4, 1, 1).

    Raises
    ------
    ValueError
        If ``kept`` is not one value per kept pixel of ``regions``.
    """
    kept = np.asarray(kept, dtype=np.float64)
    if kept.shape != (regions.n_kept,):
        raise ValueError(f"{kept.shape} kept values, the regions hold {regions.n_kept}")
    side = regions.nside // regions.region_nside
    stack = kept[: regions.n_regions * side * side].reshape(regions.n_regions, side, side)
    central = np.concatenate([moments(stack), moments(kept.reshape(1, 1, -1))])
    return from_moments(central)
