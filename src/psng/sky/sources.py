"""Extragalactic point sources of a simulated patch: a Poisson draw from a counts model,
uniform positions, each source in the pixel that contains it, Delta T / T = g(x) S / A_p
(eq. 28).  The CMB field itself is :meth:`psng.flatsky.FlatPatch.gaussian_field_spectrum` of the C_l
of :mod:`psng.sky.spectra`.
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
    """The sources of one patch: fluxes (Jy) and flat pixel indices, shared by every flux cut."""

    flux_jy: np.ndarray
    pixel: np.ndarray

    @classmethod
    def with_distinct_pixels(cls, flux_jy: np.ndarray, pixel: np.ndarray, distinct: np.ndarray, which: np.ndarray) -> PointSources:
        """Sources whose :attr:`distinct_pixels` are known already (``distinct``, ``which``: as
        ``np.unique(pixel, return_inverse=True)`` gives them, e.g. stored with the draw)."""
        sources = cls(flux_jy, pixel)
        sources.__dict__["distinct_pixels"] = (distinct, which)  # the cached_property's slot
        return sources

    @functools.cached_property
    def distinct_pixels(self) -> tuple[np.ndarray, np.ndarray]:
        """The sorted distinct pixels that hold sources, and each source's index among them
        (``np.unique`` with ``return_inverse``), computed once per draw."""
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
        """The :meth:`pixel_map` of the sources below ``flux_limit_jy`` at each of
        :attr:`distinct_pixels` (0 where all of a pixel's sources are above it)."""
        distinct, which = self.distinct_pixels
        return self._values(which, distinct.size, patch, frequency_ghz, kept=self.flux_jy <= flux_limit_jy)

    def below(self, flux_limit_jy: float) -> PointSources:
        """The sources left after removing all sources above ``flux_limit_jy`` (their distinct
        pixels carried over, not recomputed, where this draw's are known)."""
        keep = self.flux_jy <= flux_limit_jy
        if self._known_distinct_pixels is None:
            return PointSources(self.flux_jy[keep], self.pixel[keep])
        distinct, which = self._known_distinct_pixels
        occupied = np.zeros(distinct.size, dtype=bool)
        occupied[which[keep]] = True
        renumber = np.cumsum(occupied) - 1  # a kept pixel's place among the occupied ones (sorted, as np.unique)
        return PointSources.with_distinct_pixels(self.flux_jy[keep], self.pixel[keep], distinct[occupied], renumber[which[keep]])

    def pixel_map(self, patch: FlatPatch, frequency_ghz: float) -> np.ndarray:
        """The unconvolved pixel map in Delta T / T (eq. 28 divided by A_p)."""
        if self._known_distinct_pixels is None:  # one bin per pixel
            return self._values(self.pixel, patch.n_pixels, patch, frequency_ghz).reshape(patch.npix, patch.npix)
        distinct, which = self._known_distinct_pixels  # the occupied pixels alone: the same sums
        out = np.zeros(patch.n_pixels)
        out[distinct] = self._values(which, distinct.size, patch, frequency_ghz)
        return out.reshape(patch.npix, patch.npix)

    def pixel_moments(self, patch: FlatPatch, frequency_ghz: float) -> np.ndarray:
        """Central moments mu2, mu3, mu4 of :meth:`pixel_map` (as psng.filters.statistics.moments
        gives them), from its occupied pixels alone: each of the n - k empty pixels adds
        (0 - mean)^p, so this is the exact two-pass computation at O(k) cost, k the number
        of sources (a few thousand against 65536 pixels)."""
        distinct, which = self.distinct_pixels
        values = self._values(which, distinct.size, patch, frequency_ghz)  # the map's occupied pixels
        n = patch.n_pixels
        mean = float(values.sum()) / n
        d = values - mean
        d2 = d * d
        empty = n - values.size
        return np.array([(d2.sum() + empty * mean**2) / n, (d2 @ d - empty * mean**3) / n, (d2 @ d2 + empty * mean**4) / n])


def draw_point_sources(rng: np.random.Generator, counts: SourceCounts, patch: FlatPatch) -> PointSources:
    """Poisson sources from ``counts`` over the patch, uniformly placed, binned to pixels."""
    flux = counts.sample(rng, patch.area_sr)
    pixel = rng.integers(0, patch.n_pixels, size=flux.size)
    return PointSources(flux, pixel)
