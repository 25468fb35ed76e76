"""HEALPix maps on the sphere: a user's map, its pixel window, its noise, the null's skies.

A user's map (read with its ordering and units), its pixel window, the noise rms per pixel of
the channel's zones, and the Gaussian full skies of the map's null (:func:`null_sky`: the CMB
with C_l b_l^2 w_l^2 at the pixel centres, beam b_l, pixel window w_l of :func:`pixel_window`,
plus noise white per HEALPix pixel).  The analysis itself, on the sphere, is
:mod:`psng.sphere.maps`.

``healpy.pixwin`` downloads its tables at run time; :func:`pixel_window` computes the window
from the pixelisation itself instead (no network), and is tested against a Monte Carlo of
pixel-averaged skies.
"""

from __future__ import annotations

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
