"""Analytic relations of the paper, section 2 and section 4.2.

Filtered cumulants of Poisson sources (eqs 12-15), their skewness and kurtosis factors (eqs 16-23) and the
counts' cumulants (eqs 26-34); equation numbers count the paper's equations in order.  The equations:
``docs/models.md``, "The analytic relations".
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from psng.filters.wavelets import mhw_real, peak_ratio

__all__ = [
    "c_mn",
    "filter_cumulant_factor",
    "beam_cumulant_factor",
    "mhw_cumulant_factor",
    "skewness_factor",
    "kurtosis_factor",
    "source_pixel_cumulant",
    "powerlaw_k3",
    "powerlaw_k4",
    "PowerLaw",
    "POWERLAW_UNSOLVABLE",
    "powerlaw_from_cumulants",
]


def c_mn(m: int, n: int) -> float:
    """The integral C_mn = int_0^inf psi_n(x)^m x dx of eq. 15, by adaptive quadrature.

    Parameters
    ----------
    m : int
        Order of the cumulant (the power of psi_n).
    n : int
        Order of the wavelet MHWn.

    Returns
    -------
    float
        C_mn (dimensionless), to a relative 1e-13.
    """
    from scipy import integrate  # here, not at the top: most jobs that import this module never integrate (0.3 s)

    value, _ = integrate.quad(lambda x: mhw_real(x, n) ** m * x, 0.0, np.inf, epsabs=0.0, epsrel=1e-13, limit=200)
    return value


def filter_cumulant_factor(m: int, kernel_radial, pixel_rad: float) -> float:
    """The cumulant factor K^f_m / K_m = A_p^(m-1) int phi^m d^2x (eq. 12) of a circular kernel.

    Parameters
    ----------
    m : int
        Order of the cumulant.
    kernel_radial : callable
        phi(r): the kernel (sr^-1) at distance r (rad) from its centre, r a float.
    pixel_rad : float
        Pixel side l (rad); A_p = l^2.

    Returns
    -------
    float
        K^f_m / K_m (dimensionless), for Poisson sources (uncorrelated pixels).
    """
    from scipy import integrate

    integral, _ = integrate.quad(lambda r: kernel_radial(r) ** m * 2.0 * np.pi * r, 0.0, np.inf, epsabs=0.0, epsrel=1e-12, limit=200)
    return pixel_rad ** (2 * (m - 1)) * integral


def beam_cumulant_factor(m: int, pixel_rad: float, gamma_rad: float) -> float:
    """The cumulant factor K^g_m / K_m = (l/gamma)^(2m-2) / (m (2 pi)^(m-1)) of the Gaussian beam (eq. 13).

    Parameters
    ----------
    m : int
        Order of the cumulant.
    pixel_rad : float
        Pixel side l (rad).
    gamma_rad : float
        Beam dispersion gamma (rad).

    Returns
    -------
    float
        K^g_m / K_m (dimensionless).
    """
    return (pixel_rad / gamma_rad) ** (2 * m - 2) / (m * (2.0 * np.pi) ** (m - 1))


def mhw_cumulant_factor(m: int, n: int, scale_rad: float, pixel_rad: float, gamma_rad: float) -> float:
    """The cumulant factor K^w_m / K_m of the beam followed by MHWn at scale R (eq. 14).

    Parameters
    ----------
    m : int
        Order of the cumulant.
    n : int
        Order of the wavelet.
    scale_rad : float
        Wavelet scale R (rad).
    pixel_rad : float
        Pixel side l (rad).
    gamma_rad : float
        Beam dispersion gamma (rad).

    Returns
    -------
    float
        K^w_m / K_m (dimensionless).
    """
    beta = scale_rad / gamma_rad
    return 2.0 * np.pi * (scale_rad / pixel_rad) ** (2 - 2 * m) * c_mn(m, n) / (1.0 + beta**-2) ** ((n + 1) * m - 1)


def _moment_factor(m: int, n: int, beta: float) -> float:
    """(K^w_m / K^g_m) (I_g / I_w)^m / (1 + beta^2): the factor of eqs 18-23, from eqs 7, 13, 14.

    With sigma_w / sigma_g = (I_w / I_g) / lambda (eq. 6), the source contribution
    K^w_m / sigma_w^m equals this factor times (1 + beta^2) lambda^m K^g_m / sigma_g^m.
    The pixel size and gamma cancel; the result is independent of beta.
    """
    pixel, gamma = 1.0, 1.0
    ratio = mhw_cumulant_factor(m, n, beta * gamma, pixel, gamma) / beam_cumulant_factor(m, pixel, gamma)
    return ratio / peak_ratio(n, beta) ** m / (1.0 + beta**2)


def skewness_factor(n: int, beta: float = 1.0) -> float:
    """The skewness factor F3_n of eqs 18-20: s_w = F3_n (1 + beta^2) lambda^3 s_g.

    Parameters
    ----------
    n : int
        Order of the wavelet.
    beta : float, optional
        R / gamma (dimensionless); the factor does not depend on it (default 1).

    Returns
    -------
    float
        F3_n (dimensionless): 4/9, 22/81, 1240/6561 for n = 1, 2, 3.
    """
    return _moment_factor(3, n, beta)


def kurtosis_factor(n: int, beta: float = 1.0) -> float:
    """The kurtosis factor F4_n of eqs 21-23: (k_w - 3) = F4_n (1 + beta^2) lambda^4 (k_g - 3).

    Parameters
    ----------
    n : int
        Order of the wavelet.
    beta : float, optional
        R / gamma (dimensionless); the factor does not depend on it (default 1).

    Returns
    -------
    float
        F4_n (dimensionless): 15/32, 2547/8192, 61731/262144 for n = 1, 2, 3.
    """
    return _moment_factor(4, n, beta)


def source_pixel_cumulant(m: int, counts, s_lim_jy: float, g_sr_per_jy: float, pixel_area_sr: float) -> float:
    """The cumulant K_m of the pixel map of Poisson sources below S_lim (eqs 27, 29 for m = 3, 4).

    K_m = A_p^(1-m) g^m int S^m dn/dS dS, with ``counts`` a :class:`psng.sky.counts.SourceCounts`.

    Parameters
    ----------
    m : int
        Order of the cumulant.
    counts : psng.sky.counts.SourceCounts
        The differential counts dn/dS (Jy^-1 sr^-1).
    s_lim_jy : float
        Flux limit S_lim (Jy): the integral runs from the counts' S_min to S_lim.
    g_sr_per_jy : float
        Flux-to-temperature factor g(x) (sr Jy^-1), :func:`psng.units.flux_to_temperature_factor`.
    pixel_area_sr : float
        Pixel solid angle A_p (sr).

    Returns
    -------
    float
        K_m of the unconvolved pixel map ((Delta T / T)^m).
    """
    return pixel_area_sr ** (1 - m) * g_sr_per_jy**m * counts.moment(float(m), s_lim_jy)


def powerlaw_k3(amplitude, alpha, s_lim_jy, g_sr_per_jy, pixel_area_sr):
    """The K3 of a pixel map for dn/dS = A S^-alpha from 0 to S_lim (eq. 30).

    Parameters
    ----------
    amplitude : float or array_like
        A of dn/dS = A S^-alpha (Jy^(alpha-1) sr^-1).
    alpha : float or array_like
        Slope alpha of the counts (dimensionless), below 4 (eq. 30) or 5 (eq. 31).
    s_lim_jy : float or array_like
        Flux limit S_lim (Jy).
    g_sr_per_jy : float
        Flux-to-temperature factor g(x) (sr Jy^-1), :func:`psng.units.flux_to_temperature_factor`.
    pixel_area_sr : float
        Pixel solid angle A_p (sr).

    Returns
    -------
    float or numpy.ndarray
        K3 = A g^3 S_lim^(4-alpha) / ((4 - alpha) A_p^2) ((Delta T / T)^3).
    """
    return amplitude * g_sr_per_jy**3 * s_lim_jy ** (4 - alpha) / ((4 - alpha) * pixel_area_sr**2)


def powerlaw_k4(amplitude, alpha, s_lim_jy, g_sr_per_jy, pixel_area_sr):
    """The K4 of a pixel map for dn/dS = A S^-alpha from 0 to S_lim (eq. 31).

    Parameters
    ----------
    amplitude : float or array_like
        A of dn/dS = A S^-alpha (Jy^(alpha-1) sr^-1).
    alpha : float or array_like
        Slope alpha of the counts (dimensionless), below 4 (eq. 30) or 5 (eq. 31).
    s_lim_jy : float or array_like
        Flux limit S_lim (Jy).
    g_sr_per_jy : float
        Flux-to-temperature factor g(x) (sr Jy^-1), :func:`psng.units.flux_to_temperature_factor`.
    pixel_area_sr : float
        Pixel solid angle A_p (sr).

    Returns
    -------
    float or numpy.ndarray
        K4 = A g^4 S_lim^(5-alpha) / ((5 - alpha) A_p^3) ((Delta T / T)^4).
    """
    return amplitude * g_sr_per_jy**4 * s_lim_jy ** (5 - alpha) / ((5 - alpha) * pixel_area_sr**3)


class PowerLaw(NamedTuple):
    """alpha and A of eqs 32-34 with, per sample, why they have no solution ('' where they have one)."""

    alpha: np.ndarray
    amplitude: np.ndarray
    reason: np.ndarray


#: Why eqs 32-34 have no power law with finite K3 (:func:`powerlaw_from_cumulants`): a K or S_lim
#: not finite, K3 <= 0, K4 <= 0, or c >= 1 (eq. 34; alpha < 4 needs 0 < c < 1).
POWERLAW_UNSOLVABLE = ("not_finite", "k3<=0", "k4<=0", "c>=1")


def powerlaw_from_cumulants(k3, k4, s_lim_jy, g_sr_per_jy, pixel_area_sr) -> PowerLaw:
    """The power law (alpha, A) of dn/dS = A S^-alpha from the pixel K3 and K4 below S_lim (eqs 32-34).

    c = A_p K4 / (g K3 S_lim) (eq. 34), alpha = (4 - 5c) / (1 - c) (eq. 32) and
    A = (4 - alpha) K3 A_p^2 / (g^3 S_lim^(4-alpha)) (eq. 33): the inverse of eqs 30-31, which
    hold for alpha < 4, that is K3 > 0, K4 > 0 and c < 1.  Outside that domain alpha and A are
    NaN and ``reason`` says why (:data:`POWERLAW_UNSOLVABLE`).

    Parameters
    ----------
    k3 : float or array_like
        K3 of the pixel map ((Delta T / T)^3).
    k4 : float or array_like
        K4 of the pixel map ((Delta T / T)^4).
    s_lim_jy : float or array_like
        Flux limit S_lim (Jy).
    g_sr_per_jy : float
        Flux-to-temperature factor g(x) (sr Jy^-1).
    pixel_area_sr : float
        Pixel solid angle A_p (sr).

    Returns
    -------
    PowerLaw
        ``alpha`` (dimensionless), ``amplitude`` (A, Jy^(alpha-1) sr^-1), NaN outside the
        domain; ``reason`` ('' inside it, else one of :data:`POWERLAW_UNSOLVABLE`).  Scalars
        for scalar inputs.

    Examples
    --------
    >>> from psng.theory import powerlaw_from_cumulants, powerlaw_k3, powerlaw_k4
    >>> k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, 1.0, 1.0), powerlaw_k4(20.0, 2.3, 1.0, 1.0, 1.0)
    >>> law = powerlaw_from_cumulants(k3, k4, 1.0, 1.0, 1.0)
    >>> round(float(law.alpha), 6), round(float(law.amplitude), 6), str(law.reason)
    (2.3, 20.0, '')
    >>> law = powerlaw_from_cumulants(-1e-20, k4, 1.0, 1.0, 1.0)
    >>> float(law.alpha), str(law.reason)
    (nan, 'k3<=0')
    """
    k3, k4, s_lim = np.asarray(k3, dtype=float), np.asarray(k4, dtype=float), np.asarray(s_lim_jy, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        c = pixel_area_sr * k4 / (g_sr_per_jy * k3 * s_lim)  # eq. 34
        alpha = (4.0 - 5.0 * c) / (1.0 - c)  # eq. 32
        amplitude = (4.0 - alpha) * k3 * pixel_area_sr**2 / (g_sr_per_jy**3 * s_lim ** (4.0 - alpha))  # eq. 33
    finite = np.isfinite(k3) & np.isfinite(k4) & np.isfinite(s_lim)
    reason = np.select([~finite, k3 <= 0, k4 <= 0, ~(c < 1)], list(POWERLAW_UNSOLVABLE), default="")
    ok = reason == ""
    return PowerLaw(np.where(ok, alpha, np.nan)[()], np.where(ok, amplitude, np.nan)[()], reason[()])
