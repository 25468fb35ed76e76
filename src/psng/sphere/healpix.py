"""HEALPix maps on the sphere: a user's map, its pixel window, its noise, the null's skies.

A user's map (read with its ordering and units), its pixel window, the noise rms per pixel of
the channel's zones, and the Gaussian full skies of the map's null (:func:`null_sky`: the CMB
with C_l b_l^2 w_l^2 at the pixel centres, beam b_l, pixel window w_l of :func:`pixel_window`,
plus noise white per HEALPix pixel).  The analysis itself, on the sphere, is
:mod:`psng.sphere.maps`.  With the configuration, :func:`map_header` checks a ``maps.<name>``
entry's headers and :func:`map_values` whether its map and rms map are physically a CMB map
of the declared units and ordering, from a sample of their pixels.

``healpy.pixwin`` downloads its tables at run time; :func:`pixel_window` computes the window
from the pixelisation itself instead (no network), and is tested against a Monte Carlo of
pixel-averaged skies.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from psng.labels import ConfigError
from psng.units import T_CMB_K, flux_to_temperature_factor

__all__ = [
    "MIN_NSIDE",
    "UNITS",
    "MapFileError",
    "read_header",
    "read_map",
    "to_delta_t_over_t",
    "pixel_window",
    "pixel_window_record",
    "pixel_side_arcmin",
    "nside_of",
    "gaussian_alm",
    "beam_window",
    "low_zone_map",
    "zone_rms_map",
    "null_sky",
    "powerlaw_fluxes",
    "synthetic_sky",
    "write_map",
    "map_header",
    "map_values",
]

#: The coarsest map the analysis takes: HEALPix pixels of <= 6.9', near the paper's 3' scale (the MHW optimum needs the beam resolved).
MIN_NSIDE = 512
#: Units a map (and its rms map) may be in: CMB thermodynamic kelvin, or Delta T / T.
UNITS = ("K_CMB", "dT_T")
#: A HEALPix pixel of the map counts as unobserved if it holds healpy's UNSEEN or NaN.
_UNSEEN = -1.6375e30


class MapFileError(ValueError):
    """A map file that cannot be analysed (not found, not HEALPix): ``path: reason``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    reason : str
        What is wrong with it.
    """

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = path, reason


def read_header(path: str | Path) -> dict:
    """The HEALPix header of a FITS map, read without the data (astropy).

    Parameters
    ----------
    path : str or pathlib.Path
        The FITS file.

    Returns
    -------
    dict
        ``nside`` (int), ``ordering`` (``"RING"`` or ``"NESTED"``), ``coordsys`` (``COORDSYS``,
        upper case; ``"G"`` where absent) and ``explicit`` (bool: an explicit, partial-sky
        index scheme) of the first HEALPix extension.

    Raises
    ------
    MapFileError
        If the file is not found, is not FITS, has no HEALPix extension, or its ordering or
        nside is invalid.
    """
    from astropy.io import fits

    path = Path(path)
    if not path.is_file():
        raise MapFileError(path, "file not found")
    try:
        with fits.open(path, memmap=True) as hdus:
            for hdu in hdus[1:]:
                head = hdu.header
                if str(head.get("PIXTYPE", "")).strip().upper() != "HEALPIX":
                    continue
                nside = int(head.get("NSIDE", 0))
                ordering = str(head.get("ORDERING", "")).strip().upper()
                if ordering not in ("RING", "NESTED"):
                    raise MapFileError(path, f"HEALPix ORDERING {ordering!r} is neither RING nor NESTED")
                if nside < 1 or nside & (nside - 1):
                    raise MapFileError(path, f"HEALPix NSIDE {nside} is not a power of 2")
                explicit = str(head.get("INDXSCHM", "IMPLICIT")).strip().upper() == "EXPLICIT"
                return dict(nside=nside, ordering=ordering, coordsys=str(head.get("COORDSYS", "G")).strip().upper(), explicit=explicit)
    except OSError as err:
        raise MapFileError(path, f"not a FITS file ({err})") from None
    raise MapFileError(path, "no HEALPix extension (no binary table with PIXTYPE = 'HEALPIX')")


def to_delta_t_over_t(values: np.ndarray, units: str) -> np.ndarray:
    """Delta T / T from ``units`` (:data:`UNITS`), T_CMB = :data:`psng.units.T_CMB_K`.

    Parameters
    ----------
    values : numpy.ndarray
        Map values in ``units``.
    units : str
        ``"K_CMB"`` (CMB thermodynamic kelvin) or ``"dT_T"`` (Delta T / T already).

    Returns
    -------
    numpy.ndarray
        The values in Delta T / T (``values`` itself for ``"dT_T"``).

    Raises
    ------
    ValueError
        If ``units`` is not one of :data:`UNITS`.
    """
    if units == "K_CMB":
        return values / T_CMB_K
    if units == "dT_T":
        return values
    raise ValueError(f"units {units!r} not known (known: {', '.join(UNITS)})")


def read_map(path: str | Path, units: str | None = None) -> np.ndarray:
    """The first field of a HEALPix FITS map in RING order, unobserved pixels as NaN.

    A NESTED map is reordered as its header says; unobserved pixels (UNSEEN, NaN) become NaN.

    Parameters
    ----------
    path : str or pathlib.Path
        The FITS file.
    units : str, optional
        The map's units (:data:`UNITS`), converted to Delta T / T; default None: as stored.

    Returns
    -------
    numpy.ndarray
        The map, float64, RING, shape (12 nside^2,): Delta T / T where ``units`` is given.

    Raises
    ------
    MapFileError
        If the file is not a HEALPix FITS map (:func:`read_header`).
    ValueError
        If ``units`` is unknown (:func:`to_delta_t_over_t`).
    """
    import healpy as hp

    read_header(path)
    values = np.asarray(hp.read_map(str(path), field=0, nest=False, dtype=np.float64), dtype=np.float64)
    values = np.where(np.isclose(values, _UNSEEN, rtol=1e-5) | ~np.isfinite(values), np.nan, values)
    return values if units is None else to_delta_t_over_t(values, units)


def nside_of(sky: np.ndarray) -> int:
    """The nside of a full-sky HEALPix array (healpy refuses a size that is none).

    Parameters
    ----------
    sky : array_like
        A full-sky map, 12 nside^2 pixels.

    Returns
    -------
    int
        Its nside.
    """
    import healpy as hp

    return int(hp.npix2nside(np.asarray(sky).size))


def pixel_side_arcmin(nside: int) -> float:
    """The side sqrt(4 pi / N_pix) of a HEALPix pixel, arcmin.

    Parameters
    ----------
    nside : int
        The HEALPix resolution.

    Returns
    -------
    float
        The pixel side (arcmin).
    """
    return float(np.degrees(np.sqrt(4.0 * np.pi / (12 * nside * nside))) * 60.0)


def pixel_window(nside: int, lmax: int | None = None, sub_level: int = 3, n_sample: int = 16384) -> np.ndarray:
    """The HEALPix pixel window w_l, l = 0..lmax (default 3 nside - 1), from the pixelisation.

    A pixel p averages the sky over its area, so a multipole l of the sky reaches it times
    w_l(p)^2 = (4 pi / (2l + 1)) sum_m |<Y_lm>_p|^2 = <<P_l(cos theta_ij)>>_p, the mean of the
    Legendre polynomial over pairs of points i, j of the pixel (addition theorem).  The points
    are the 4^k sub-pixels of p at nside 2^k nside (equal areas, so their mean is the area
    mean up to O(4^-k)), extrapolated from k = ``sub_level`` - 1 and ``sub_level`` to the
    continuum (Richardson: w^2 = w_k^2 + (w_k^2 - w_(k-1)^2) / 3); the pixels are ``n_sample``
    pixels spread evenly in RING order (so over every ring), and w_l = sqrt(mean_p w_l(p)^2),
    the definition of healpy's tables.  The pair angles are histogrammed finely (10^4 bins up
    to four pixel sides) before the Legendre sums.

    Parameters
    ----------
    nside : int
        The HEALPix resolution.
    lmax : int, optional
        The highest multipole (default 3 nside - 1).
    sub_level : int, optional
        k of the finer sub-pixelisation, nside 2^k nside (default 3; >= 1).
    n_sample : int, optional
        The number of pixels averaged over (default 16384; all where the map has fewer).

    Returns
    -------
    numpy.ndarray
        w_l, l = 0 ... lmax (dimensionless).
    """
    import healpy as hp

    lmax = 3 * nside - 1 if lmax is None else int(lmax)
    npix = 12 * nside * nside
    nested = hp.ring2nest(nside, np.unique(np.linspace(0, npix - 1, min(n_sample, npix)).round().astype(np.int64)))
    bins = 10_000
    top = 4.0 * np.radians(pixel_side_arcmin(nside) / 60.0)  # beyond any pixel's diameter
    centres = (np.arange(bins) + 0.5) * top / bins

    def window2(level: int) -> np.ndarray:
        n_sub = 4**level
        counts = np.zeros(bins)
        for p in nested:
            vec = np.array(hp.pix2vec(nside << level, p * n_sub + np.arange(n_sub), nest=True)).T
            theta = np.arccos(np.clip(vec @ vec.T, -1.0, 1.0))
            counts += np.histogram(theta, bins=bins, range=(0.0, top))[0]
        use = counts > 0
        x, w = np.cos(centres[use]), counts[use] / counts.sum()
        out = np.empty(lmax + 1)
        p_prev, p_curr = np.ones_like(x), x.copy()  # P_0, P_1 (Bonnet's recursion, stable for |x| <= 1)
        out[0] = w.sum()
        for ell in range(1, lmax + 1):
            out[ell] = w @ p_curr
            p_prev, p_curr = p_curr, ((2 * ell + 1) * x * p_curr - ell * p_prev) / (ell + 1)
        return out

    fine = window2(sub_level)
    w2 = fine + (fine - window2(sub_level - 1)) / 3.0
    return np.sqrt(np.clip(w2, 0.0, None))


def pixel_window_record(nside: int) -> tuple[np.ndarray, str]:
    """The pixel window of ``nside`` as rule pixel_window writes it, logged.

    :func:`pixel_window`, logged with its time and a few values.

    Parameters
    ----------
    nside : int
        The HEALPix resolution.

    Returns
    -------
    window : numpy.ndarray
        w_l, l = 0 ... 3 nside - 1 (dimensionless).
    header : str
        The file header: what it is.
    """
    import time

    t0 = time.perf_counter()
    window = pixel_window(nside)
    lmax = window.size - 1
    print(f"pixel window of nside {nside}, l = 0..{lmax}, in {time.perf_counter() - t0:.1f} s")
    print(f"w_l at l = nside, 2 nside, 3 nside - 1: {window[nside]:.6f} {window[2 * nside]:.6f} {window[-1]:.6f}")
    return window, f"HEALPix pixel window w_l, nside {nside}, l = 0..{lmax} (psng.sphere.healpix.pixel_window)"


def beam_window(fwhm_arcmin: float, lmax: int) -> np.ndarray:
    """The circular Gaussian beam b_l = exp(-l (l + 1) gamma^2 / 2) on the sphere (healpy).

    Parameters
    ----------
    fwhm_arcmin : float
        The beam's FWHM (arcmin); gamma = FWHM / sqrt(8 ln 2).
    lmax : int
        The highest multipole.

    Returns
    -------
    numpy.ndarray
        b_l, l = 0 ... lmax (dimensionless).
    """
    import healpy as hp

    return hp.gauss_beam(np.radians(fwhm_arcmin / 60.0), lmax=lmax)


def gaussian_alm(rng: np.random.Generator, cl: np.ndarray, lmax: int) -> np.ndarray:
    """a_lm of an isotropic Gaussian sky with power ``cl``, in healpy's layout.

    a_l0 real of variance C_l, real and imaginary parts of a_lm (m > 0) each of variance
    C_l / 2.

    Parameters
    ----------
    rng : numpy.random.Generator
        The stream drawn from (two standard normals per a_lm).
    cl : numpy.ndarray
        C_l for l = 0 ... at least lmax ((Delta T / T)^2 sr).
    lmax : int
        The highest multipole.

    Returns
    -------
    numpy.ndarray
        The a_lm, complex, healpy's ``Alm`` layout of ``lmax`` (Delta T / T sr^1/2).
    """
    import healpy as hp

    ell, m = hp.Alm.getlm(lmax)
    sigma = np.sqrt(np.asarray(cl, dtype=float)[: lmax + 1])[ell]
    re = rng.standard_normal(ell.size)
    im = rng.standard_normal(ell.size)
    half = np.where(m == 0, 1.0, np.sqrt(0.5))
    return sigma * half * (re + 1j * np.where(m == 0, 0.0, im))


#: HEALPix pixels rotated to the coarse map at a time by :func:`low_zone_map` (memory only).
_ZONE_BLOCK = 1 << 22


def low_zone_map(coarse_hits_ecliptic: np.ndarray, low_zone_fraction: float, nside: int) -> np.ndarray:
    """The low-noise zone of the coarse hit map as a bool mask of a Galactic map.

    The one definition of the zones on the sphere: the low zone is the ``low_zone_fraction`` of
    the coarse map's pixels with most hits (:func:`psng.sky.scanning.zone_masks`, ecliptic);
    each pixel of the Galactic map belongs to the zone of the coarse pixel that holds its centre
    (rotated from Galactic to ecliptic with healpy's ``Rotator(coord=["G", "E"])``), in blocks of
    :data:`_ZONE_BLOCK` pixels.

    Parameters
    ----------
    coarse_hits_ecliptic : numpy.ndarray
        The coarse hit map (ecliptic, RING; :func:`psng.sky.scanning.coarse_hit_map`).
    low_zone_fraction : float
        The fraction of the coarse map's pixels in the low-noise zone, in [0, 1].
    nside : int
        The HEALPix resolution of the Galactic map.

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,), bool: True in the low-noise zone; Galactic, RING.
    """
    import healpy as hp

    from psng.sky.scanning import zone_masks

    low_coarse = zone_masks(coarse_hits_ecliptic, low_zone_fraction)["low"]
    coarse = hp.npix2nside(coarse_hits_ecliptic.size)
    rotator = hp.Rotator(coord=["G", "E"])
    npix = 12 * nside * nside
    low = np.empty(npix, dtype=bool)
    for start in range(0, npix, _ZONE_BLOCK):
        vec = np.array(hp.pix2vec(nside, np.arange(start, min(start + _ZONE_BLOCK, npix))))
        low[start : start + vec.shape[1]] = low_coarse[hp.vec2pix(coarse, *rotator(vec))]
    return low


def zone_rms_map(hits_ecliptic: np.ndarray, low_zone_fraction: float, noise_rms: dict, nside: int, pixel_arcmin: float) -> np.ndarray:
    """The channel's two noise zones as an rms per HEALPix pixel of a Galactic map.

    The zones of the coarse hit map (:func:`low_zone_map`), each with its mean rms per
    ``pixel_arcmin`` pixel scaled to the HEALPix pixel (white noise: rms x side constant).
    :func:`psng.sphere.noise.rms_map` is the anisotropic version, from the channel's own scan.

    Parameters
    ----------
    hits_ecliptic : numpy.ndarray
        The coarse hit map (ecliptic, RING; :func:`psng.sky.scanning.coarse_hit_map`).
    low_zone_fraction : float
        The fraction of the sky in the low-noise zone.
    noise_rms : dict
        ``"high"`` and ``"low"`` -> the zone's noise rms per ``pixel_arcmin`` pixel
        (Delta T / T).
    nside : int
        The HEALPix resolution of the map.
    pixel_arcmin : float
        The side of the pixel ``noise_rms`` is for (arcmin).

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,): the noise rms per HEALPix pixel (Delta T / T), Galactic, RING.
    """
    low = low_zone_map(hits_ecliptic, low_zone_fraction, nside)
    scale = pixel_arcmin / pixel_side_arcmin(nside)
    return np.where(low, noise_rms["low"], noise_rms["high"]) * scale


def null_sky(
    rng_cmb: np.random.Generator, rng_noise: np.random.Generator, cl_observed: np.ndarray, nside: int, rms: np.ndarray
) -> np.ndarray:
    """One Gaussian full sky as the map saw it: CMB with C_l b_l^2 w_l^2 plus white noise.

    Parameters
    ----------
    rng_cmb : numpy.random.Generator
        The CMB's stream (:func:`gaussian_alm`).
    rng_noise : numpy.random.Generator
        The noise's stream (one standard normal per pixel).
    cl_observed : numpy.ndarray
        C_l b_l^2 w_l^2 for l = 0 ... lmax, its length - 1 ((Delta T / T)^2 sr).
    nside : int
        The HEALPix resolution.
    rms : numpy.ndarray or float
        The noise rms per HEALPix pixel (Delta T / T), RING.

    Returns
    -------
    numpy.ndarray
        The sky (Delta T / T), RING, shape (12 nside^2,).
    """
    import healpy as hp

    lmax = cl_observed.size - 1
    sky = hp.alm2map(gaussian_alm(rng_cmb, cl_observed, lmax), nside, lmax=lmax)
    sky += rms * rng_noise.standard_normal(sky.size)
    return sky


def powerlaw_fluxes(
    rng: np.random.Generator, amplitude: float, alpha: float, s_min: float, s_max: float, solid_angle_sr: float
) -> np.ndarray:
    """Poisson fluxes of dn/dS = A S^-alpha between s_min and s_max over a solid angle (inverse CDF).

    Parameters
    ----------
    rng : numpy.random.Generator
        The stream (one Poisson number, then one uniform number per source).
    amplitude : float
        A (Jy^(alpha-1) sr^-1).
    alpha : float
        The slope (dimensionless), != 1.
    s_min, s_max : float
        The flux range (Jy).
    solid_angle_sr : float
        The solid angle (sr).

    Returns
    -------
    numpy.ndarray
        The fluxes S (Jy), one per source.
    """
    expected = amplitude / (alpha - 1.0) * (s_min ** (1 - alpha) - s_max ** (1 - alpha)) * solid_angle_sr
    u = rng.uniform(size=rng.poisson(expected))
    return (s_min ** (1 - alpha) - u * (s_min ** (1 - alpha) - s_max ** (1 - alpha))) ** (1.0 / (1 - alpha))


def synthetic_sky(cl, window, fwhm_arcmin, frequency_ghz, nside, seed, *, rms_per_3arcmin, powerlaw=None) -> tuple[np.ndarray, int]:
    """A HEALPix map to try the analysis on, and its number of sources.

    CMB with C_l b_l^2 w_l^2, point sources of dn/dS = A S^-alpha injected at pixel centres
    before the beam, and white noise per 3' pixel (scaled to the HEALPix pixel).

    Parameters
    ----------
    cl : numpy.ndarray
        The CMB C_l for l = 0 ... at least 3 nside - 1 ((Delta T / T)^2 sr).
    window : numpy.ndarray
        The pixel window w_l (:func:`pixel_window`), to at least 3 nside - 1.
    fwhm_arcmin : float
        The beam's FWHM (arcmin).
    frequency_ghz : float
        The channel's frequency (GHz), for the sources' Delta T / T.
    nside : int
        The HEALPix resolution.
    seed : int
        The seed of ``numpy.random.default_rng``, the one stream of the map.
    rms_per_3arcmin : float
        The noise rms per 3' pixel (Delta T / T).
    powerlaw : tuple of float, optional
        (A in Jy^(alpha-1) sr^-1, alpha, s_min in Jy, s_lim in Jy) of the sources; default None:
        no sources.

    Returns
    -------
    sky : numpy.ndarray
        The map (Delta T / T), RING, shape (12 nside^2,).
    n_sources : int
        The number of sources injected.
    """
    import healpy as hp

    rng = np.random.default_rng(seed)
    lmax = 3 * nside - 1
    beam = beam_window(fwhm_arcmin, lmax)
    alm = gaussian_alm(rng, cl[: lmax + 1] * (beam * window[: lmax + 1]) ** 2, lmax)
    n_sources = 0
    if powerlaw is not None:
        amplitude, alpha, s_min, s_lim = powerlaw
        flux = powerlaw_fluxes(rng, amplitude, alpha, s_min, s_lim, 4 * np.pi)
        n_sources = flux.size
        npix = 12 * nside * nside
        pix = rng.integers(0, npix, size=flux.size)
        sources = np.bincount(pix, weights=flux, minlength=npix) * flux_to_temperature_factor(frequency_ghz) / (4 * np.pi / npix)
        alm += hp.almxfl(hp.map2alm(sources, lmax=lmax, iter=1), beam)
    sky = hp.alm2map(alm, nside, lmax=lmax)
    sky += rms_per_3arcmin * 3.0 / pixel_side_arcmin(nside) * rng.standard_normal(sky.size)
    return sky, n_sources


def write_map(path, sky: np.ndarray, *, units: str = "K_CMB", nest: bool = False):
    """Write a Delta T / T RING map as a Galactic HEALPix FITS file in ``units`` and ordering.

    Parameters
    ----------
    path : str or pathlib.Path
        The file written (its directory created; an existing file overwritten).
    sky : numpy.ndarray
        The map (Delta T / T), RING.
    units : str, optional
        The file's units, ``"K_CMB"`` (default) or ``"dT_T"``.
    nest : bool, optional
        Whether the file is NESTED (default False: RING).

    Returns
    -------
    str or pathlib.Path
        ``path``.
    """
    import healpy as hp

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    values = sky * T_CMB_K if units == "K_CMB" else to_delta_t_over_t(sky, "dT_T")
    if nest:
        values = hp.reorder(values, r2n=True)
    hp.write_map(str(path), values, nest=nest, coord="G", overwrite=True, dtype=np.float64)
    return path


def map_header(config: dict, name: str, entry: dict | None = None, root: str | Path = ".") -> dict:
    """Check the ``maps.<name>`` entry against the other keys and its files' headers, and return the map's header.

    The headers of its files are read without the data.

    Parameters
    ----------
    config : dict
        The configuration (``maps``, ``instrument``, ``channels``, ``source_counts``, ``patch``,
        ``noise``).
    name : str
        The map's name, a key of ``maps``.
    entry : dict, optional
        The entry (default ``config["maps"][name]``).
    root : str or pathlib.Path, optional
        The directory the entry's paths are relative to (default the working directory).

    Returns
    -------
    dict
        The map's header (:func:`read_header`).

    Raises
    ------
    ConfigError
        Naming the key: a reserved name, a channel not defined or not simulated, a flux limit
        above S_max, a file that is not a HEALPix map, an nside below :data:`MIN_NSIDE`,
        non-Galactic coordinates, a mask or rms map of another nside, or no rms map without
        ``noise.scanning``.
    """
    entry = config["maps"][name] if entry is None else entry
    key = f"maps.{name}"
    if name == "pixel_window":
        raise ConfigError(f"config key '{key}': {name!r}: the name of the pixel windows' directory (results/maps/pixel_window): rename it")
    channel = entry["channel"]
    if channel not in config["instrument"]:
        defined = ", ".join(config["instrument"])
        raise ConfigError(f"config key '{key}.channel': {channel!r}: not defined in 'instrument' (defined: {defined})")
    if channel not in config["channels"]:
        raise ConfigError(
            f"config key '{key}.channel': {channel!r}: not in 'channels' ({', '.join(config['channels'])}): the map's scales and "
            "combined statistic come from the channel's simulations; add it to 'channels'"
        )
    s_max = config["source_counts"]["s_max_jy"]
    if entry["flux_limit_jy"] > s_max:
        raise ConfigError(f"config key '{key}.flux_limit_jy': {entry['flux_limit_jy']}: above source_counts.s_max_jy={s_max}")
    try:
        header = read_header(Path(root) / entry["path"])
    except MapFileError as err:
        raise ConfigError(f"config key '{key}.path': {entry['path']!r}: {err.reason}") from None
    if header["nside"] < MIN_NSIDE:
        raise ConfigError(
            f"config key '{key}.path': {entry['path']!r}: nside {header['nside']} is below {MIN_NSIDE} "
            f"(HEALPix pixels coarser than the patches' {config['patch']['pixel_arcmin']}' pixels)"
        )
    if header["coordsys"] not in ("G", "GALACTIC"):
        coordsys = header["coordsys"]
        raise ConfigError(f"config key '{key}.path': {entry['path']!r}: COORDSYS {coordsys!r}: the |b| cut needs Galactic coordinates")
    for other in ("mask", "rms"):
        if entry[other] is None:
            continue
        try:
            head = read_header(Path(root) / entry[other])
        except MapFileError as err:
            raise ConfigError(f"config key '{key}.{other}': {entry[other]!r}: {err.reason}") from None
        if head["nside"] != header["nside"]:
            raise ConfigError(f"config key '{key}.{other}': {entry[other]!r}: nside {head['nside']}, the map's is {header['nside']}")
    if entry["rms"] is None and "scanning" not in config["noise"]:
        raise ConfigError(f"config key '{key}.rms': null: the channel's noise zones need the 'noise.scanning' block (or give an rms map)")
    return header


# --- the physical plausibility of a user's map, from a sample of its pixels -------------------

#: The sample of a map that :func:`map_values` reads: ``SAMPLE_BLOCKS`` blocks of 4^6 = 4096
#: consecutive pixels (a 64 x 64 superpixel in NESTED order, about one ring of nside 1024 in
#: RING), spread evenly over the blocks whose middle pixel is kept, each read with the
#: ``4 nside + 8`` pixels on either side that hold its pixels' RING neighbours.
SAMPLE_BLOCKS, SAMPLE_LEVEL = 32, 6
#: Fewer kept pixels than this in the sample: the checks of the kept sky are not made (the map
#: job's check of the regions, rule map_mask, speaks for a mask that keeps so little).
MIN_KEPT_SAMPLE = 1000
#: A CMB map's rms at the scale of neighbouring pixels, K_CMB: 86-112 uK for the lensed LCDM
#: spectrum through every channel's beam (5'-33') and nside 512-2048 (with the pixel window).
CMB_RMS_K = 1.0e-4
#: The level of a map (its rms, its CMB, its noise) is measured on the kept sky at |b| >= this
#: (deg; all the kept sky where the sample keeps too little there): the units are the map's,
#: whatever b_min_deg, and at |b| >= 30 a Planck map is CMB and noise (the plane's mK are below).
LEVEL_B_MIN_DEG = 30.0
#: The robust rms (1.4826 x the median absolute deviation over the kept sky) that a map's
#: declared units must give, K_CMB: ~30 times either side of the CMB's 1e-4 (a noise-only map of
#: the quietest channel at nside 512 has 16 uK, CMB and noise of 30 GHz at nside 2048 ~190 uK; a
#: map in mK has ~0.1, in uK ~100).
MAP_RMS_RANGE_K = (3.0e-6, 3.0e-3)
#: The rms of the map's part common to neighbouring pixels (their robust covariance: the CMB,
#: white noise has none) that the declared units must give where it is measured, K_CMB: a factor
#: 1.8 either side of 1e-4, so that the LCDM range 86-112 uK passes with room for cosmic variance
#: and high-latitude foregrounds, and a map in Delta T / T declared K_CMB (32-41 uK) or in K_CMB
#: declared Delta T / T (234-305 uK) does not.
SIGNAL_RANGE_K = (CMB_RMS_K / 1.8, CMB_RMS_K * 1.8)
#: The robust correlation of neighbouring pixels above which the map's common part is measured
#: (white noise alone: |correlation| < 0.01 in the sample); below it only the rms is checked.
MIN_SIGNAL_CORRELATION = 0.1
#: The ordering test: pairs that are neighbours in one scheme and over ``FAR_DEG`` apart in the
#: other (where the CMB's correlation is ~0); the header's scheme is refused when the other's
#: pairs correlate more than ``ORDERING_MARGIN`` above its own (white noise: both within 0.01 of 0,
#: so a noise-dominated map passes undecided; the 70 GHz demo map at nside 512-1024: its own
#: scheme's 0.6-0.8, the other's 0.05-0.15).
FAR_DEG, ORDERING_MARGIN = 5.0, 0.05
#: An rms map whose correlation with the map exceeds this follows the map (a noise rms map is
#: unrelated to the sky it was measured on).
RMS_MAP_CORRELATION = 0.9
#: An rms map whose median is more than this factor above, or (where the map's noise is
#: measured) below, the noise of the map's neighbouring pixels is in other units.
RMS_LEVEL_FACTOR = 10.0
#: The lowest correlation of the CMB between neighbouring pixels for any channel's beam at
#: nside >= 512 (217 GHz, 5', at nside 512: 0.89; 70 GHz, 14': 0.94): the CMB's part of the
#: neighbours' differences is at most 1 / 0.89 - 1 of their common part.
MIN_CMB_NEIGHBOUR_CORRELATION = 0.89
#: The units a map's numbers may look like, in K_CMB per unit: the declared ones and the usual slips.
_LOOKS_LIKE = {"K_CMB": 1.0, "dT_T": T_CMB_K, "mK_CMB": 1e-3, "uK_CMB": 1e-6}


class _PixelFile:
    """The first field of a HEALPix FITS map, read at given pixels of its own ordering.

    An uncompressed implicit map is read row by row (``os.pread`` of the binary table's rows
    that hold the pixels asked for: a range of pixels is a range of rows, of one pixel or of
    e.g. 1024 as healpy writes them); a compressed or explicit (partial-sky) map is read whole
    with healpy, in its own ordering.  Unobserved pixels (UNSEEN, NaN) are NaN.
    """

    def __init__(self, path: Path, header: dict):
        self.path, self.header = path, header
        self.nest = header["ordering"] == "NESTED"
        self._fd = self._all = None
        from astropy.io import fits

        with open(path, "rb") as stream:
            magic = stream.read(3)
        with fits.open(path, memmap=True) as hdus:
            hdu = next(h for h in hdus[1:] if str(h.header.get("PIXTYPE", "")).strip().upper() == "HEALPIX")
            record = hdu.columns.dtype.newbyteorder(">")
            column = hdu.columns[0]
            self._name, self._rows = hdu.columns.names[0], int(hdu.header["NAXIS2"])
            self._scale = (column.bscale or 1.0, column.bzero or 0.0)
            self._offset = hdu.fileinfo()["datLoc"]
        whole = header["explicit"] or magic[:2] == b"\x1f\x8b" or magic == b"BZh" or record.itemsize != hdu.header["NAXIS1"]
        if whole:
            import healpy as hp

            self._all = np.asarray(hp.read_map(str(path), field=0, nest=self.nest, dtype=np.float64), dtype=np.float64)
            return
        self._record = record
        self._per = int(np.prod(record[self._name].shape, dtype=np.int64))
        self._fd = os.open(path, os.O_RDONLY)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def _read_rows(self, first: int, stop: int) -> np.ndarray:
        """The values of rows first ... stop - 1, float64, flat."""
        size = self._record.itemsize
        data = os.pread(self._fd, (stop - first) * size, self._offset + first * size)
        values = np.frombuffer(data, dtype=self._record)[self._name].astype(np.float64).reshape(-1)
        return values * self._scale[0] + self._scale[1] if self._scale != (1.0, 0.0) else values

    def at(self, pixels: np.ndarray, nest: bool | None = None) -> np.ndarray:
        """The values at ``pixels`` (of ordering ``nest``; default the file's), float64, unobserved NaN."""
        pixels = np.asarray(pixels, dtype=np.int64)
        if nest is not None and nest != self.nest:
            import healpy as hp

            pixels = (hp.nest2ring if nest else hp.ring2nest)(self.header["nside"], pixels)
        if self._all is not None:
            values = self._all[pixels]
        else:
            rows, inverse = np.unique(pixels // self._per, return_inverse=True)
            breaks = np.flatnonzero(np.diff(rows) > 1) + 1  # runs of consecutive rows, one read each
            runs = np.split(rows, breaks)
            block = np.concatenate([self._read_rows(int(run[0]), int(run[-1]) + 1) for run in runs]).reshape(rows.size, self._per)
            values = block[inverse, pixels % self._per]
        return np.where(np.isclose(values, _UNSEEN, rtol=1e-5) | ~np.isfinite(values), np.nan, values)

    def any_observed(self) -> bool:
        """Whether any pixel of the whole map is observed (read in blocks of rows)."""
        if self._all is not None:
            return bool(np.isfinite(self._all).any())
        step = max(1, (1 << 22) // self._per)
        for first in range(0, self._rows, step):
            block = self._read_rows(first, min(first + step, self._rows))
            if np.any(np.isfinite(block) & ~np.isclose(block, _UNSEEN, rtol=1e-5)):
                return True
        return False


def _robust_var(x: np.ndarray) -> float:
    """(1.4826 x the median absolute deviation)^2: the variance of a Gaussian, robust to outliers."""
    return float((1.4826 * np.median(np.abs(x - np.median(x)))) ** 2)


def _pair_moments(x: np.ndarray, y: np.ndarray) -> tuple[float, float, int]:
    """Robust variances of x + y and x - y over the finite pairs, and their number."""
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < MIN_KEPT_SAMPLE:
        return np.nan, np.nan, int(ok.sum())
    return _robust_var(x[ok] + y[ok]), _robust_var(x[ok] - y[ok]), int(ok.sum())


def _correlation(plus: float, minus: float) -> float:
    """The robust correlation (V+ - V-) / (V+ + V-) of pairs (Gnanadesikan and Kettenring); NaN if undefined."""
    total = plus + minus
    return float((plus - minus) / total) if np.isfinite(total) and total > 0 else np.nan


def _unit_that_fits(value: float, band: tuple) -> str | None:
    """The unit of :data:`_LOOKS_LIKE` in which the number ``value`` falls in ``band`` (K_CMB), nearest its centre; None if none."""
    centre = np.sqrt(band[0] * band[1])
    inside = [u for u, per in _LOOKS_LIKE.items() if band[0] <= value * per <= band[1]]
    return min(inside, key=lambda u: abs(np.log(value * _LOOKS_LIKE[u] / centre))) if inside else None


def map_values(config: dict, name: str, entry: dict | None = None, root: str | Path = ".") -> dict:
    """Check that a ``maps.<name>`` entry's map and rms map are physically a CMB map, from a sample of pixels.

    After :func:`map_header` (whose header it returns among its numbers), a sample of the map is
    read without the rest of the file: :data:`SAMPLE_BLOCKS` blocks of 4096 consecutive pixels
    spread over the kept sky (|b| >= ``b_min_deg`` and the mask > 1/2, in the header's ordering)
    and their RING neighbours (8 % of an nside-512 map, 3 % at 1024, 1.3 % at 2048;
    :class:`_PixelFile`).  From the sampled kept pixels and their neighbours it measures,
    robustly (medians of absolute deviations, so that a bright unmasked Galactic plane or
    sources count little):

    - for the ordering, the correlation of pairs that are neighbours in one scheme but over
      :data:`FAR_DEG` apart in the other, for the header's scheme and for the other one;
    - at |b| >= :data:`LEVEL_B_MIN_DEG` (the level is the map's, not the kept sky's), the map's
      rms, and the robust covariance of neighbouring pixels: the map's part common to
      neighbours (the CMB; white noise has none), their correlation, and the noise of their
      differences;
    - the rms map at the sampled kept pixels.

    Where the sample holds fewer than :data:`MIN_KEPT_SAMPLE` kept pixels (a mask that keeps
    little, a map observed in a small part of the sky), only the empty and constant maps are
    refused.

    Parameters
    ----------
    config : dict
        The configuration (as :func:`map_header`).
    name : str
        The map's name, a key of ``maps``.
    entry : dict, optional
        The entry (default ``config["maps"][name]``).
    root : str or pathlib.Path, optional
        The directory the entry's paths are relative to (default the working directory).

    Returns
    -------
    dict
        ``header`` (:func:`map_header`), ``n_sample`` and ``n_kept`` (sampled pixels, and those
        kept and observed), and where measured (NaN otherwise), in the map's units:
        ``map_rms``, ``signal_rms`` (the rms of the neighbours' common part), ``noise_rms``
        (sqrt of half the robust variance of the neighbours' differences), ``correlation`` (of
        neighbouring pixels), ``ordering_correlation`` (``{"RING": ..., "NESTED": ...}``: of the
        pairs neighbouring in that scheme and far in the other) and ``rms_median`` (of the rms
        map at the kept pixels).

    Raises
    ------
    ConfigError
        As :func:`map_header`, and naming the key: a map with no observed pixel, one constant
        (0 or another value) over the kept sky, pixels in the other ordering than the header's
        (``path``); an rms outside :data:`MAP_RMS_RANGE_K`, or a common part outside
        :data:`SIGNAL_RANGE_K` that another unit explains (``units``, naming the unit it looks
        like); an rms map that is the map, follows it, is not finite and positive on the kept
        sky, or is :data:`RMS_LEVEL_FACTOR` off the map's noise (``rms``).
    """
    entry = config["maps"][name] if entry is None else entry
    header = map_header(config, name, entry, root)
    key, units = f"maps.{name}", entry["units"]
    out = dict(header=header, n_sample=0, n_kept=0, map_rms=np.nan, signal_rms=np.nan, noise_rms=np.nan, correlation=np.nan)
    out.update(ordering_correlation={"RING": np.nan, "NESTED": np.nan}, rms_median=np.nan)

    def fail(which, what):
        raise ConfigError(f"config key '{key}.{which}': {entry[which]!r}: {what}")

    def open_file(which):
        return _PixelFile(Path(root) / entry[which], read_header(Path(root) / entry[which]))

    sample = _kept_sample(entry, header, root, open_file, fail)
    out.update(n_sample=sample["n_sample"], n_kept=sample["centres"].size)
    if sample["centres"].size < MIN_KEPT_SAMPLE:
        return out
    _check_ordering(sample, header, out, fail)
    _check_level(sample, header, units, out, fail)
    if entry["rms"] is not None:
        with open_file("rms") as noise_file:
            rms = noise_file.at(sample["centres"], header["ordering"] == "NESTED")
        _check_rms(rms, sample, units, out, fail)
    return out


def _kept_sample(entry: dict, header: dict, root, open_file, fail) -> dict:
    """The sampled pixels of the kept sky, their values and the values around them (:func:`map_values`).

    Refuses (``fail``) a map with no observed pixel (the whole file read to be sure) and one
    constant over the sampled kept sky (over the sampled observed sky where fewer than
    :data:`MIN_KEPT_SAMPLE` pixels are kept).
    """
    import healpy as hp

    nside, nest = header["nside"], header["ordering"] == "NESTED"
    npix, size, margin = 12 * nside * nside, 4**SAMPLE_LEVEL, 4 * nside + 8

    def is_kept(pixels, mask):
        keep = np.abs(hp.pix2ang(nside, pixels, nest=nest, lonlat=True)[1]) >= entry["b_min_deg"]
        return keep if mask is None else keep & (np.nan_to_num(mask.at(pixels, nest), nan=0.0) > 0.5)

    mask = open_file("mask") if entry["mask"] is not None else None
    try:
        starts = np.arange(npix // size, dtype=np.int64) * size
        keep_middle = is_kept(starts + size // 2, mask)
        if mask is not None and not keep_middle.any():  # none of the blocks' middles: look at every pixel
            block = 1 << 22
            if not any(is_kept(np.arange(a, min(a + block, npix)), mask).any() for a in range(0, npix, block)):
                fail("mask", f"keeps no pixel at |b| >= b_min_deg = {entry['b_min_deg']:g} (kept where > 1/2)")
        candidates = starts[keep_middle] if keep_middle.any() else starts
        pick = np.linspace(0, candidates.size - 1, min(SAMPLE_BLOCKS, candidates.size)).round().astype(int)
        starts = np.unique(candidates[pick])
        read = _union_of_ranges(np.maximum(starts - margin, 0), np.minimum(starts + size + margin, npix))
        centres = np.concatenate([np.arange(s, s + size) for s in starts])
        with _PixelFile(Path(root) / entry["path"], header) as sky:
            values = sky.at(read)
            if not np.isfinite(values).any() and not sky.any_observed():
                fail("path", "no observed pixel: every pixel is NaN or UNSEEN")
        x = values[np.searchsorted(read, centres)]
        kept = np.isfinite(x) & is_kept(centres, mask)
        high = np.abs(hp.pix2ang(nside, centres, nest=nest, lonlat=True)[1]) >= max(entry["b_min_deg"], LEVEL_B_MIN_DEG)
    finally:
        if mask is not None:
            mask.__exit__()
    few = kept.sum() < MIN_KEPT_SAMPLE
    judged, where = (x[np.isfinite(x)], "observed") if few else (x[kept], "of the kept sky")
    if judged.size and _robust_var(judged) == 0.0:
        if np.all(judged == judged[0]):
            what = "0 (an empty map?)" if judged[0] == 0 else f"{judged[0]:g} (a constant map)"
            fail("path", f"all {judged.size} sampled pixels {where} are {what}")
        fail("path", f"over half of the {judged.size} sampled pixels {where} are {np.median(judged):g}: no CMB or noise there")
    level = high[kept] if (high & kept).sum() >= MIN_KEPT_SAMPLE else np.ones(kept.sum(), dtype=bool)
    return dict(
        n_sample=int(centres.size), centres=centres[kept], x=x[kept], level=level, read=read, values=values, nside=nside, neighbours={}
    )


def _union_of_ranges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The sorted integers of the union of the ranges [lo, hi) (``lo`` sorted)."""
    out, end = [], -1
    for a, b in zip(lo.tolist(), hi.tolist(), strict=True):
        if b > max(a, end):
            out.append(np.arange(max(a, end), b, dtype=np.int64))
            end = b
    return np.concatenate(out)


def _neighbours(sample: dict, nest: bool) -> tuple[np.ndarray, np.ndarray]:
    """The 8 neighbours of the sampled kept pixels in a scheme, (8, n), and their values (NaN where not read or not observed)."""
    import healpy as hp

    if nest not in sample["neighbours"]:
        read = sample["read"]
        nb = hp.get_all_neighbours(sample["nside"], sample["centres"], nest=nest)  # -1 where a pixel has 7
        pos = np.clip(np.searchsorted(read, nb), 0, read.size - 1)
        sample["neighbours"][nest] = nb, np.where((nb >= 0) & (read[pos] == nb), sample["values"][pos], np.nan)
    return sample["neighbours"][nest]


def _check_ordering(sample: dict, header: dict, out: dict, fail) -> None:
    """Refuse pixels in the other scheme than the header's (:data:`FAR_DEG`, :data:`ORDERING_MARGIN`)."""
    import healpy as hp

    nside, centres, x = sample["nside"], sample["centres"], sample["x"]
    for scheme, nest in (("RING", False), ("NESTED", True)):
        nb, y = _neighbours(sample, nest)
        v0 = np.array(hp.pix2vec(nside, centres, nest=not nest))
        v1 = np.array(hp.pix2vec(nside, np.clip(nb, 0, None).ravel(), nest=not nest)).reshape(3, *nb.shape)
        far = np.einsum("in,ikn->kn", v0, v1) < np.cos(np.radians(FAR_DEG))
        out["ordering_correlation"][scheme] = _correlation(*_pair_moments(np.broadcast_to(x, y.shape)[far], y[far])[:2])
    own = header["ordering"]
    other = "RING" if own == "NESTED" else "NESTED"
    r_own, r_other = out["ordering_correlation"][own], out["ordering_correlation"][other]
    if np.isfinite(r_own) and np.isfinite(r_other) and r_other - r_own > ORDERING_MARGIN:
        fail(
            "path",
            f"the header says ORDERING = {own}, but the pixels are in {other} order: pairs of {other} neighbours correlate "
            f"{r_other:.2f}, pairs of {own} neighbours {r_own:.2f} (each where the other scheme puts them over {FAR_DEG:g} deg "
            f"apart); rewrite the file in its true ordering (healpy.write_map(..., nest={other == 'NESTED'}))",
        )


def _check_level(sample: dict, header: dict, units: str, out: dict, fail) -> None:
    """Refuse a map whose rms, or whose CMB, is not a CMB map's in ``units`` (:data:`MAP_RMS_RANGE_K`, :data:`SIGNAL_RANGE_K`)."""
    level = sample["level"]
    x, y = sample["x"][level], _neighbours(sample, header["ordering"] == "NESTED")[1][:, level]
    plus, minus, _ = _pair_moments(np.broadcast_to(x, y.shape).ravel(), y.ravel())
    map_rms, correlation = np.sqrt(_robust_var(x)), _correlation(plus, minus)
    out.update(map_rms=map_rms, correlation=correlation, noise_rms=np.sqrt(minus / 2.0))
    sample["pair_variances"] = plus, minus
    per = _LOOKS_LIKE[units]
    if not MAP_RMS_RANGE_K[0] <= map_rms * per <= MAP_RMS_RANGE_K[1]:
        looks = _unit_that_fits(map_rms, MAP_RMS_RANGE_K)
        like = f"looks like {looks}, not {units}" if looks else f"is no CMB map's in {units}"
        fail(
            "units",
            f"the map's rms {map_rms:.3g} (robust, over the kept sky at |b| >= {LEVEL_B_MIN_DEG:g}) {like} (a CMB map's rms is "
            f"~{CMB_RMS_K:.0e} K_CMB = {CMB_RMS_K / T_CMB_K:.1e} dT_T; accepted: {MAP_RMS_RANGE_K[0]:g} to {MAP_RMS_RANGE_K[1]:g} K_CMB)",
        )
    if not (np.isfinite(correlation) and correlation >= MIN_SIGNAL_CORRELATION):
        return  # noise-dominated: no CMB measured, the rms alone is checked
    signal = np.sqrt((plus - minus) / 4.0)
    out["signal_rms"] = signal
    swap = "dT_T" if units == "K_CMB" else "K_CMB"
    if not SIGNAL_RANGE_K[0] <= signal * per <= SIGNAL_RANGE_K[1] and SIGNAL_RANGE_K[0] <= signal * _LOOKS_LIKE[swap] <= SIGNAL_RANGE_K[1]:
        fail(
            "units",
            f"the CMB in the map (the part common to neighbouring pixels, rms {signal:.3g} in {units} = "
            f"{signal * per * 1e6:.3g} uK_CMB) is {signal * per / CMB_RMS_K:.2g} times a CMB map's ~100 uK_CMB "
            f"(86-112 uK in every channel's beam): it looks like {swap}, not {units}",
        )


def _check_rms(rms: np.ndarray, sample: dict, units: str, out: dict, fail) -> None:
    """Refuse an rms map that is the map or follows it, is not finite and positive on the kept sky, or is off the map's noise."""
    x = sample["x"]
    finite = np.isfinite(rms)
    if np.array_equal(rms, x):
        fail("rms", "holds the map's own values at every sampled pixel: the map itself, not its noise rms?")
    if finite.sum() > 2 and np.std(rms[finite]) > 0:
        r = float(np.corrcoef(rms[finite], x[finite])[0, 1])
        if abs(r) > RMS_MAP_CORRELATION:
            fail("rms", f"follows the map (correlation {r:.3f} over the sampled kept sky): the map, or made from it, not its noise rms?")
    if not finite.all():
        fail("rms", f"NaN or UNSEEN at {(~finite).sum()} of {rms.size} sampled pixels where the map is kept and observed")
    if (rms <= 0).any():
        zero, below = (rms == 0).sum(), (rms < 0).sum()
        fail("rms", f"not positive where the map is kept: 0 at {zero}, below 0 at {below} of {rms.size} sampled pixels")
    median, noise = float(np.median(rms[sample["level"]])), out["noise_rms"]
    out["rms_median"] = median
    if median > RMS_LEVEL_FACTOR * noise:
        fail(
            "rms",
            f"its median {median:.3g} is {median / noise:.3g} times the noise between the map's neighbouring pixels "
            f"({noise:.3g} {units}): in other units than the map's?",
        )
    plus, minus = sample["pair_variances"]
    white = minus / 2.0 - (plus - minus) / 4.0 * (1.0 / MIN_CMB_NEIGHBOUR_CORRELATION - 1.0)  # less the CMB's part at most
    if white > 0.05 * minus / 2.0 and median < np.sqrt(white) / RMS_LEVEL_FACTOR:
        fail(
            "rms",
            f"its median {median:.3g} is 1/{np.sqrt(white) / median:.3g} of the white noise between the map's neighbouring "
            f"pixels ({np.sqrt(white):.3g} {units}): a variance (II_COV) rather than its square root, or other units?",
        )
