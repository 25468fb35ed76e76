"""Extragalactic point sources of a simulated patch, in Delta T / T (eq. 28).

A Poisson draw from a counts model, uniform positions, each source in its pixel at
Delta T / T = g(x) S / A_p; ``docs/models.md``, "Point-source counts".
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from psng.flatsky import FlatPatch
from psng.sky.counts import SourceCounts
from psng.units import flux_to_temperature_factor

__all__ = ["PointSources", "draw_point_sources"]


@dataclass(frozen=True)
class PointSources:
    """The sources of one patch: fluxes (Jy) and flat pixel indices, shared by every flux cut.

    Parameters
    ----------
    flux_jy : numpy.ndarray
        Flux of each source (Jy).
    pixel : numpy.ndarray
        Flat index (row * npix + col) of the pixel that holds each source, the length of
        ``flux_jy``.
    """

    flux_jy: np.ndarray
    pixel: np.ndarray

    @classmethod
    def with_distinct_pixels(cls, flux_jy: np.ndarray, pixel: np.ndarray, distinct: np.ndarray, which: np.ndarray) -> PointSources:
        """Sources whose :attr:`distinct_pixels` are known already (e.g. stored with the draw).

        Parameters
        ----------
        flux_jy : numpy.ndarray
            Flux of each source (Jy).
        pixel : numpy.ndarray
            Flat pixel index of each source.
        distinct : numpy.ndarray
            The sorted distinct pixels of ``pixel``, as ``np.unique(pixel, return_inverse=True)``
            gives them.
        which : numpy.ndarray
            Each source's index in ``distinct`` (the inverse of ``np.unique``).

        Returns
        -------
        PointSources
            The sources, with :attr:`distinct_pixels` set to ``(distinct, which)``.
        """
        sources = cls(flux_jy, pixel)
        sources.__dict__["distinct_pixels"] = (distinct, which)  # the cached_property's slot
        return sources

    @functools.cached_property
    def distinct_pixels(self) -> tuple[np.ndarray, np.ndarray]:
        """The sorted distinct pixels that hold sources, and each source's index among them.

        ``np.unique`` with ``return_inverse``, computed once per draw.
        """
        return np.unique(self.pixel, return_inverse=True)

    @property
    def _known_distinct_pixels(self) -> tuple[np.ndarray, np.ndarray] | None:
        """:attr:`distinct_pixels` where already computed or given, else None (not computed here)."""
        return self.__dict__.get("distinct_pixels")

    def _values(self, which: np.ndarray, n_bins: int, patch: FlatPatch, frequency_ghz: float, kept=None) -> np.ndarray:
        """Delta T / T summed per bin (``which``: each source's bin), of the sources ``kept``
        (all if None): each bin's fluxes added in the sources' order, so any binning of the
        same sources gives the same sums."""
        scale = flux_to_temperature_factor(frequency_ghz) / patch.pixel_area_sr
        if kept is None:
            return scale * np.bincount(which, weights=self.flux_jy, minlength=n_bins)
        return scale * np.bincount(which[kept], weights=self.flux_jy[kept], minlength=n_bins)

    def values_at_distinct_pixels(self, flux_limit_jy: float, patch: FlatPatch, frequency_ghz: float) -> np.ndarray:
        """The :meth:`pixel_map` of the sources below a flux limit, at each of :attr:`distinct_pixels`.

        A pixel all of whose sources are above the limit gets 0.

        Parameters
        ----------
        flux_limit_jy : float
            Flux limit S_lim (Jy): sources with S <= S_lim are kept.
        patch : psng.flatsky.FlatPatch
            The patch (its pixel solid angle A_p, sr).
        frequency_ghz : float
            Observing frequency (GHz), for g(x) (eq. 28).

        Returns
        -------
        numpy.ndarray
            Delta T / T at each distinct pixel (eq. 28 divided by A_p).
        """
        distinct, which = self.distinct_pixels
        return self._values(which, distinct.size, patch, frequency_ghz, kept=self.flux_jy <= flux_limit_jy)

    def below(self, flux_limit_jy: float) -> PointSources:
        """The sources left after removing all sources above a flux limit.

        Their distinct pixels are carried over, not recomputed, where this draw's are known.

        Parameters
        ----------
        flux_limit_jy : float
            Flux limit S_lim (Jy): sources with S <= S_lim are kept.

        Returns
        -------
        PointSources
            The kept sources, in the order drawn.
        """
        keep = self.flux_jy <= flux_limit_jy
        if self._known_distinct_pixels is None:
            return PointSources(self.flux_jy[keep], self.pixel[keep])
        distinct, which = self._known_distinct_pixels
        occupied = np.zeros(distinct.size, dtype=bool)
        occupied[which[keep]] = True
        renumber = np.cumsum(occupied) - 1  # a kept pixel's place among the occupied ones (sorted, as np.unique)
        return PointSources.with_distinct_pixels(self.flux_jy[keep], self.pixel[keep], distinct[occupied], renumber[which[keep]])

    def pixel_map(self, patch: FlatPatch, frequency_ghz: float) -> np.ndarray:
        """The unconvolved pixel map in Delta T / T (eq. 28 divided by A_p).

        Parameters
        ----------
        patch : psng.flatsky.FlatPatch
            The patch (its pixel solid angle A_p, sr).
        frequency_ghz : float
            Observing frequency (GHz), for g(x) (eq. 28).

        Returns
        -------
        numpy.ndarray
            Shape (npix, npix): the sum of g(x) S / A_p of each pixel's sources (Delta T / T).
        """
        if self._known_distinct_pixels is None:  # one bin per pixel
            return self._values(self.pixel, patch.n_pixels, patch, frequency_ghz).reshape(patch.npix, patch.npix)
        distinct, which = self._known_distinct_pixels  # the occupied pixels alone: the same sums
        out = np.zeros(patch.n_pixels)
        out[distinct] = self._values(which, distinct.size, patch, frequency_ghz)
        return out.reshape(patch.npix, patch.npix)

    def pixel_moments(self, patch: FlatPatch, frequency_ghz: float) -> np.ndarray:
        """The central moments mu2, mu3, mu4 of :meth:`pixel_map`, from its occupied pixels alone.

        As :func:`psng.filters.statistics.moments` gives them: each of the n - k empty pixels
        adds (0 - mean)^p, so this is the exact two-pass computation at O(k) cost, k the number
        of sources (a few thousand against 65536 pixels).

        Parameters
        ----------
        patch : psng.flatsky.FlatPatch
            The patch (its pixel solid angle A_p, sr).
        frequency_ghz : float
            Observing frequency (GHz), for g(x) (eq. 28).

        Returns
        -------
        numpy.ndarray
            mu2, mu3, mu4 ((Delta T / T)^2, (Delta T / T)^3, (Delta T / T)^4).
        """
        distinct, which = self.distinct_pixels
        values = self._values(which, distinct.size, patch, frequency_ghz)  # the map's occupied pixels
        n = patch.n_pixels
        mean = float(values.sum()) / n
        d = values - mean
        d2 = d * d
        empty = n - values.size
        return np.array([(d2.sum() + empty * mean**2) / n, (d2 @ d - empty * mean**3) / n, (d2 @ d2 + empty * mean**4) / n])


def draw_point_sources(rng: np.random.Generator, counts: SourceCounts, patch: FlatPatch) -> PointSources:
    """Poisson sources from ``counts`` over the patch, uniformly placed, binned to pixels.

    Parameters
    ----------
    rng : numpy.random.Generator
        The stream of the patch's sources (fluxes first, then pixels).
    counts : psng.sky.counts.SourceCounts
        The counts dn/dS (Jy^-1 sr^-1) the fluxes are drawn from, between S_min and S_max.
    patch : psng.flatsky.FlatPatch
        The patch (its area, sr, and pixels).

    Returns
    -------
    PointSources
        The fluxes (Jy) and pixels of the draw.

    Examples
    --------
    One draw, cut at 0.1 Jy; :meth:`PointSources.pixel_moments` equals the moments of the
    full pixel map:

    >>> import numpy as np
    >>> from psng.filters.statistics import moments
    >>> from psng.flatsky import FlatPatch
    >>> from psng.seeds import stream
    >>> from psng.sky.counts import power_law
    >>> patch = FlatPatch()
    >>> rng = stream(0, "example", "70GHz", "sources", "high", 0)
    >>> sources = draw_point_sources(rng, power_law(30.0, 2.2, 1e-3, 10.0), patch)
    >>> faint = sources.below(0.1)
    >>> sources.flux_jy.size, faint.flux_jy.size
    (4987, 4959)
    >>> bool(np.allclose(faint.pixel_moments(patch, 70.0), moments(faint.pixel_map(patch, 70.0))))
    True
    """
    flux = counts.sample(rng, patch.area_sr)
    pixel = rng.integers(0, patch.n_pixels, size=flux.size)
    return PointSources(flux, pixel)
