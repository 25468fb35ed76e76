"""The rms-map pools of a channel's noise zones (rule rms_pool).

Patches' hits from the scan (:mod:`psng.sky.scanning`) turned into rms maps (1 / sqrt(hits),
each zone's mean rms per pixel the paper's), their noise K4, and the pool files; see
``docs/models.md``, "Anisotropic noise from the scanning strategy".
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from psng.flatsky import FlatPatch
from psng.integrity import IntermediateFileError, load_npz, rm_fix
from psng.sky.scanning import ScanRings, channel_rings, patch_hits, zone_masks

__all__ = [
    "hit_pool",
    "rms_from_hits",
    "pool_k4",
    "hit_histogram",
    "histogram_k4",
    "half_sky_k4",
    "RmsMapPool",
    "HIT_QUANTILES",
    "rms_pools",
]


def hit_pool(rings: ScanRings, coarse_hits: np.ndarray, zone: np.ndarray, n_maps: int, patch: FlatPatch, rng: np.random.Generator):
    """Hit maps of ``n_maps`` patches centred at random pixels of ``zone``, and their centres.

    Parameters
    ----------
    rings : psng.sky.scanning.ScanRings
        The channel's pointing periods.
    coarse_hits : numpy.ndarray
        The coarse hit map (:func:`psng.sky.scanning.hit_map`; its size gives the nside).
    zone : numpy.ndarray
        A bool mask of the coarse map's pixels (:func:`psng.sky.scanning.zone_masks`).
    n_maps : int
        The number of patches, at most the zone's pixels (drawn without replacement).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    rng : numpy.random.Generator
        Draws the centres.

    Returns
    -------
    maps : numpy.ndarray
        Shape (n_maps, npix, npix), int64: the hits per pixel (:func:`psng.sky.scanning.patch_hits`).
    centres : numpy.ndarray
        Shape (n_maps, 2): the centres (lon, lat; deg, ecliptic).
    """
    import healpy as hp

    nside = hp.npix2nside(coarse_hits.size)
    pix = rng.choice(np.flatnonzero(zone), size=n_maps, replace=False)
    lon, lat = hp.pix2ang(nside, pix, lonlat=True)
    maps = np.stack([patch_hits(rings, lo, la, patch) for lo, la in zip(lon, lat, strict=True)])
    return maps, np.stack([lon, lat], axis=1)


def rms_from_hits(hits: np.ndarray, mean_rms: float) -> np.ndarray:
    """rms maps proportional to 1 / sqrt(hits), scaled so that their mean rms per pixel is ``mean_rms``.

    A pixel with no hit has no measurement: it is an error.

    Parameters
    ----------
    hits : numpy.ndarray
        Hits per pixel, any shape (e.g. (n_maps, npix, npix)), all > 0.
    mean_rms : float
        The mean rms per pixel over all of ``hits`` (Delta T / T).

    Returns
    -------
    numpy.ndarray
        The rms per pixel (Delta T / T, float64), the shape of ``hits``.

    Raises
    ------
    ValueError
        If a pixel has no hit.

    Examples
    --------
    Four times the hits halve the rms; the mean rms is the one asked for:

    >>> import numpy as np
    >>> from psng.sky.rms_pool import rms_from_hits
    >>> rms = rms_from_hits(np.array([1, 4, 4, 4]), mean_rms=1e-5)
    >>> (rms / 1e-5).round(3).tolist(), round(float(rms.mean() / 1e-5), 12)
    ([1.6, 0.8, 0.8, 0.8], 1.0)
    """
    n_zero = int((hits <= 0).sum())
    if n_zero:
        raise ValueError(f"{n_zero} pixels of the pool have no hit (unobserved); their noise rms is undefined")
    rms = 1.0 / np.sqrt(hits.astype(np.float64))
    return rms * (mean_rms / rms.mean())


def pool_k4(rms_maps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The unfiltered noise K4 that each rms map of a pool gives its patch, and K4 / sigma^4.

    The noise rows of Table 2: white noise n = sigma(x) g, g unit Gaussian, has over the pixels
    of a map <n^2> = <sigma^2> and <n^4> = 3 <sigma^4>, so

        K4 = <n^4> - 3 <n^2>^2 = 3 Var(sigma^2),   sigma^4 = <sigma^2>^2

    (averages and variance over the map's pixels; zero for a uniform rms).

    Parameters
    ----------
    rms_maps : numpy.ndarray
        Shape (..., npix, npix): rms maps (Delta T / T).

    Returns
    -------
    k4 : numpy.ndarray
        Shape (...): K4 of each map's noise ((Delta T / T)^4).
    ratio : numpy.ndarray
        Shape (...): K4 / sigma^4 (dimensionless).
    """
    var = np.asarray(rms_maps, dtype=np.float64) ** 2
    k4 = 3 * var.var(axis=(-2, -1))
    return k4, k4 / var.mean(axis=(-2, -1)) ** 2


def hit_histogram(hits: np.ndarray) -> np.ndarray:
    """The histogram of the hits per pixel of each map of a pool: which counts occur, how often.

    Parameters
    ----------
    hits : numpy.ndarray
        Shape (n_maps, npix, npix), integer: the hits per pixel (:func:`hit_pool`).

    Returns
    -------
    numpy.ndarray
        Shape (3, m), int64: per row the map's index, a hit count N that occurs in it and the
        number of its pixels with N hits (sorted by map, then N).
    """
    hits = np.asarray(hits)
    n_maps = hits.shape[0]
    flat = hits.reshape(n_maps, -1).astype(np.int64)
    rows = []
    for j in range(n_maps):
        values, counts = np.unique(flat[j], return_counts=True)
        rows.append(np.stack([np.full(values.size, j, dtype=np.int64), values, counts.astype(np.int64)]))
    return np.concatenate(rows, axis=1)


def histogram_k4(histogram: np.ndarray, mean_rms: float) -> dict:
    """The unfiltered noise K4 of each map of a pool, exactly, from its hit histogram.

    The noise of a pixel with N hits has variance v = c^2 / N (:func:`rms_from_hits`), so over a
    map's pixels K4 = 3 Var(v) and K4 / sigma^4 = 3 Var(1/N) / E(1/N)^2, exactly for any
    distribution of N; ``k4_variance`` is the variance of one patch's sample k4 to leading order
    in 1/n.  The derivation: ``docs/models.md``, "Anisotropic noise from the scanning strategy".

    Parameters
    ----------
    histogram : numpy.ndarray
        Shape (3, m): map index, hits N (> 0), number of pixels (:func:`hit_histogram`).
    mean_rms : float
        The pool's mean rms per pixel (Delta T / T), as in :func:`rms_from_hits`.

    Returns
    -------
    dict
        Arrays of shape (n_maps,): ``k4`` (3 Var(v), (Delta T / T)^4), ``k4_over_sigma4``
        (3 Var(1/N) / E(1/N)^2), ``k4_variance`` (Var(k4) of one patch, (Delta T / T)^8),
        ``sigma2`` (E(v), (Delta T / T)^2) and ``pixels`` (n).

    Raises
    ------
    ValueError
        If a count of hits is not positive.
    """
    j, hits, count = (np.asarray(a) for a in histogram)
    if (hits <= 0).any():
        raise ValueError(f"{int(count[hits <= 0].sum())} pixels have no hit (unobserved); their noise rms is undefined")
    n_maps = int(j.max()) + 1
    n = np.bincount(j, weights=count, minlength=n_maps)
    inv = 1.0 / hits.astype(np.float64)
    c2 = (mean_rms * n.sum() / np.sum(count * np.sqrt(inv))) ** 2  # rms_from_hits: mean of c / sqrt(N) is mean_rms
    e = [np.bincount(j, weights=count * (c2 * inv) ** k, minlength=n_maps) / n for k in (1, 2, 3, 4)]
    var = e[1] - e[0] ** 2
    return {
        "k4": 3 * var,
        "k4_over_sigma4": 3 * var / e[0] ** 2,
        "k4_variance": (96 * e[3] + 72 * e[0] ** 2 * e[1] - 144 * e[0] * e[2]) / n,
        "sigma2": e[0],
        "pixels": n,
    }


def half_sky_k4(k4: np.ndarray, k4_variance: np.ndarray, n_patches: int) -> tuple[float, float]:
    """The mean noise K4 of a half sky of pooled-rms patches, and its rms over half skies.

    A half sky holds ``n_patches`` patches, each drawing its rms map from a pool; the rms over
    half skies is Table 2's "rms deviation from ten half skies".

    Each patch takes map j with probability 1 / n_maps (:class:`RmsMapPool`) and measures k4
    with mean ``k4[j]`` and variance ``k4_variance[j]`` (:func:`histogram_k4`), so one patch's
    k4 has variance Var_j(k4_j) + E_j(k4_variance_j), and the mean of n patches that over n.  A
    pool of one map (one representative region per zone) leaves the sampling term alone.

    Parameters
    ----------
    k4, k4_variance : numpy.ndarray
        Shape (n_maps,): each map's K4 and the variance of one patch's k4 ((Delta T / T)^4, ^8).
    n_patches : int
        Patches of the zone in one half sky (the paper's 84 high, 42 low).

    Returns
    -------
    mean : float
        The half sky's expected mean K4 ((Delta T / T)^4).
    rms : float
        Its rms over half skies ((Delta T / T)^4).
    """
    k4, k4_variance = np.asarray(k4, dtype=np.float64), np.asarray(k4_variance, dtype=np.float64)
    return float(k4.mean()), float(np.sqrt((k4.var() + k4_variance.mean()) / n_patches))


@dataclass(frozen=True)
class RmsMapPool:
    """Noise model drawing each patch's rms map from a pool per zone.

    A :class:`psng.sky.noise.NoiseModel`; the choice comes from the patch's own noise stream.

    Parameters
    ----------
    pools : mapping
        Zone -> array (n, npix, npix) of rms maps (Delta T / T).
    """

    pools: dict

    def rms_map(self, zone: str, rng: np.random.Generator) -> np.ndarray:
        """The rms map of one patch of ``zone``, drawn from the zone's pool.

        Parameters
        ----------
        zone : str
            A zone of ``pools``.
        rng : numpy.random.Generator
            The patch's noise stream (one integer drawn).

        Returns
        -------
        numpy.ndarray
            Shape (npix, npix): the rms of each pixel (Delta T / T), a map of the pool (not a
            copy).

        Raises
        ------
        ValueError
            If ``zone`` is not a key of ``pools``.
        """
        if zone not in self.pools:
            raise ValueError(f"unknown noise zone {zone!r} (known: {sorted(self.pools)})")
        pool = self.pools[zone]
        return pool[rng.integers(pool.shape[0])]

    def mean_rms(self, zone: str) -> float:
        """The mean rms per pixel of ``zone``'s pool.

        Parameters
        ----------
        zone : str
            A zone of ``pools``.

        Returns
        -------
        float
            The rms (Delta T / T), over all the pool's maps and pixels.
        """
        return float(self.pools[zone].mean())

    @classmethod
    def load(cls, path, zones, channel: str | None = None) -> RmsMapPool:
        """The pool of the file of rule rms_pool, each zone read when first drawn from.

        Each of ``zones`` is read (and widened to float64) when first drawn from: a job reads
        only its own zone's maps, and a job whose noise comes from elsewhere (the background
        files of psng.simulation.simulate) none of them.  The file's identity is checked when
        it is opened, each zone's maps against their SHA-256 when they are read
        (:func:`psng.integrity.load_npz`).

        Parameters
        ----------
        path : str or pathlib.Path
            The ``.npz`` file of rule rms_pool (:func:`rms_pools`, written with
            :func:`psng.integrity.save_npz`).
        zones : sequence of str
            The zones the file must hold.
        channel : str, optional
            The channel whose pool it must be (default None: not checked).

        Returns
        -------
        RmsMapPool
            The pool (rms maps in Delta T / T).

        Raises
        ------
        psng.integrity.IntermediateFileError
            If the file is unreadable, another channel's, or has no rms maps for one of
            ``zones`` (raised here, when it is opened), or if a zone's maps differ from their
            digest (when they are read).
        """
        return cls(_PoolZones(Path(path), tuple(zones), None if channel is None else {"channel": channel}))


class _PoolZones(Mapping):
    """zone -> rms maps (float64) of a pool file, read on first use (and checked, psng.integrity)."""

    def __init__(self, path: Path, zones: tuple, expected: dict | None):
        meta, _ = load_npz(path, expected, names=())
        missing = [z for z in zones if z not in meta["arrays"]]
        if missing:
            raise IntermediateFileError(f"{path}: no rms maps for zone(s) {missing} (an rms_pool file has {list(zones)}): {rm_fix(path)}")
        self.path, self.zones, self._read = path, zones, {}

    def __getitem__(self, zone: str) -> np.ndarray:
        if zone not in self.zones:
            raise KeyError(zone)
        if zone not in self._read:
            _, arrays = load_npz(self.path, names=[zone])
            self._read[zone] = arrays[zone].astype(np.float64)
        return self._read[zone]

    def __iter__(self):
        return iter(self.zones)

    def __len__(self) -> int:
        return len(self.zones)


#: The quantiles of the hits per 3' pixel that rule rms_pool records per zone (and the noise
#: check reads: 0.05, 0.5, 0.95).
HIT_QUANTILES = (0.001, 0.05, 0.25, 0.5, 0.75, 0.95, 0.999)


def rms_pools(
    coarse_hits: np.ndarray,
    channel: str,
    patch: FlatPatch,
    seed: int,
    scanning: dict,
    scan: dict | None,
    noise_rms: dict,
    low_zone_fraction: float,
    pool_size: int,
) -> dict:
    """The rms-map pools of one channel (rule rms_pool), per noise zone.

    Per zone, ``pool_size`` patches centred at random pixels of the zone (:func:`psng.sky.scanning.zone_masks` of
    the coarse hit map), each one's hits from the channel's own scan samples binned in its
    pixels (:func:`hit_pool`, no interpolation) and turned into rms maps of the zone's mean rms
    (:func:`rms_from_hits`).
    Random streams (:func:`psng.seeds.stream`): the sub-sample phases of the pointing periods
    (purpose ``scan``, component ``ring_phase``, zone ``all``) and each zone's centres
    (purpose ``noise_pool``, component ``noise``, the zone).  Logs the focal plane, the hits
    and each pool's noise K4 (:func:`pool_k4`).

    Parameters
    ----------
    coarse_hits : numpy.ndarray
        The coarse hit map (:func:`psng.sky.scanning.coarse_hit_map`).
    channel : str
        The channel's name (its streams').
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    seed : int
        The configuration's ``seed``.
    scanning : dict
        The :data:`psng.sky.scanning.STRATEGY_KEYS` of ``noise.scanning`` (:meth:`psng.sky.scanning.ScanStrategy.from_config`).
    scan : dict or None
        ``instrument.<channel>.scan`` (:meth:`psng.sky.scanning.FocalPlane.from_config`); None is an error naming it.
    noise_rms : dict
        Zone -> mean noise rms per pixel (Delta T / T).
    low_zone_fraction, pool_size : float, int
        ``noise.scanning.low_zone_fraction`` and ``pool_size``.

    Returns
    -------
    dict
        The arrays of the pool file, by zone: ``<zone>`` the rms maps (float32, Delta T / T,
        shape (pool_size, npix, npix)), ``centres_<zone>`` their centres (lon, lat; deg),
        ``hit_quantiles_<zone>`` the :data:`HIT_QUANTILES` and the hits per 3' pixel there,
        ``zero_hits_<zone>`` the number of pixels without a hit, ``hit_histogram_<zone>`` each
        map's histogram of hits per pixel (:func:`hit_histogram`, read by :func:`histogram_k4`).

    Raises
    ------
    ValueError
        If ``scan`` is None (the message names the key), or a pixel of a pool has no hit
        (:func:`rms_from_hits`).
    """
    import time

    from psng.seeds import stream

    t0 = time.perf_counter()
    rings = channel_rings(channel, seed, scanning, scan)
    zones = zone_masks(coarse_hits, low_zone_fraction)
    strategy, focal_plane = rings.strategy, rings.focal_plane
    per_sample = sorted({strategy.spins_per_pointing * h.detectors for h in focal_plane.horns})
    print(
        f"{channel}: {len(focal_plane.horns)} horns, {focal_plane.n_detectors} detectors, {focal_plane.sample_rate_hz} Hz "
        f"({focal_plane.samples_per_spin(strategy):.2f} samples per spin), {len(rings.axes)} pointing periods of "
        f"{strategy.spins_per_pointing} spins; weight per binned sample {per_sample}"
    )
    out = {}
    for zone, mask in zones.items():
        rng = stream(seed, "noise_pool", channel, "noise", zone, 0)
        hits, centres = hit_pool(rings, coarse_hits, mask, pool_size, patch, rng)
        n_zero = int((hits == 0).sum())
        q = np.quantile(hits, HIT_QUANTILES)
        print(
            f"{zone}: hits per 3' pixel, quantiles {dict(zip(HIT_QUANTILES, q.round(0).tolist(), strict=True))}; "
            f"in units of one binned sample {dict(zip(HIT_QUANTILES, (q / per_sample[0]).round(1).tolist(), strict=True))}; "
            f"zero-hit pixels {n_zero} of {hits.size} ({n_zero / hits.size:.2e})"
        )
        pool = rms_from_hits(hits, noise_rms[zone])
        k4, ratio = pool_k4(pool)
        print(f"{zone}: {pool_size} maps, mean rms {pool.mean():.4g}, 3 Var(sigma^2) = {k4.mean():.3g}, K4 / sigma^4 = {ratio.mean():.3f}")
        out[zone] = pool.astype(np.float32)
        out[f"centres_{zone}"] = centres
        out[f"hit_quantiles_{zone}"] = np.stack([np.asarray(HIT_QUANTILES), q])
        out[f"zero_hits_{zone}"] = np.int64(n_zero)
        out[f"hit_histogram_{zone}"] = hit_histogram(hits)  # the exact noise K4 of each map (histogram_k4)
    print(f"{time.perf_counter() - t0:.1f} s")
    return out
