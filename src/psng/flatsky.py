"""The flat sky patch: pixel grid, Fourier grid and Gaussian random fields on it.

The patch is periodic (a torus), ``npix`` x ``npix`` pixels of ``pixel_arcmin``.  Fourier
transforms use the half-plane layout of a real FFT (``ducc0.fft.r2c`` over both axes):
shape ``(npix, npix // 2 + 1)``.  A wavenumber |k| in rad^-1 is the flat-sky multipole l.

Normalisation: with the unnormalised forward DFT X_k = sum_j x_j exp(-i k.r_j), a stationary
field of power spectrum P(k) (sr) has E|X_k|^2 = N_pix P(k) / A_p, and its variance per pixel
is (1/L^2) sum_k P(k), L^2 = N_pix A_p the patch area.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import ducc0
import numpy as np

from psng.units import arcmin_to_rad

__all__ = ["FlatPatch", "forward", "inverse"]


def forward(maps: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Real-to-complex DFT over the last two axes (unnormalised), in the maps' precision
    (float32 maps give complex64; anything but float32 is taken as float64)."""
    maps = np.asarray(maps)
    dtype = np.float32 if maps.dtype == np.float32 else np.float64
    return ducc0.fft.r2c(np.ascontiguousarray(maps, dtype=dtype), axes=(-2, -1), forward=True, out=out)


def inverse(spectra: np.ndarray, npix: int, out: np.ndarray | None = None, *, scratch_input: bool = False) -> np.ndarray:
    """Complex-to-real inverse DFT over the last two axes, normalised by 1/N_pix.

    ``inverse(forward(x), npix) == x`` to rounding.  Only the Hermitian part of the
    half-plane spectrum enters, as for any real field.  ``scratch_input``: ``spectra`` is
    scratch, which the transform may overwrite (no temporary copy: the same numbers, faster).
    """
    return ducc0.fft.c2r(spectra, axes=(-2, -1), lastsize=npix, forward=False, inorm=2, out=out, allow_overwriting_input=scratch_input)


@dataclass(frozen=True)
class FlatPatch:
    """A square periodic patch of ``npix`` x ``npix`` pixels of ``pixel_arcmin`` arcminutes."""

    npix: int = 256
    pixel_arcmin: float = 3.0

    def __post_init__(self):
        if self.npix < 8 or self.npix % 2:
            raise ValueError(f"npix must be an even integer >= 8, got {self.npix!r}")
        if not self.pixel_arcmin > 0:
            raise ValueError(f"pixel_arcmin must be > 0, got {self.pixel_arcmin!r}")

    @classmethod
    def from_config(cls, block: dict) -> FlatPatch:
        """From the ``patch`` block of the configuration (``npix``, ``pixel_arcmin``)."""
        return cls(int(block["npix"]), float(block["pixel_arcmin"]))

    @property
    def pixel_rad(self) -> float:
        """Pixel side l in radians."""
        return float(arcmin_to_rad(self.pixel_arcmin))

    @property
    def pixel_area_sr(self) -> float:
        """Pixel solid angle A_p = l^2 (sr)."""
        return self.pixel_rad**2

    @property
    def n_pixels(self) -> int:
        return self.npix * self.npix

    @property
    def area_sr(self) -> float:
        """Patch solid angle L^2 (sr); flat-sky approximation."""
        return self.n_pixels * self.pixel_area_sr

    @property
    def side_deg(self) -> float:
        return self.npix * self.pixel_arcmin / 60.0

    @property
    def spectrum_shape(self) -> tuple[int, int]:
        return (self.npix, self.npix // 2 + 1)

    @cached_property
    def ell(self) -> np.ndarray:
        """|k| (rad^-1) on the half-plane grid: the flat-sky multipole of each mode."""
        ky = 2 * np.pi * np.fft.fftfreq(self.npix, d=self.pixel_rad)
        kx = 2 * np.pi * np.fft.rfftfreq(self.npix, d=self.pixel_rad)
        return np.hypot(ky[:, None], kx[None, :])

    @cached_property
    def hermitian_weight(self) -> np.ndarray:
        """Multiplicity of each half-plane mode in the full plane (1 on the kx = 0 and
        Nyquist columns, 2 elsewhere): sum_full f = sum_half w f for |k|-symmetric f."""
        w = np.full(self.spectrum_shape, 2.0)
        w[:, 0] = 1.0
        w[:, -1] = 1.0
        return w

    @property
    def ell_max(self) -> float:
        """Largest |k| on the grid (the corner of the Fourier square)."""
        return float(self.ell.max())

    def variance_of(self, power_sr: np.ndarray) -> float:
        """Expected pixel variance (1/L^2) sum_k P(k) of a field with power ``power_sr`` (sr)
        given on the half-plane grid."""
        return float(np.sum(self.hermitian_weight * power_sr) / self.area_sr)

    def gaussian_field_spectrum(
        self, rng: np.random.Generator, sqrt_power: np.ndarray, out: np.ndarray | None = None, dtype=np.float64
    ) -> np.ndarray:
        """Fourier coefficients of a Gaussian random field with amplitude sqrt(P(k)).

        White noise of unit variance per pixel is transformed and multiplied by
        sqrt(P(k) / A_p); ``sqrt_power`` is sqrt(P) on the half-plane grid (P(0) = 0 gives a
        patch of zero mean).  ``out`` may receive the result.  The white noise is drawn in
        float64 (the same draws in any precision) and transformed in ``dtype``.
        """
        white = rng.standard_normal((self.npix, self.npix)).astype(dtype, copy=False)
        spectrum = forward(white, out=out)
        spectrum *= sqrt_power / np.sqrt(self.pixel_area_sr)
        return spectrum
