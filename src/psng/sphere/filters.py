"""The Mexican Hat Wavelet Family on the sphere: the MHWn in harmonic space on HEALPix maps,
its optimal scales (eqs 6-7) and the filtered cumulants of point sources (eqs 12-14).

Everything derives from one l-space kernel, :class:`SphereKernel` (filter times window W_l).  The derivation:
``docs/models.md``, "The MHWn on the sphere".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psng.filters.wavelets import maximise_amplification, mhw_transfer
from psng.labels import MHW_ORDERS, mhw_label
from psng.units import arcmin_to_rad

__all__ = [
    "multipole_variable",
    "mhw_window",
    "map_window",
    "white_noise_power",
    "legendre_series",
    "SphereKernel",
    "healpix_geometry",
    "resize_alm",
    "synthesis",
    "analysis",
    "filter_map",
    "optimal_scale",
    "channel_optimal_scales",
]


def multipole_variable(lmax: int) -> np.ndarray:
    """L = sqrt(l (l + 1)) for l = 0 ... lmax, the sphere's wavenumber (L^2: minus the Laplacian's
    eigenvalue), dimensionless."""
    ell = np.arange(int(lmax) + 1, dtype=float)
    return np.sqrt(ell * (ell + 1.0))


def mhw_window(n: int, scale_rad: float, lmax: int) -> np.ndarray:
    """The MHWn on the sphere, f_l = psi_n^(L R) of eqs 3 and 5 at L = sqrt(l (l + 1)).

    Parameters
    ----------
    n : int
        Order of the wavelet (1, 2, 3: MHW1-3; 0 is a Gaussian of dispersion R).
    scale_rad : float
        Scale R, radians.
    lmax : int
        Largest multipole.

    Returns
    -------
    numpy.ndarray
        f_l, l = 0 ... lmax, dimensionless: (L R)^2n exp(-(L R)^2 / 2) / (2^n n!), the
        normalisation of :func:`psng.filters.wavelets.mhw_transfer` (f_0 = 0 for n >= 1).
    """
    return mhw_transfer(multipole_variable(lmax), n, scale_rad)


def map_window(fwhm_arcmin: float, lmax: int, pixel_window: np.ndarray | None = None) -> np.ndarray:
    """W_l, what a map saw of a multipole l of the sky: the Gaussian beam b_l = exp(-l (l + 1) gamma^2 / 2)
    (gamma = FWHM / sqrt(8 ln 2), eq. 4), times the HEALPix pixel window w_l where given
    (:func:`psng.sphere.windows.pixel_window`: a map whose pixels average the sky; None for a map
    that samples the beam-convolved sky at pixel centres).

    Parameters
    ----------
    fwhm_arcmin : float
        Beam FWHM, arcmin.
    lmax : int
        Largest multipole.
    pixel_window : numpy.ndarray, optional
        w_l for l = 0 ... lmax at least.

    Returns
    -------
    numpy.ndarray
        W_l, l = 0 ... lmax, dimensionless.
    """
    from psng.sphere.windows import beam_window

    window = beam_window(fwhm_arcmin, int(lmax))
    if pixel_window is not None:
        if pixel_window.size < lmax + 1:
            raise ValueError(f"pixel window tabulated to l = {pixel_window.size - 1}, lmax is {lmax}")
        window = window * pixel_window[: lmax + 1]
    return window


def white_noise_power(rms: float, pixel_area_sr: float) -> float:
    """N_l = sigma_p^2 A_p (sr), the angular power of white noise of rms ``rms`` (Delta T / T)
    per pixel of area ``pixel_area_sr``: the same for any pixel size when rms x side is fixed
    (an rms per 3' pixel gives the N_l of a HEALPix map of the same depth)."""
    return float(rms) ** 2 * float(pixel_area_sr)


def legendre_series(coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
    """sum_l c_l P_l(x) for l = 0 ... len(c) - 1, by Bonnet's recursion
    (l + 1) P_(l+1) = (2l + 1) x P_l - l P_(l-1), which is stable for |x| <= 1 (the P_l stay
    in [-1, 1]; rounding grows like sqrt(l)).

    Parameters
    ----------
    coefficients : numpy.ndarray
        c_l, l = 0 ... lmax.
    x : numpy.ndarray
        Points in [-1, 1] (cos theta).

    Returns
    -------
    numpy.ndarray
        The series at ``x``, float64, the shape of ``x``.
    """
    c = np.asarray(coefficients, dtype=float)
    x = np.asarray(x, dtype=float)
    out = np.full(x.shape, c[0])
    if c.size == 1:
        return out
    p_prev, p_curr = np.ones_like(x), x.copy()
    out += c[1] * p_curr
    scratch = np.empty_like(x)
    for ell in range(1, c.size - 1):
        np.multiply(p_curr, x, out=scratch)
        scratch *= (2 * ell + 1) / (ell + 1)
        p_prev *= ell / (ell + 1)
        scratch -= p_prev
        p_prev, p_curr, scratch = p_curr, scratch, p_prev
        out += c[ell + 1] * p_curr
    return out


@dataclass(frozen=True)
class SphereKernel:
    """The one l-space kernel of a filtered map: the filter ``filter_l`` (f_l, applied to the
    map) and the map's window ``window_l`` (W_l = b_l w_l: what the map itself saw), l = 0 ... lmax.

    A point source of flux S (Jy) appears in the filtered map (Delta T / T) as g S K(theta),
    K the real-space profile (:meth:`profile`) of k_l = f_l W_l.  Every quantity of the
    filter (the filtered map, the peak, the amplification of eq. 6, the cumulant factors of
    eq. 14) is derived from this object.

    Examples
    --------
    >>> import numpy as np
    >>> from psng.sphere.filters import SphereKernel, map_window
    >>> k = SphereKernel.mhw(2, scale_arcmin=5.0, window_l=map_window(9.5, 3071))
    >>> round(k.scale_arcmin, 2), k.lmax
    (5.0, 3071)

    At a small lmax (fast): the MHW has no mean (int K dOmega = k_0 = 0), and against a red
    background it amplifies a source's peak over its background (eq. 6):

    >>> window = map_window(30.0, 383)
    >>> k = SphereKernel.mhw(2, scale_arcmin=20.0, window_l=window)
    >>> abs(k.cumulant_factor(1)) < 1e-12
    True
    >>> ell = np.arange(384.0)
    >>> background = np.r_[0.0, 1.0 / (ell[1:] * (ell[1:] + 1))] * window**2 + 1e-6
    >>> round(k.amplification(background), 2)
    3.06
    """

    filter_l: np.ndarray
    window_l: np.ndarray
    n: int | None = None
    scale_arcmin: float | None = None

    def __post_init__(self):
        if self.filter_l.shape != self.window_l.shape or self.filter_l.ndim != 1:
            raise ValueError(f"filter_l {self.filter_l.shape} and window_l {self.window_l.shape} must be 1-D of one length")

    @classmethod
    def mhw(cls, n: int, scale_arcmin: float, window_l: np.ndarray) -> SphereKernel:
        """MHWn at scale R (arcmin) on a map of window ``window_l`` (:func:`map_window`), to
        the window's lmax."""
        lmax = window_l.size - 1
        return cls(mhw_window(n, float(arcmin_to_rad(scale_arcmin)), lmax), np.asarray(window_l, dtype=float), n, float(scale_arcmin))

    @classmethod
    def window_only(cls, window_l: np.ndarray) -> SphereKernel:
        """No filter (f_l = 1): the map as it is, the "g" of eq. 6."""
        window_l = np.asarray(window_l, dtype=float)
        return cls(np.ones_like(window_l), window_l)

    @property
    def lmax(self) -> int:
        return self.filter_l.size - 1

    @property
    def k_l(self) -> np.ndarray:
        """k_l = f_l W_l, dimensionless: the response of the filtered map to a multipole of the sky."""
        return self.filter_l * self.window_l

    def _weights(self) -> np.ndarray:
        return (2.0 * np.arange(self.lmax + 1) + 1.0) / (4.0 * np.pi)

    def profile(self, theta_rad: np.ndarray) -> np.ndarray:
        """K(theta) = sum_l (2l + 1) / (4 pi) k_l P_l(cos theta) (sr^-1) at angular distances
        ``theta_rad`` (radians) from the source (:func:`legendre_series`)."""
        return legendre_series(self._weights() * self.k_l, np.cos(np.asarray(theta_rad, dtype=float)))

    @property
    def peak(self) -> float:
        """K(0) = sum_l (2l + 1) / (4 pi) k_l (sr^-1): the source's peak after the filter, per
        unit g S (P_l(1) = 1), the I_w of eqs 6-7."""
        return float(self._weights() @ self.k_l)

    def filtered_variance(self, power_l: np.ndarray) -> float:
        """sigma^2 = sum_l (2l + 1) / (4 pi) f_l^2 P_l of a map of angular power ``power_l``
        (P_l, sr; l = 0 ... lmax at least) after the filter: the sigma_w^2 of eq. 6 (with
        f_l = 1, :meth:`window_only`, the sigma_g^2)."""
        p = np.asarray(power_l, dtype=float)
        if p.size < self.lmax + 1:
            raise ValueError(f"power tabulated to l = {p.size - 1}, the kernel's lmax is {self.lmax}")
        return float(self._weights() @ (self.filter_l**2 * p[: self.lmax + 1]))

    def amplification(self, background_power: np.ndarray) -> float:
        """lambda of eq. 6 on the sphere: (I_w / sigma_w) / (I_g / sigma_g), with I_w = K(0),
        I_g the peak of the map's window alone, sigma^2 of the background ``background_power``
        (P_l = C_l b_l^2 w_l^2 + N_l, sr) with and without the filter."""
        unfiltered = SphereKernel.window_only(self.window_l)
        sigma_w = np.sqrt(self.filtered_variance(background_power))
        sigma_g = np.sqrt(unfiltered.filtered_variance(background_power))
        return float((self.peak / sigma_w) / (unfiltered.peak / sigma_g))

    def quadrature(self, m: int, n_nodes: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Legendre nodes theta (radians) and weights (sr, the 2 pi of the azimuth
        included) that integrate K^m over the sphere exactly: K^m is a polynomial of degree
        m lmax in cos theta, so (m lmax + 1) / 2 nodes (rounded up) suffice; ``n_nodes``
        overrides (convergence checks).  The nodes of ducc0 (their weights near the poles,
        where K is concentrated, are exact to rounding; scipy's roots_legendre loses ~1e-8
        relative there at n ~ 10^3)."""
        import ducc0

        n_nodes = (m * self.lmax) // 2 + 1 if n_nodes is None else int(n_nodes)
        return ducc0.misc.GL_thetas(n_nodes), ducc0.misc.GL_weights(n_nodes, 1)

    def cumulant_factor(self, m: int, n_nodes: int | None = None) -> float:
        """int K^m dOmega = 2 pi int_-1^1 K(x)^m dx (sr^(1-m)): the m-th cumulant of the
        filtered map per unit g^m int S^m dn/dS dS of Poisson sources (the sphere's eq. 12, and
        so its eq. 14 for the MHWn), by Gauss-Legendre quadrature in x = cos theta
        (:meth:`quadrature`: exact for the band-limited K).  m = 1 gives k_0, m = 2 the
        Parseval sum sum_l (2l + 1) / (4 pi) k_l^2."""
        theta, w = self.quadrature(m, n_nodes)
        return float(w @ self.profile(theta) ** m)


# --- harmonic transforms of HEALPix maps (ducc0.sht) ---------------------------------


def healpix_geometry(nside: int) -> dict:
    """The ring geometry of a RING-ordered HEALPix map for ducc0.sht: ``theta``, ``phi0``,
    ``nphi``, ``ringstart``."""
    import ducc0

    return ducc0.healpix.Healpix_Base(int(nside), "RING").sht_info()


def resize_alm(alm: np.ndarray, lmax: int) -> np.ndarray:
    """a_lm (healpy's layout, mmax = lmax) to a new lmax: the entries l <= lmax kept, zeros
    where the new lmax is beyond the old one."""
    import healpy as hp

    old = hp.Alm.getlmax(np.asarray(alm).size)
    ell, m = hp.Alm.getlm(int(lmax))
    out = np.zeros(ell.size, dtype=np.complex128)
    keep = ell <= old
    out[keep] = np.asarray(alm)[hp.Alm.getidx(old, ell[keep], m[keep])]
    return out


def ring_subset(geometry: dict, rings: np.ndarray) -> dict:
    """The ducc0.sht geometry of some rings of a map: their ``theta``, ``phi0``, ``nphi``, and
    ``ringstart`` of a map that holds those rings one after the other, in the order given.

    Parameters
    ----------
    geometry : dict
        A whole map's geometry (:func:`healpix_geometry`).
    rings : numpy.ndarray
        Indices of the rings kept (0 ... n_rings - 1).

    Returns
    -------
    dict
        The same keys, for a map of ``sum(nphi[rings])`` values.
    """
    rings = np.asarray(rings, dtype=np.int64)
    nphi = np.asarray(geometry["nphi"])[rings]
    start = np.concatenate([[0], np.cumsum(nphi[:-1], dtype=np.uint64)]).astype(np.asarray(geometry["ringstart"]).dtype)
    return {"theta": np.asarray(geometry["theta"])[rings], "phi0": np.asarray(geometry["phi0"])[rings], "nphi": nphi, "ringstart": start}


def synthesis(alm: np.ndarray, nside: int, lmax: int, nthreads: int = 1, rings: np.ndarray | None = None) -> np.ndarray:
    """The RING map sum_lm a_lm Y_lm at the pixel centres of ``nside`` (healpy's alm2map),
    from a_lm in healpy's layout (mmax = lmax); lmax may exceed 3 nside - 1 (the band-limited
    function is evaluated exactly at the centres).  With ``rings`` (ring indices, increasing),
    only those rings are evaluated and returned one after the other (:func:`ring_subset`): the
    same values at their pixels, at the cost of those rings alone (the full-sky Monte Carlo
    evaluates only the rings of its kept sky, :attr:`psng.sphere.regions.Regions.kept_rings`)."""
    import ducc0

    geometry = healpix_geometry(nside)
    if rings is not None:
        geometry = ring_subset(geometry, rings)
    out = ducc0.sht.synthesis(alm=np.asarray(alm, dtype=np.complex128)[None, :], lmax=int(lmax), spin=0, nthreads=nthreads, **geometry)
    return out[0]


def analysis(sky: np.ndarray, lmax: int, iterations: int = 3, nthreads: int = 1) -> np.ndarray:
    """a_lm (healpy's layout) of a RING map: the quadrature (4 pi / N_pix) sum_p x_p Y*_lm(p)
    refined by ``iterations`` Jacobi steps a += A^T (x - A a) (healpy's map2alm with its
    default iter=3)."""
    import ducc0

    nside = int(np.sqrt(sky.size / 12))
    geometry = healpix_geometry(nside)
    weight = 4.0 * np.pi / sky.size
    x = np.asarray(sky, dtype=np.float64)[None, :]

    def adjoint(values):
        return ducc0.sht.adjoint_synthesis(map=values, lmax=int(lmax), spin=0, nthreads=nthreads, **geometry) * weight

    alm = adjoint(x)
    for _ in range(int(iterations)):
        residual = x - ducc0.sht.synthesis(alm=alm, lmax=int(lmax), spin=0, nthreads=nthreads, **geometry)
        alm += adjoint(residual)
    return alm[0]


def filter_map(sky: np.ndarray, filters: SphereKernel | list, iterations: int = 3, nthreads: int = 1) -> np.ndarray:
    """The map filtered in harmonic space by each kernel's f_l: one analysis
    (:func:`analysis`, to the kernels' common lmax), then per kernel a_lm f_l and a synthesis at
    the map's nside.

    Parameters
    ----------
    sky : numpy.ndarray
        RING map (any units; the filtered maps are in the same).
    filters : SphereKernel or list of SphereKernel
        Kernels of one lmax (the map's window W_l is not applied: the map already has it).
    iterations : int
        Jacobi iterations of the analysis (healpy's ``iter``).
    nthreads : int
        Threads of ducc0.

    Returns
    -------
    numpy.ndarray
        The filtered map (N_pix,), or (len(filters), N_pix) for a list.
    """
    import healpy as hp

    single = isinstance(filters, SphereKernel)
    kernels = [filters] if single else list(filters)
    lmax = kernels[0].lmax
    if any(k.lmax != lmax for k in kernels):
        raise ValueError("the kernels must share one lmax")
    nside = int(np.sqrt(sky.size / 12))
    alm = analysis(sky, lmax, iterations, nthreads)
    out = np.stack([synthesis(hp.almxfl(alm, k.filter_l), nside, lmax, nthreads) for k in kernels])
    return out[0] if single else out


# --- optimal scales (eqs 6-7) --------------------------------------------------------


def optimal_scale(n: int, window_l: np.ndarray, background_power: np.ndarray, gamma_arcmin: float, beta_range=(0.05, 5.0)) -> dict:
    """The scale R_n (arcmin) that maximises lambda of eq. 6 on the sphere for MHWn on a map of
    window ``window_l`` and background ``background_power`` (P_l, sr, l = 0 ... lmax at least).

    Returns ``scale_arcmin``, ``r_over_gamma`` and ``amplification``; the search is the flat
    one's (:func:`psng.filters.wavelets.maximise_amplification`), on a coarser grid (each
    evaluation is a sum over l): a maximum on the edge of the range is an error.
    """

    def lam(beta):
        return SphereKernel.mhw(n, beta * gamma_arcmin, window_l).amplification(background_power)

    beta = maximise_amplification(lam, n, beta_range, samples=60, tol=1e-8)
    return {"scale_arcmin": beta * gamma_arcmin, "r_over_gamma": beta, "amplification": float(lam(beta))}


def channel_optimal_scales(
    cl: np.ndarray, fwhm_arcmin: float, noise_power_sr: float, lmax: int, pixel_window: np.ndarray | None = None
) -> dict:
    """Optimal scales of MHW1-3 on the sphere for a channel (eqs 6-7).

    Parameters
    ----------
    cl : numpy.ndarray
        CMB C_l, (Delta T / T)^2, l = 0 ... lmax at least.
    fwhm_arcmin : float
        Beam FWHM, arcmin.
    noise_power_sr : float
        N_l of white noise (:func:`white_noise_power`), sr.
    lmax : int
        Largest multipole of the filtering (3 nside - 1 for a HEALPix map).
    pixel_window : numpy.ndarray, optional
        w_l of the map's pixels (None: a map sampled at pixel centres).

    Returns
    -------
    dict
        ``mhw1`` ... ``mhw3``: ``scale_arcmin``, ``r_over_gamma``, ``amplification`` (as
        :func:`optimal_scale`), the background P_l = C_l b_l^2 w_l^2 + N_l.
    """
    from psng.filters.wavelets import beam_sigma_arcmin

    cl = np.asarray(cl, dtype=float)
    if cl.size < lmax + 1:
        raise ValueError(f"C_l tabulated to l = {cl.size - 1}, lmax is {lmax}")
    window = map_window(fwhm_arcmin, lmax, pixel_window)
    background = cl[: lmax + 1] * window**2 + noise_power_sr
    gamma = beam_sigma_arcmin(fwhm_arcmin)
    return {mhw_label(n): optimal_scale(n, window, background, gamma) for n in MHW_ORDERS}
