"""Units and conversions, all in one place.

Maps are in thermodynamic Delta T / T; angles in radians (names ending in ``_arcmin`` are
arcminutes); fluxes in Jy; source counts dn/dS in Jy^-1 sr^-1.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "ARCMIN_RAD",
    "JY_SI",
    "T_CMB_K",
    "arcmin_to_rad",
    "rad_to_arcmin",
    "dimensionless_frequency",
    "flux_to_temperature_factor",
    "jy_to_delta_t_over_t",
]

#: Planck constant (J s), Boltzmann constant (J/K) and speed of light (m/s): exact in the SI since 2019.
H_PLANCK = 6.62607015e-34
K_BOLTZMANN = 1.380649e-23
C_LIGHT = 299792458.0
#: One arcminute in radians.
ARCMIN_RAD = np.pi / (180.0 * 60.0)
#: One jansky in SI units (W m^-2 Hz^-1).
JY_SI = 1e-26
#: CMB monopole temperature (Mather et al. 1999, ApJ 512, 511), the value of the paper's era.
T_CMB_K = 2.725


def arcmin_to_rad(arcmin):
    """Convert an angle from arcminutes to radians.

    Parameters
    ----------
    arcmin : float or array_like
        Angle (arcmin).

    Returns
    -------
    float or numpy.ndarray
        The same angle (rad), as float64 (a numpy scalar for a scalar input).

    Examples
    --------
    >>> round(float(arcmin_to_rad(60.0)), 9)  # one degree
    0.017453293
    """
    return np.asarray(arcmin, dtype=float) * ARCMIN_RAD


def rad_to_arcmin(rad):
    """Convert an angle from radians to arcminutes.

    Parameters
    ----------
    rad : float or array_like
        Angle (rad).

    Returns
    -------
    float or numpy.ndarray
        The same angle (arcmin), as float64 (a numpy scalar for a scalar input).

    Examples
    --------
    >>> round(float(rad_to_arcmin(arcmin_to_rad(14.0))), 9)
    14.0
    """
    return np.asarray(rad, dtype=float) / ARCMIN_RAD


def dimensionless_frequency(frequency_ghz, t_cmb_k=T_CMB_K):
    """The dimensionless frequency x = h nu / (k_B T_CMB), the argument of g(x) (eq. 28).

    Parameters
    ----------
    frequency_ghz : float or array_like
        Observing frequency nu (GHz).
    t_cmb_k : float, optional
        CMB monopole temperature (K); default :data:`T_CMB_K`.

    Returns
    -------
    float or numpy.ndarray
        x (dimensionless).

    Examples
    --------
    >>> [round(float(x), 4) for x in dimensionless_frequency([70.0, 100.0])]
    [1.2328, 1.7612]
    """
    return H_PLANCK * np.asarray(frequency_ghz, dtype=float) * 1e9 / (K_BOLTZMANN * t_cmb_k)


def flux_to_temperature_factor(frequency_ghz, t_cmb_k=T_CMB_K):
    """The flux-to-temperature factor g(x) of eq. 28, in sr Jy^-1.

    g(x) = 2 (h c)^2 / (k_B T)^3 * sinh^2(x/2) / x^4 is 1 / (T dB_nu/dT): a flux density S
    spread over a solid angle Omega gives Delta T / T = g S / Omega.  The SI value
    (m^2 J^-1 = sr per W m^-2 Hz^-1) is converted to sr per Jy.

    Parameters
    ----------
    frequency_ghz : float or array_like
        Observing frequency nu (GHz).
    t_cmb_k : float, optional
        CMB monopole temperature (K); default :data:`T_CMB_K`.

    Returns
    -------
    float or numpy.ndarray
        g(x) (sr Jy^-1, i.e. (Delta T / T) sr per Jy).

    Examples
    --------
    >>> print(f"{flux_to_temperature_factor(70.0):.4g} sr/Jy")
    2.762e-09 sr/Jy
    """
    x = dimensionless_frequency(frequency_ghz, t_cmb_k)
    g_si = 2.0 * (H_PLANCK * C_LIGHT) ** 2 / (K_BOLTZMANN * t_cmb_k) ** 3 * np.sinh(x / 2) ** 2 / x**4
    return g_si * JY_SI


def jy_to_delta_t_over_t(flux_jy, frequency_ghz, solid_angle_sr, t_cmb_k=T_CMB_K):
    """The Delta T / T of a flux density spread evenly over a solid angle (eq. 28 / A_p).

    Parameters
    ----------
    flux_jy : float or array_like
        Flux density S (Jy).
    frequency_ghz : float or array_like
        Observing frequency nu (GHz).
    solid_angle_sr : float or array_like
        Solid angle Omega the flux is spread over (sr), e.g. a pixel's A_p.
    t_cmb_k : float, optional
        CMB monopole temperature (K); default :data:`T_CMB_K`.

    Returns
    -------
    float or numpy.ndarray
        g(x) S / Omega (Delta T / T, dimensionless).

    Examples
    --------
    A 1 Jy source at 70 GHz in one 1.5' x 1.5' pixel:

    >>> print(f"{jy_to_delta_t_over_t(1.0, 70.0, (1.5 * ARCMIN_RAD) ** 2):.4g}")
    0.01451
    """
    return np.asarray(flux_jy, dtype=float) * flux_to_temperature_factor(frequency_ghz, t_cmb_k) / solid_angle_sr
