"""The flat sky patch: pixel grid, Fourier grid and Gaussian random fields on it.

A periodic ``npix`` x ``npix`` patch; Fourier transforms on the half-plane grid of a real FFT
(``ducc0``), where |k| in rad^-1 is the flat-sky multipole l.  The normalisation and the units of
P(k): ``docs/models.md``, "The flat patch".
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import ducc0
import numpy as np

from psng.units import arcmin_to_rad

__all__ = ["FlatPatch", "forward", "inverse", "cl_on_grid"]


def forward(maps: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Real-to-complex DFT over the last two axes, unnormalised, in the maps' precision.

    X_k = sum_j x_j exp(-i k.r_j) on the half-plane grid, shape ``(npix, npix // 2 + 1)``;
    float32 maps give complex64, anything else is taken as float64 (complex128).

    Parameters
    ----------
    maps : numpy.ndarray
        Real maps, shape ``(..., npix, npix)``, in any units (here Delta T / T).
    out : numpy.ndarray, optional
        Complex array of the result's shape and precision to write into.

    Returns
    -------
    numpy.ndarray
        The half-plane spectra, shape ``(..., npix, npix // 2 + 1)``, in the maps' units (a sum
        over pixels: no 1/N_pix).
    """
    maps = np.asarray(maps)
    dtype = np.float32 if maps.dtype == np.float32 else np.float64
    return ducc0.fft.r2c(np.ascontiguousarray(maps, dtype=dtype), axes=(-2, -1), forward=True, out=out)


def inverse(spectra: np.ndarray, npix: int, out: np.ndarray | None = None, *, scratch_input: bool = False) -> np.ndarray:
    """Complex-to-real inverse DFT over the last two axes, normalised by 1/N_pix.

    ``inverse(forward(x), npix) == x`` to rounding.  Only the Hermitian part of the
    half-plane spectrum enters, as for any real field.  ``scratch_input``: ``spectra`` is
    scratch, which the transform may overwrite (no temporary copy: the same numbers, faster).

    Parameters
    ----------
    spectra : numpy.ndarray
        Half-plane spectra, shape ``(..., npix, npix // 2 + 1)``, complex64 or complex128, in
        the units of :func:`forward`'s result.
    npix : int
        The side of the real maps (pixels): the length of the last axis after the transform.
    out : numpy.ndarray, optional
        Real array of shape ``(..., npix, npix)`` to write into.
    scratch_input : bool, optional
        Whether the transform may overwrite ``spectra`` (default False).

    Returns
    -------
    numpy.ndarray
        Real maps, shape ``(..., npix, npix)``, float32 for complex64 spectra, else float64, in
        the units of the maps :func:`forward` was given (Delta T / T).

    Examples
    --------
    >>> import numpy as np
    >>> x = np.arange(64.0 * 64).reshape(64, 64)
    >>> forward(x).shape, bool(np.allclose(inverse(forward(x), 64), x))
    ((64, 33), True)
    """
    return ducc0.fft.c2r(spectra, axes=(-2, -1), lastsize=npix, forward=False, inorm=2, out=out, allow_overwriting_input=scratch_input)


@dataclass(frozen=True)
class FlatPatch:
    """A square periodic patch of ``npix`` x ``npix`` pixels of ``pixel_arcmin`` arcminutes.

    Parameters
    ----------
    npix : int, optional
        Pixels on a side: an even integer >= 8 (default 256, the paper's 12.8 deg patch).
    pixel_arcmin : float, optional
        Pixel side (arcmin), > 0 (default 3).

    Raises
    ------
    ValueError
        If ``npix`` is odd or below 8, or ``pixel_arcmin`` is not positive.

    Examples
    --------
    A Gaussian field of white power P(k) = 1e-12 (Delta T / T)^2 sr (zero at k = 0): its pixel
    variance is :meth:`variance_of` the power, to the scatter of one 64 x 64 patch.

    >>> import numpy as np
    >>> from psng.seeds import stream
    >>> patch = FlatPatch(npix=64, pixel_arcmin=3.0)
    >>> patch.side_deg, patch.spectrum_shape
    (3.2, (64, 33))
    >>> power = np.where(patch.ell > 0, 1e-12, 0.0)
    >>> rng = stream(0, "example", "70GHz", "cmb", "deep", 0)
    >>> field = inverse(patch.gaussian_field_spectrum(rng, np.sqrt(power)), patch.npix)
    >>> print(f"{patch.variance_of(power):.4g} {field.var():.4g}")
    1.313e-06 1.323e-06
    """

    npix: int = 256
    pixel_arcmin: float = 3.0

    def __post_init__(self):
        if self.npix < 8 or self.npix % 2:
            raise ValueError(f"npix must be an even integer >= 8, got {self.npix!r}")
        if not self.pixel_arcmin > 0:
            raise ValueError(f"pixel_arcmin must be > 0, got {self.pixel_arcmin!r}")

    @classmethod
    def from_config(cls, block: dict) -> FlatPatch:
        """The patch of the ``patch`` block of the configuration.

        Parameters
        ----------
        block : dict
            The ``patch`` block (or a slice of it): ``npix`` (pixels) and ``pixel_arcmin``
            (arcmin).

        Returns
        -------
        FlatPatch
            The patch.

        Raises
        ------
        KeyError
            If ``npix`` or ``pixel_arcmin`` is missing.
        ValueError
            If a value is out of range (see :class:`FlatPatch`).
        """
        return cls(int(block["npix"]), float(block["pixel_arcmin"]))

    @property
    def pixel_rad(self) -> float:
        """Pixel side l (rad)."""
        return float(arcmin_to_rad(self.pixel_arcmin))

    @property
    def pixel_area_sr(self) -> float:
        """Pixel solid angle A_p = l^2 (sr)."""
        return self.pixel_rad**2

    @property
    def n_pixels(self) -> int:
        """Number of pixels N_pix = npix^2."""
        return self.npix * self.npix

    @property
    def area_sr(self) -> float:
        """Patch solid angle L^2 (sr); flat-sky approximation."""
        return self.n_pixels * self.pixel_area_sr

    @property
    def side_deg(self) -> float:
        """Patch side L (deg)."""
        return self.npix * self.pixel_arcmin / 60.0

    @property
    def spectrum_shape(self) -> tuple[int, int]:
        """Shape ``(npix, npix // 2 + 1)`` of the half-plane Fourier grid."""
        return (self.npix, self.npix // 2 + 1)

    @cached_property
    def ell(self) -> np.ndarray:
        """|k| (rad^-1) on the half-plane grid: the flat-sky multipole of each mode."""
        ky = 2 * np.pi * np.fft.fftfreq(self.npix, d=self.pixel_rad)
        kx = 2 * np.pi * np.fft.rfftfreq(self.npix, d=self.pixel_rad)
        return np.hypot(ky[:, None], kx[None, :])

    @cached_property
    def hermitian_weight(self) -> np.ndarray:
        """Multiplicity w of each half-plane mode in the full plane (dimensionless).

        1 on the kx = 0 and Nyquist columns, 2 elsewhere: sum_full f = sum_half w f for
        |k|-symmetric f.
        """
        w = np.full(self.spectrum_shape, 2.0)
        w[:, 0] = 1.0
        w[:, -1] = 1.0
        return w

    @property
    def ell_max(self) -> float:
        """Largest |k| on the grid (rad^-1): the corner of the Fourier square."""
        return float(self.ell.max())

    def variance_of(self, power_sr: np.ndarray) -> float:
        """The expected pixel variance (1/L^2) sum_k P(k) of a field of power spectrum P.

        The sum runs over the full plane, from P given on the half-plane grid (weighted by
        :attr:`hermitian_weight`).

        Parameters
        ----------
        power_sr : numpy.ndarray
            P(k) on the half-plane grid, shape :attr:`spectrum_shape`, in the field's units
            squared times sr (a map in Delta T / T: (Delta T / T)^2 sr).

        Returns
        -------
        float
            The variance per pixel, in the field's units squared ((Delta T / T)^2).
        """
        return float(np.sum(self.hermitian_weight * power_sr) / self.area_sr)

    def gaussian_field_spectrum(
        self, rng: np.random.Generator, sqrt_power: np.ndarray, out: np.ndarray | None = None, dtype=np.float64
    ) -> np.ndarray:
        """Fourier coefficients of a Gaussian random field with amplitude sqrt(P(k)).

        White noise of unit variance per pixel is transformed and multiplied by
        sqrt(P(k) / A_p); ``sqrt_power`` is sqrt(P) on the half-plane grid (P(0) = 0 gives a
        patch of zero mean).  ``out`` may receive the result.  The white noise is drawn in
        float64 (the same draws in any precision) and transformed in ``dtype``.

        Parameters
        ----------
        rng : numpy.random.Generator
            The stream the white noise is drawn from (npix^2 standard normals).
        sqrt_power : numpy.ndarray
            sqrt(P(k)) on the half-plane grid, shape :attr:`spectrum_shape`, in the field's
            units times sr^(1/2) (a CMB field: sqrt(C_l) with C_l in (Delta T / T)^2 sr).
        out : numpy.ndarray, optional
            Complex array of shape :attr:`spectrum_shape` and ``dtype``'s precision to write into.
        dtype : numpy dtype, optional
            Precision of the transform: ``numpy.float64`` (default) or ``numpy.float32``.

        Returns
        -------
        numpy.ndarray
            The field's half-plane spectrum, shape :attr:`spectrum_shape` (complex128, or
            complex64 for float32): :func:`inverse` of it is the field in real space (Delta T / T).
        """
        white = rng.standard_normal((self.npix, self.npix)).astype(dtype, copy=False)
        spectrum = forward(white, out=out)
        spectrum *= sqrt_power / np.sqrt(self.pixel_area_sr)
        return spectrum


def cl_on_grid(cl: np.ndarray, ell_grid: np.ndarray) -> np.ndarray:
    """C_l interpolated linearly in l onto the patch's |k| grid; zero at l < 2.

    Raises if the grid reaches beyond the tabulated l: the spectrum must be computed to
    the corner of the Fourier grid (``FlatPatch.ell_max``).

    Parameters
    ----------
    cl : numpy.ndarray
        C_l for l = 0, 1, ... ((Delta T / T)^2 sr).
    ell_grid : numpy.ndarray
        Multipoles |k| (rad^-1), e.g. :attr:`psng.flatsky.FlatPatch.ell`.

    Returns
    -------
    numpy.ndarray
        P(k) = C_|k| on the grid ((Delta T / T)^2 sr), the shape of ``ell_grid``.

    Raises
    ------
    ValueError
        If ``ell_grid`` reaches beyond the last tabulated l.

    Examples
    --------
    >>> import numpy as np
    >>> patch = FlatPatch(npix=64)
    >>> power = cl_on_grid(np.full(6001, 1e-15), patch.ell)
    >>> power.shape, float(power[0, 0]), float(power[0, 1])
    ((64, 33), 0.0, 1e-15)
    """
    lmax = cl.size - 1
    if ell_grid.max() > lmax:
        raise ValueError(f"C_l tabulated to l = {lmax}, the patch grid reaches l = {ell_grid.max():.0f}")
    out = np.interp(ell_grid, np.arange(cl.size), cl)
    out[ell_grid < 2] = 0.0
    return out
