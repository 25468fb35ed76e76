"""Anisotropic instrumental noise per HEALPix pixel of a full-sky Galactic map, from the scan.

The flat patches' scan (:mod:`psng.sky.scanning`) binned in HEALPix pixels: the channel's own
samples in Galactic coordinates (:func:`scan_hits`), the zones of Figure 1, an rms proportional to
1 / sqrt(hits) with each zone's mean the paper's (:func:`rms_map`), and a rule for pixels without
a sample (:func:`observed_hits`).  The samples, the rule and why: ``docs/models.md``, "Noise on
the sphere".
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from psng.sky.rms_pool import HIT_QUANTILES, pool_k4
from psng.sky.scanning import ScanRings, channel_rings, sample_directions
from psng.sphere.healpix import low_zone_map, nside_of, pixel_side_arcmin

__all__ = [
    "COORDS",
    "coordinate_rotation",
    "ring_sample_counts",
    "ring_samples",
    "ring_hits",
    "scan_hits",
    "degrade_hits",
    "observed_hits",
    "rms_map",
    "noise_k4",
    "channel_noise",
    "NOISE_ARRAYS",
    "IDENTITY_KEYS",
    "save_noise",
    "load_noise",
]

#: The coordinates a hit map may be made in: ecliptic (the scan's own) or Galactic.
COORDS = ("E", "G")
#: Pixel indices binned at a time (memory only: 2^24 int64, 134 MB).
_FLUSH = 1 << 24


def coordinate_rotation(coord: str) -> np.ndarray:
    """The rotation from the scan's ecliptic coordinates to ``coord``.

    Parameters
    ----------
    coord : str
        ``"G"`` (Galactic: healpy ``Rotator(coord=["E", "G"])``) or ``"E"`` (ecliptic: the
        identity).

    Returns
    -------
    numpy.ndarray
        Shape (3, 3): the matrix R with v_coord = R v_ecliptic (dimensionless).

    Raises
    ------
    ValueError
        If ``coord`` is not one of :data:`COORDS`.
    """
    import healpy as hp

    if coord not in COORDS:
        raise ValueError(f"coord must be one of {COORDS}, got {coord!r}")
    if coord == "E":
        return np.eye(3)
    return np.array(hp.Rotator(coord=["E", coord]).mat, dtype=np.float64)


def _spin_window(rings: ScanRings, horn, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first k, number of samples) of one spin of ``horn`` for rings of sub-sample phases
    ``delta``: the integers k with -pi <= (k + delta) step + phi < pi."""
    step = 2 * np.pi / rings.focal_plane.samples_per_spin(rings.strategy)
    offset = np.radians(horn.phase_deg)
    k_lo = np.ceil((-np.pi - offset) / step - delta).astype(np.int64)
    k_end = np.ceil((np.pi - offset) / step - delta).astype(np.int64)
    return k_lo, k_end - k_lo


def ring_sample_counts(rings: ScanRings) -> np.ndarray:
    """The samples of one spin of each horn in each pointing period (those :func:`ring_samples` gives).

    Parameters
    ----------
    rings : psng.sky.scanning.ScanRings
        The channel's pointing periods.

    Returns
    -------
    numpy.ndarray
        Shape (n_horns, n_rings), int64: floor or ceil of samples_per_spin (samples).
    """
    return np.array([_spin_window(rings, horn, rings.sample_phase)[1] for horn in rings.focal_plane.horns], dtype=np.int64).reshape(
        len(rings.focal_plane.horns), len(rings.axes)
    )


def ring_samples(rings: ScanRings, batch: int = 128, rotation: np.ndarray | None = None) -> Iterator[tuple[np.ndarray, int]]:
    """The directions of all samples of the scan, one spin per pointing period and horn.

    The sample grid and phase convention of :func:`psng.sky.scanning.patch_hits` (module
    docstring), whole circles: for each pointing period the integers k with -pi <= psi_k < pi,
    psi_k = (k + delta) 2 pi / samples_per_spin + phi_horn, direction
    cos(rho) s + sin(rho) (cos(psi) u + sin(psi) v), computed with the patches' operations.

    Parameters
    ----------
    rings : psng.sky.scanning.ScanRings
        The channel's pointing periods (ecliptic).
    batch : int, optional
        Pointing periods per block (default 128; memory only: a block holds about
        10 x batch x samples_per_spin float64 temporaries, 110 MB at 100 GHz).
    rotation : numpy.ndarray, optional
        Shape (3, 3): applied to each ring's axis and basis (:func:`coordinate_rotation`);
        default none (ecliptic).

    Returns
    -------
    iterator of (numpy.ndarray, int)
        Per horn and block of pointing periods (a generator): ``vec``, shape (3, m), the unit
        vectors of its samples (dimensionless), ring by ring in sample order, and ``weight``,
        the hits each stands for (spins_per_pointing x the horn's detectors).
    """
    axes, u, v = rings.axes, rings.u, rings.v
    if rotation is not None:
        axes, u, v = axes @ rotation.T, u @ rotation.T, v @ rotation.T
    step = 2 * np.pi / rings.focal_plane.samples_per_spin(rings.strategy)
    for start in range(0, len(axes), batch):
        sl = slice(start, start + batch)
        delta = rings.sample_phase[sl]
        uu, vv = u[sl].T.copy(), v[sl].T.copy()
        for horn in rings.focal_plane.horns:
            rho, offset = np.radians(horn.ring_radius_deg), np.radians(horn.phase_deg)
            k_lo, count = _spin_window(rings, horn, delta)
            ring = np.repeat(np.arange(delta.size), count)
            k = np.arange(ring.size) + np.repeat(k_lo - (np.cumsum(count) - count), count)
            part = (k + delta.take(ring)) * step + offset  # psi, as the patches' samples
            axis_part = (np.cos(rho) * axes[sl]).T.copy()
            vec = sample_directions(part, ring, axis_part, uu, vv, np.sin(rho))
            yield vec, rings.strategy.spins_per_pointing * horn.detectors


def ring_hits(rings: ScanRings, nside: int, coord: str = "G", batch: int = 128) -> np.ndarray:
    """The hits of a scan's samples (:func:`ring_samples`) in the pixels of a HEALPix map.

    Memory stays bounded: the samples are made ``batch`` pointing periods at a time and their
    pixels binned by :data:`_FLUSH` (2^24) at a time, beside the map itself (8 x 12 nside^2
    bytes: 0.4 GB at nside 2048).

    Parameters
    ----------
    rings : psng.sky.scanning.ScanRings
        The channel's pointing periods (ecliptic).
    nside : int
        The HEALPix resolution.
    coord : str, optional
        The map's coordinates, ``"G"`` (default) or ``"E"`` (:func:`coordinate_rotation`).
    batch : int, optional
        Pointing periods per block of samples (default 128; memory only).

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,), int64, RING: the hits (binned samples x their weights: spins x
        detectors) per pixel.

    Raises
    ------
    ValueError
        If ``coord`` is unknown.
    """
    import healpy as hp

    rotation = coordinate_rotation(coord)
    hits = np.zeros(hp.nside2npix(nside), dtype=np.int64)
    pending: dict[int, list] = {}

    def flush(weight: int) -> None:
        hits[:] += np.bincount(np.concatenate(pending.pop(weight)), minlength=hits.size) * weight

    for vec, weight in ring_samples(rings, batch, rotation):
        pending.setdefault(weight, []).append(hp.vec2pix(nside, vec[0], vec[1], vec[2]))
        if sum(p.size for p in pending[weight]) >= _FLUSH:
            flush(weight)
    for weight in list(pending):
        flush(weight)
    return hits


def scan_hits(scan: dict, scanning: dict, nside: int, coord: str = "G", batch: int = 128, *, channel: str, seed: int) -> np.ndarray:
    """The hits of one channel's own scan in the pixels of a full-sky HEALPix map.

    The channel's rings (:func:`psng.sky.scanning.channel_rings`: the flat pools' strategy,
    focal plane and sub-sample phases) binned by :func:`ring_hits`.  With the paper config
    (``noise.scanning``, ``instrument.<channel>.scan``, ``seed``) that is 290 034 432 samples at
    70 GHz and 442 593 523 at 100 GHz (``docs/models.md``, "Noise on the sphere"), each of weight
    120, with the memory of :func:`ring_hits`.

    Parameters
    ----------
    scan : dict
        ``instrument.<channel>.scan`` (:meth:`psng.sky.scanning.FocalPlane.from_config`).
    scanning : dict
        The :data:`psng.sky.scanning.STRATEGY_KEYS` of ``noise.scanning``.
    nside : int
        The HEALPix resolution.
    coord : str, optional
        ``"G"`` (default, Galactic) or ``"E"`` (ecliptic).
    batch : int, optional
        Pointing periods per block of samples (default 128; memory only).
    channel : str
        The channel's name (its ring-phase stream's).
    seed : int
        The configuration's ``seed``.

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,), int64, RING: the hits per pixel (samples x spins x detectors).

    Raises
    ------
    ValueError
        If ``scan`` is None, ``scanning`` is invalid, or ``coord`` is unknown.
    """
    return ring_hits(channel_rings(channel, seed, scanning, scan), nside, coord, batch)


def degrade_hits(hits: np.ndarray, nside_out: int) -> np.ndarray:
    """The hits of a coarser HEALPix map: each pixel's the sum of its children's (exact).

    Parameters
    ----------
    hits : numpy.ndarray
        Shape (12 nside^2,), RING: hits per pixel.
    nside_out : int
        The coarser resolution, a power of 2 <= nside.

    Returns
    -------
    numpy.ndarray
        Shape (12 nside_out^2,), RING, the dtype of ``hits``: the hits per pixel (what binning
        the same samples at ``nside_out`` gives).

    Raises
    ------
    ValueError
        If ``nside_out`` is not a power of 2 at most the map's nside.
    """
    import healpy as hp

    nside = nside_of(hits)
    if nside_out > nside or nside_out < 1 or nside_out & (nside_out - 1):
        raise ValueError(f"nside_out must be a power of 2 <= {nside}, got {nside_out}")
    factor = (nside // nside_out) ** 2
    nest = hp.reorder(hits, r2n=True).reshape(-1, factor).sum(axis=1)
    return hp.reorder(nest, n2r=True)


def observed_hits(hits: np.ndarray, label: str = "") -> tuple[np.ndarray, int]:
    """The rule for unobserved pixels: hits at the largest nside' at which all are observed.

    Where every pixel has a hit, the hits themselves.  Otherwise nside' is the largest power
    of 2 below the map's nside at which every pixel of :func:`degrade_hits` has a hit, and each
    pixel of the map gets its nside' parent's hits / 4^L (L = log2(nside / nside')): one
    resolution of the hit pattern over the whole map, nothing filled from neighbours.

    Parameters
    ----------
    hits : numpy.ndarray
        Shape (12 nside^2,), RING: hits per pixel, >= 0.
    label : str, optional
        Names the map in the error (e.g. ``"70GHz nside 2048"``).

    Returns
    -------
    hits : numpy.ndarray
        Shape (12 nside^2,), float64, RING: the hits per pixel under the rule (> 0).
    hits_nside : int
        nside': the resolution of the hit pattern (the map's nside where all pixels are
        observed).

    Raises
    ------
    ValueError
        If no map down to nside 1 has every pixel observed (a scan with a hole larger than a
        quarter of the sky), naming ``label``.
    """
    import healpy as hp

    nside = nside_of(hits)
    coarse, level = np.asarray(hits), 0
    while (coarse <= 0).any():
        if nside >> level == 1:
            raise ValueError(f"{label}: the scan leaves pixels unobserved at every nside down to 1")
        level += 1
        coarse = degrade_hits(coarse, nside >> level)
    if level == 0:
        return coarse.astype(np.float64), nside
    nest = np.repeat(hp.reorder(coarse, r2n=True).astype(np.float64) / 4**level, 4**level)
    return hp.reorder(nest, n2r=True), nside >> level


def rms_map(hits: np.ndarray, low_zone: np.ndarray, noise_rms: dict, nside: int, pixel_arcmin: float = 3.0) -> np.ndarray:
    """The noise rms per HEALPix pixel: 1 / sqrt(hits), each zone's mean the paper's.

    Within a zone rms = c_zone / sqrt(hits); c_zone makes the zone's mean rms per HEALPix pixel
    noise_rms[zone] x pixel_arcmin / side(nside) (white noise: rms x pixel side constant, as
    :func:`psng.sphere.healpix.zone_rms_map`), the full-sky form of
    :func:`psng.sky.rms_pool.rms_from_hits`.  A zone without pixels is skipped.

    Parameters
    ----------
    hits : numpy.ndarray
        Shape (12 nside^2,): hits per pixel, all > 0 (:func:`observed_hits`).
    low_zone : numpy.ndarray
        Shape (12 nside^2,), bool: the low-noise zone (:func:`psng.sphere.healpix.low_zone_map`);
        the rest is the high-noise zone.
    noise_rms : dict
        ``"high"`` and ``"low"`` -> the zone's mean noise rms per ``pixel_arcmin`` pixel
        (Delta T / T).
    nside : int
        The HEALPix resolution.
    pixel_arcmin : float, optional
        The side of the pixel ``noise_rms`` is for (arcmin; default 3, the patches').

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,), float64: the rms per HEALPix pixel (Delta T / T), in the
        coordinates and ordering of ``hits``.

    Raises
    ------
    ValueError
        If the sizes do not match ``nside``, ``low_zone`` is not bool, or a pixel has no hit.
    """
    hits = np.asarray(hits, dtype=np.float64)
    low_zone = np.asarray(low_zone)
    npix = 12 * nside * nside
    if hits.shape != (npix,) or low_zone.shape != (npix,):
        raise ValueError(f"hits {hits.shape} and low_zone {low_zone.shape} must both have 12 nside^2 = {npix} pixels (nside {nside})")
    if low_zone.dtype != bool:
        raise ValueError(f"low_zone must be a bool mask, got {low_zone.dtype}")
    n_zero = int((hits <= 0).sum())
    if n_zero:
        raise ValueError(
            f"{n_zero} of {npix} pixels ({n_zero / npix:.3g}) have no hit at nside {nside}: their noise rms is undefined "
            "(psng.sphere.noise.observed_hits gives the hits under the module's rule)"
        )
    rms = 1.0 / np.sqrt(hits)
    scale = pixel_arcmin / pixel_side_arcmin(nside)
    for zone, mask in (("low", low_zone), ("high", ~low_zone)):
        if mask.any():
            rms[mask] *= noise_rms[zone] * scale / rms[mask].mean()
    return rms


def noise_k4(rms: np.ndarray) -> tuple[float, float]:
    """K4 of white noise with this rms per pixel, over the pixels (:func:`psng.sky.rms_pool.pool_k4`).

    K4 = 3 Var(sigma^2) and K4 / sigma^4 = 3 Var(sigma^2) / <sigma^2>^2 over the pixels
    (equal-area HEALPix pixels: over the sky).

    Parameters
    ----------
    rms : numpy.ndarray
        The rms of any set of pixels (Delta T / T), any shape.

    Returns
    -------
    k4 : float
        K4 ((Delta T / T)^4).
    ratio : float
        K4 / sigma^4 (dimensionless; zero for a uniform rms).
    """
    k4, ratio = pool_k4(np.asarray(rms, dtype=np.float64).reshape(1, -1))
    return float(k4), float(ratio)


def channel_noise(
    scan: dict,
    scanning: dict,
    coarse_hits_ecliptic: np.ndarray,
    noise_rms: dict,
    nside: int,
    pixel_arcmin: float = 3.0,
    *,
    channel: str,
    seed: int,
    low_zone_fraction: float,
    batch: int = 128,
) -> dict:
    """One channel's anisotropic noise on a full-sky Galactic map, with its summary.

    The hits of the channel's scan at ``nside`` (:func:`scan_hits`), the rule for unobserved
    pixels (:func:`observed_hits`), the zones of the coarse map
    (:func:`psng.sphere.healpix.low_zone_map`) and the rms (:func:`rms_map`).

    Parameters
    ----------
    scan : dict
        ``instrument.<channel>.scan``.
    scanning : dict
        The :data:`psng.sky.scanning.STRATEGY_KEYS` of ``noise.scanning``.
    coarse_hits_ecliptic : numpy.ndarray
        The coarse hit map (ecliptic, RING; rule hit_map, :func:`psng.sky.scanning.coarse_hit_map`).
    noise_rms : dict
        ``"high"`` and ``"low"`` -> the zone's mean noise rms per ``pixel_arcmin`` pixel
        (Delta T / T).
    nside : int
        The map's HEALPix resolution.
    pixel_arcmin : float, optional
        The side of the pixel ``noise_rms`` is for (arcmin; default 3).
    channel : str
        The channel's name (its ring-phase stream's, and the errors').
    seed : int
        The configuration's ``seed``.
    low_zone_fraction : float
        ``noise.scanning.low_zone_fraction``.
    batch : int, optional
        Pointing periods per block of samples (default 128; memory only).

    Returns
    -------
    dict
        ``rms``: shape (12 nside^2,), float64, the rms per pixel (Delta T / T), Galactic, RING;
        ``low_zone``: the same shape, bool; ``summary``: a JSON-able dict of ``channel``,
        ``nside``, ``hits_nside`` (the hit pattern's resolution, :func:`observed_hits`),
        ``unobserved_pixels`` and ``unobserved_fraction`` at ``nside``, ``binned_samples``,
        ``total_hits``, ``hit_quantiles`` (:data:`psng.sky.rms_pool.HIT_QUANTILES` -> hits per
        pixel at ``nside``, zeros included), ``low_zone_fraction`` (of the map's pixels),
        ``mean_rms`` (zone -> mean rms per HEALPix pixel, Delta T / T), ``k4_over_sigma4``
        (``all``, ``high``, ``low``: :func:`noise_k4`) and ``seconds``.

    Raises
    ------
    ValueError
        If ``scan`` is None or ``scanning`` invalid (:func:`psng.sky.scanning.channel_rings`),
        or no nside keeps every pixel observed (:func:`observed_hits`).
    """
    t0 = time.perf_counter()
    rings = channel_rings(channel, seed, scanning, scan)
    raw = ring_hits(rings, nside, "G", batch)
    n_zero, total = int((raw == 0).sum()), int(raw.sum())
    quantiles = np.quantile(raw, HIT_QUANTILES)
    hits, hits_nside = observed_hits(raw, f"{channel} nside {nside}")
    del raw
    low = low_zone_map(coarse_hits_ecliptic, low_zone_fraction, nside)
    rms = rms_map(hits, low, noise_rms, nside, pixel_arcmin)
    del hits
    summary = {
        "channel": channel,
        "nside": int(nside),
        "hits_nside": int(hits_nside),
        "unobserved_pixels": n_zero,
        "unobserved_fraction": n_zero / rms.size,
        "binned_samples": int(ring_sample_counts(rings).sum()),
        "total_hits": total,
        "hit_quantiles": {str(q): float(v) for q, v in zip(HIT_QUANTILES, quantiles, strict=True)},
        "low_zone_fraction": float(low.mean()),
        "mean_rms": {"high": float(rms[~low].mean()), "low": float(rms[low].mean())},
        "k4_over_sigma4": {"all": noise_k4(rms)[1], "high": noise_k4(rms[~low])[1], "low": noise_k4(rms[low])[1]},
    }
    summary["seconds"] = round(time.perf_counter() - t0, 1)
    return {"rms": rms, "low_zone": low, "summary": summary}


#: The arrays of a noise file, and their dtypes.
NOISE_ARRAYS = {"rms": np.dtype(np.float64), "low_zone": np.dtype(bool)}
#: The keys a noise file's identity must have.
IDENTITY_KEYS = ("channel", "nside", "config_digest")


def _digest(identity_text: str, arrays: dict) -> str:
    """SHA-256 of the identity's JSON and each array's name, dtype, shape and bytes."""
    sha = hashlib.sha256(identity_text.encode("utf-8"))
    for name in NOISE_ARRAYS:
        a = np.ascontiguousarray(arrays[name])
        sha.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        sha.update(a.tobytes())
    return sha.hexdigest()


def _identity_text(identity: dict) -> str:
    missing = [k for k in IDENTITY_KEYS if k not in identity]
    if missing:
        raise ValueError(f"the identity of a noise file needs the keys {list(IDENTITY_KEYS)}; missing: {missing}")
    return json.dumps(identity, sort_keys=True, separators=(",", ":"), default=str)


def save_noise(path, result: dict, identity: dict) -> None:
    """Write a channel's noise (:func:`channel_noise`) as an ``.npz`` file with its identity and digest.

    The file holds ``rms`` and ``low_zone``, the identity (JSON), the summary (JSON) and the
    SHA-256 of the identity and the arrays; it is written under a temporary name and renamed,
    so a file of that name is complete.

    Parameters
    ----------
    path : str or pathlib.Path
        The file written (e.g. ``results/sphere/noise/{channel}/nside{nside}.npz``).
    result : dict
        ``rms`` (float64) and ``low_zone`` (bool) of one map, and optionally ``summary``.
    identity : dict
        JSON-able, with at least :data:`IDENTITY_KEYS`: ``channel``, ``nside`` and
        ``config_digest`` (e.g. :func:`psng.io.config_hash` of the rule's params).

    Raises
    ------
    ValueError
        If the identity lacks a key, an array has another dtype than :data:`NOISE_ARRAYS`, or
        the arrays are not a full-sky map of the identity's nside.
    """
    text = _identity_text(identity)
    arrays = {name: np.asarray(result[name]) for name in NOISE_ARRAYS}
    npix = 12 * int(identity["nside"]) ** 2
    for name, dtype in NOISE_ARRAYS.items():
        if arrays[name].dtype != dtype or arrays[name].shape != (npix,):
            raise ValueError(f"{name}: {arrays[name].dtype} {arrays[name].shape}, expected {dtype} ({npix},) for nside {identity['nside']}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as handle:
        np.savez(
            handle,
            **arrays,
            identity=np.array(text),
            summary=np.array(json.dumps(result.get("summary", {}), sort_keys=True)),
            sha256=np.array(_digest(text, arrays)),
        )
    tmp.replace(path)


def load_noise(path, expected_identity: dict) -> dict:
    """Read a noise file of :func:`save_noise`, verifying its identity and digest.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.npz`` file.
    expected_identity : dict
        The identity it must have (:func:`save_noise`), compared as canonical JSON.

    Returns
    -------
    dict
        ``rms`` (float64, Delta T / T, Galactic, RING), ``low_zone`` (bool), ``identity`` and
        ``summary`` (dicts).

    Raises
    ------
    ValueError
        If the file cannot be read (missing, truncated, not an ``.npz`` of this layout), has
        another identity, or its arrays do not match their SHA-256; the message names the file
        and says ``rm <file>`` (then rerun the rule that makes it).
    """
    import zipfile

    path = Path(path)
    fix = f"rm {path} and rerun the rule that makes it"
    expected = _identity_text(expected_identity)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in NOISE_ARRAYS}
            text, summary, sha = str(data["identity"]), str(data["summary"]), str(data["sha256"])
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path}: not a readable noise file ({type(err).__name__}: {err}); {fix}") from None
    if text != expected:
        raise ValueError(f"{path}: made for {text}, expected {expected} (another channel, nside or configuration); {fix}")
    if any(arrays[name].dtype != dtype for name, dtype in NOISE_ARRAYS.items()) or _digest(text, arrays) != sha:
        raise ValueError(f"{path}: its arrays do not match their SHA-256 (modified or corrupted); {fix}")
    return {**arrays, "identity": json.loads(text), "summary": json.loads(summary)}
