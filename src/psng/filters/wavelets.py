"""The instrumental beam (eq. 4), the Mexican Hat Wavelet Family (eqs 1-3, 5) and its optimal scales (eqs 6-7).

Transfer functions act on the half-plane Fourier grid of :class:`psng.flatsky.FlatPatch`.  The
family, its closed forms and the amplification: ``docs/models.md``, "Beam, wavelets and optimal
scales".
"""

from __future__ import annotations

from math import factorial

import numpy as np

from psng.labels import MHW_ORDERS, mhw_label  # the members of the family used by the paper: MHW1, MHW2, MHW3
from psng.units import arcmin_to_rad, rad_to_arcmin

__all__ = [
    "beam_sigma_arcmin",
    "beam_transfer",
    "mhw_transfer",
    "mhw_real",
    "peak_ratio",
    "amplification",
    "maximise_amplification",
    "optimal_scale",
    "mixed_noise_variance",
    "channel_optimal_scales",
]


def beam_sigma_arcmin(fwhm_arcmin: float) -> float:
    """The beam dispersion gamma = FWHM / sqrt(8 ln 2) of a Gaussian beam (eq. 4).

    Parameters
    ----------
    fwhm_arcmin : float or array_like
        Beam full width at half maximum (arcmin).

    Returns
    -------
    float or numpy.ndarray
        gamma (arcmin).

    Examples
    --------
    >>> round(float(beam_sigma_arcmin(14.0)), 4)  # the 70 GHz beam
    5.9453
    """
    return fwhm_arcmin / np.sqrt(8.0 * np.log(2.0))


def beam_transfer(ell: np.ndarray, gamma_rad: float) -> np.ndarray:
    """The Fourier transform of the unit-integral circular Gaussian beam, exp(-l^2 gamma^2 / 2).

    Parameters
    ----------
    ell : numpy.ndarray
        Multipoles |k| (rad^-1), e.g. :attr:`psng.flatsky.FlatPatch.ell`.
    gamma_rad : float
        Beam dispersion gamma (rad), eq. 4.

    Returns
    -------
    numpy.ndarray
        b_l (dimensionless, 1 at l = 0), the shape of ``ell``.
    """
    return np.exp(-0.5 * (ell * gamma_rad) ** 2)


def mhw_transfer(ell: np.ndarray, n: int, scale_rad: float) -> np.ndarray:
    """The MHWn transfer function psi_n^(l R) = (lR)^2n exp(-(lR)^2/2) / (2^n n!) (eqs 3, 5).

    Parameters
    ----------
    ell : numpy.ndarray
        Multipoles |k| (rad^-1), e.g. :attr:`psng.flatsky.FlatPatch.ell`.
    n : int
        Order of the wavelet (1, 2, 3 for MHW1-3).
    scale_rad : float
        Wavelet scale R (rad).

    Returns
    -------
    numpy.ndarray
        psi_n^(l R) (dimensionless, 0 at l = 0), the shape of ``ell``.

    Examples
    --------
    >>> import numpy as np
    >>> [round(float(v), 6) for v in mhw_transfer(np.array([0.0, 1.0, 2.0]), 1, 1.0)]
    [0.0, 0.303265, 0.270671]
    """
    kr2 = (ell * scale_rad) ** 2
    return kr2**n * np.exp(-0.5 * kr2) / (2.0**n * factorial(n))


def mhw_real(x: np.ndarray, n: int) -> np.ndarray:
    """The unit-scale MHWn in real space, psi_n(x) = L_n(x^2/2) exp(-x^2/2) / (2 pi) (eq. 1).

    Parameters
    ----------
    x : numpy.ndarray or float
        Distance from the centre in units of the scale, x = r / R (dimensionless).
    n : int
        Order of the wavelet (0 is the unit Gaussian phi).

    Returns
    -------
    numpy.ndarray
        psi_n(x) (dimensionless: per unit x^2, the kernel Psi_n(r; R) = R^-2 psi_n(r / R) of
        eq. 5 is then per rad^2, i.e. sr^-1 for R in rad).

    Examples
    --------
    >>> round(float(mhw_real(0.0, 1)), 6)  # L_1(0) / (2 pi)
    0.159155
    """
    from scipy import special

    x2h = 0.5 * np.asarray(x, dtype=float) ** 2
    return special.eval_laguerre(n, x2h) * np.exp(-x2h) / (2.0 * np.pi)


def peak_ratio(n: int, beta: float) -> float:
    """The peak ratio I_w / I_g = beta^2n / (1 + beta^2)^(n+1) of eq. 7.

    The peak of a beam-convolved source after MHWn at R = beta gamma, relative to its peak
    after the beam alone.

    Parameters
    ----------
    n : int
        Order of the wavelet.
    beta : float
        R / gamma, the wavelet scale in units of the beam dispersion (dimensionless).

    Returns
    -------
    float
        I_w / I_g (dimensionless).

    Examples
    --------
    >>> peak_ratio(2, 1.0)  # 1 / 2^3
    0.125
    """
    return beta ** (2 * n) / (1.0 + beta**2) ** (n + 1)


def amplification(n: int, scale_rad: float, gamma_rad: float, ell: np.ndarray, background_power: np.ndarray, weight: np.ndarray) -> float:
    """The amplification lambda of eq. 6 for MHWn at scale R on a patch.

    ``background_power`` is the spectrum of the beam-filtered map without sources,
    C_l b_l^2 + N (sr), on the half-plane grid ``ell`` with Hermitian ``weight``;
    sigma_g^2 = sum P and sigma_w^2 = sum P |psi_n^(l R)|^2.

    Parameters
    ----------
    n : int
        Order of the wavelet.
    scale_rad : float
        Wavelet scale R (rad).
    gamma_rad : float
        Beam dispersion gamma (rad).
    ell : numpy.ndarray
        Multipoles |k| of the half-plane grid (rad^-1), :attr:`psng.flatsky.FlatPatch.ell`.
    background_power : numpy.ndarray
        P(k) = C_l b_l^2 + N on that grid ((Delta T / T)^2 sr).
    weight : numpy.ndarray
        Multiplicity of each half-plane mode, :attr:`psng.flatsky.FlatPatch.hermitian_weight`.

    Returns
    -------
    float
        lambda = (I_w / sigma_w) / (I_g / sigma_g) (dimensionless).
    """
    sigma_g2 = np.sum(weight * background_power)
    sigma_w2 = np.sum(weight * background_power * mhw_transfer(ell, n, scale_rad) ** 2)
    return peak_ratio(n, scale_rad / gamma_rad) * np.sqrt(sigma_g2 / sigma_w2)


def maximise_amplification(lam, n: int, beta_range, *, samples: int, tol: float) -> float:
    """The beta = R / gamma that maximises ``lam(beta)``, the amplification of MHWn (eq. 6).

    The maximum is bracketed on a log grid of ``samples`` values of beta in ``beta_range`` and
    refined by Brent's method to ``tol``; the flat (:func:`optimal_scale`) and the sphere's
    (:func:`psng.sphere.filters.optimal_scale`) searches are this one.

    Parameters
    ----------
    lam : callable
        beta -> the amplification lambda at R = beta gamma (dimensionless).
    n : int
        Order of the wavelet (for the message).
    beta_range : tuple of float
        The range (lowest, highest) of beta searched (dimensionless).
    samples : int
        Points of the log grid that brackets the maximum.
    tol : float
        Brent's relative tolerance on beta.

    Returns
    -------
    float
        The beta of the maximum (dimensionless).

    Raises
    ------
    ValueError
        If the amplification peaks at an edge of ``beta_range``.

    Examples
    --------
    >>> round(maximise_amplification(lambda b: -(b - 1.5) ** 2, 2, (0.05, 5.0), samples=60, tol=1e-8), 6)
    1.5
    """
    from scipy import optimize

    betas = np.geomspace(*beta_range, samples)
    values = np.array([lam(b) for b in betas])
    i = int(np.argmax(values))
    if i in (0, betas.size - 1):
        raise ValueError(f"MHW{n}: amplification peaks at the edge of beta range {beta_range}")
    res = optimize.minimize_scalar(lambda b: -lam(b), bracket=(betas[i - 1], betas[i], betas[i + 1]), tol=tol)
    return float(res.x)


def optimal_scale(
    n: int, gamma_arcmin: float, ell: np.ndarray, background_power: np.ndarray, weight: np.ndarray, beta_range=(0.05, 5.0)
) -> dict:
    """The scale R_n that maximises the amplification of MHWn (eq. 6).

    Returns ``scale_arcmin``, ``r_over_gamma`` and ``amplification``.  The maximum is
    bracketed on a log grid of beta = R/gamma in ``beta_range`` and refined by Brent's
    method; a maximum on the edge of the range is an error.

    Parameters
    ----------
    n : int
        Order of the wavelet.
    gamma_arcmin : float
        Beam dispersion gamma (arcmin).
    ell : numpy.ndarray
        Multipoles |k| of the half-plane grid (rad^-1).
    background_power : numpy.ndarray
        P(k) = C_l b_l^2 + N on that grid ((Delta T / T)^2 sr), as in :func:`amplification`.
    weight : numpy.ndarray
        Multiplicity of each half-plane mode.
    beta_range : tuple of float, optional
        The range (lowest, highest) of beta = R / gamma searched (dimensionless); default
        (0.05, 5).

    Returns
    -------
    dict
        ``scale_arcmin``: R_n (arcmin); ``r_over_gamma``: R_n / gamma (dimensionless);
        ``amplification``: lambda at R_n (dimensionless).

    Raises
    ------
    ValueError
        If the amplification peaks at an edge of ``beta_range``.

    Examples
    --------
    A 14' beam on a 128 x 128 patch of 3' pixels, the background a beam-smoothed white
    component plus white noise:

    >>> from psng.flatsky import FlatPatch
    >>> from psng.units import arcmin_to_rad
    >>> patch = FlatPatch(128, 3.0)
    >>> gamma = beam_sigma_arcmin(14.0)
    >>> background = 1e-14 * beam_transfer(patch.ell, float(arcmin_to_rad(gamma))) ** 2 + 1e-16
    >>> best = optimal_scale(2, gamma, patch.ell, background, patch.hermitian_weight)
    >>> {key: round(value, 3) for key, value in best.items()}
    {'scale_arcmin': 6.146, 'r_over_gamma': 1.034, 'amplification': 1.23}
    """
    gamma_rad = float(arcmin_to_rad(gamma_arcmin))

    def lam(beta):
        return amplification(n, beta * gamma_rad, gamma_rad, ell, background_power, weight)

    beta = maximise_amplification(lam, n, beta_range, samples=200, tol=1e-10)
    return {
        "scale_arcmin": float(rad_to_arcmin(beta * gamma_rad)),
        "r_over_gamma": beta,
        "amplification": float(lam(beta)),
    }


def mixed_noise_variance(noise_rms: dict, zone_weights: dict) -> float:
    """The per-pixel noise variance of the zones mixed with ``zone_weights`` (e.g. 2 high : 1 low).

    Parameters
    ----------
    noise_rms : dict
        Zone -> noise rms per pixel (Delta T / T), the channel's ``noise_rms``.
    zone_weights : dict
        Zone -> its weight in the mix (any positive numbers: only their ratios matter).

    Returns
    -------
    float
        The weighted mean of rms^2 over the zones ((Delta T / T)^2 per pixel).

    Raises
    ------
    KeyError
        If a zone of ``zone_weights`` has no rms in ``noise_rms``.

    Examples
    --------
    >>> print(f"{mixed_noise_variance({'deep': 1e-5, 'shallow': 2e-5}, {'deep': 1, 'shallow': 2}):.4g}")
    3e-10
    """
    return sum(zone_weights[z] * noise_rms[z] ** 2 for z in zone_weights) / sum(zone_weights.values())


def channel_optimal_scales(patch, cl, gamma_arcmin: float, noise_variance: float, fit_offsets_arcmin, decimals: int = 2) -> dict:
    """The optimal scales of MHW1-3 for a channel (eqs 6-7), and the scales of the cumulant fit.

    The background is the observed map without sources: C_l b_l^2 + sigma_n^2 A_p (white
    noise of per-pixel variance ``noise_variance``).  R_opt is rounded to ``decimals``
    arcmin (the maximum is flat: the loss of amplification is below 1e-6); the fit scales
    are R_opt + offsets.

    Parameters
    ----------
    patch : psng.flatsky.FlatPatch
        The patch whose Fourier grid the amplification is computed on.
    cl : numpy.ndarray
        CMB C_l for l = 0, 1, ... up to at least the patch's :attr:`~psng.flatsky.FlatPatch.ell_max`
        ((Delta T / T)^2 sr, :func:`psng.sky.spectra.read_cl`).
    gamma_arcmin : float
        Beam dispersion gamma (arcmin).
    noise_variance : float
        White-noise variance per pixel ((Delta T / T)^2), e.g. :func:`mixed_noise_variance`.
    fit_offsets_arcmin : sequence of float
        Offsets of the fit scales from R_opt (arcmin).
    decimals : int, optional
        Decimals of arcmin R_opt and the fit scales are rounded to (default 2).

    Returns
    -------
    dict
        Filter name (``"mhw1"`` ...) -> ``scale_arcmin`` (R_opt, arcmin), ``r_over_gamma``
        (dimensionless), ``amplification`` (lambda at R_opt, dimensionless),
        ``fit_scales_arcmin`` (list, arcmin) and ``fit_amplification`` (list, dimensionless).

    Raises
    ------
    ValueError
        If a fit scale is not positive, if the amplification peaks at an edge of the search
        (:func:`optimal_scale`), or if ``cl`` does not reach the corner of the grid
        (:func:`psng.flatsky.cl_on_grid`).
    """
    from psng.flatsky import cl_on_grid

    gamma_rad = float(arcmin_to_rad(gamma_arcmin))
    background = cl_on_grid(cl, patch.ell) * beam_transfer(patch.ell, gamma_rad) ** 2 + noise_variance * patch.pixel_area_sr
    out = {}
    for n in MHW_ORDERS:
        best = optimal_scale(n, gamma_arcmin, patch.ell, background, patch.hermitian_weight)
        r_opt = round(best["scale_arcmin"], decimals)
        fit = [round(r_opt + off, decimals) for off in fit_offsets_arcmin]
        if min(fit) <= 0:
            raise ValueError(f"MHW{n}: fit scales {fit} arcmin must be > 0 (R_opt = {r_opt})")
        out[mhw_label(n)] = {
            "scale_arcmin": r_opt,
            "r_over_gamma": r_opt / gamma_arcmin,
            "amplification": float(amplification(n, float(arcmin_to_rad(r_opt)), gamma_rad, patch.ell, background, patch.hermitian_weight)),
            "fit_scales_arcmin": fit,
            "fit_amplification": [
                float(amplification(n, float(arcmin_to_rad(r)), gamma_rad, patch.ell, background, patch.hermitian_weight)) for r in fit
            ],
        }
    return out
