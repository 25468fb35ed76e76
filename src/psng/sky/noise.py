"""Instrumental noise of a simulated patch: white Gaussian noise of a per-pixel rms map.

Every noise model is a :class:`NoiseModel` (``rms_map(zone, rng)``: one patch's rms map):
:class:`UniformNoise` (one rms per zone) or the scan's :class:`psng.sky.rms_pool.RmsMapPool`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from psng.flatsky import FlatPatch

__all__ = ["NoiseModel", "UniformNoise", "noise_map"]


class NoiseModel(Protocol):
    """Per-pixel noise rms of a patch in a noise zone."""

    def rms_map(self, zone: str, rng: np.random.Generator) -> np.ndarray:
        """The per-pixel noise rms of one patch of ``zone``.

        Parameters
        ----------
        zone : str
            A noise zone (:data:`psng.labels.NOISE_ZONES`).
        rng : numpy.random.Generator
            The patch's stream, for a model that draws its map (unused by others).

        Returns
        -------
        numpy.ndarray
            Shape (npix, npix): the rms of each pixel (Delta T / T).
        """
        ...

    def mean_rms(self, zone: str) -> float:
        """The mean noise rms per pixel of ``zone``.

        Parameters
        ----------
        zone : str
            A noise zone.

        Returns
        -------
        float
            The rms (Delta T / T).
        """
        ...


@dataclass(frozen=True)
class UniformNoise:
    """The same rms in every pixel of a zone (``rms_by_zone``: zone -> Delta T / T per pixel).

    Parameters
    ----------
    patch : psng.flatsky.FlatPatch
        The patch the rms maps cover.
    rms_by_zone : dict
        Zone -> noise rms per pixel (Delta T / T).

    Examples
    --------
    >>> from psng.flatsky import FlatPatch
    >>> from psng.seeds import stream
    >>> model = UniformNoise(FlatPatch(64), {"high": 3.51e-5, "low": 2.19e-5})
    >>> noise = noise_map(stream(0, "example", "70GHz", "noise", "high", 0), model.rms_map("high"))
    >>> noise.shape, f"{noise.std():.3g}"
    ((64, 64), '3.55e-05')
    """

    patch: FlatPatch
    rms_by_zone: dict

    def rms_map(self, zone: str, rng: np.random.Generator | None = None) -> np.ndarray:
        """The constant rms map of ``zone`` (read-only, shared between calls).

        Parameters
        ----------
        zone : str
            A zone of ``rms_by_zone``.
        rng : numpy.random.Generator, optional
            Unused (the map is not drawn); accepted as :class:`NoiseModel` passes it.

        Returns
        -------
        numpy.ndarray
            Shape (npix, npix), read-only: the zone's rms in every pixel (Delta T / T).

        Raises
        ------
        ValueError
            If ``zone`` is not a key of ``rms_by_zone``.
        """
        if zone not in self.rms_by_zone:
            raise ValueError(f"unknown noise zone {zone!r} (known: {sorted(self.rms_by_zone)})")
        return _constant_map(self.patch.npix, float(self.rms_by_zone[zone]))

    def mean_rms(self, zone: str) -> float:
        """The rms of ``zone``.

        Parameters
        ----------
        zone : str
            A zone of ``rms_by_zone``.

        Returns
        -------
        float
            The rms per pixel (Delta T / T).

        Raises
        ------
        KeyError
            If ``zone`` is not a key of ``rms_by_zone``.
        """
        return float(self.rms_by_zone[zone])


@functools.lru_cache(maxsize=8)
def _constant_map(npix: int, value: float) -> np.ndarray:
    out = np.full((npix, npix), value)
    out.flags.writeable = False
    return out


def noise_map(rng: np.random.Generator, rms_map: np.ndarray) -> np.ndarray:
    """White Gaussian noise with the given per-pixel rms.

    Parameters
    ----------
    rng : numpy.random.Generator
        The patch's noise stream (one standard normal per pixel).
    rms_map : numpy.ndarray
        The rms of each pixel (Delta T / T), e.g. :meth:`NoiseModel.rms_map`.

    Returns
    -------
    numpy.ndarray
        The noise map (Delta T / T), the shape of ``rms_map``.
    """
    return rms_map * rng.standard_normal(rms_map.shape)
