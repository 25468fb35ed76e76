"""Anisotropic noise from a Planck-like scanning strategy (section 3 and Figure 1 of the paper).

The satellite spins at 1 rpm about an axis that follows the anti-Sun direction (about
1 deg per day along the ecliptic) with a cycloidal excursion of 7 deg: the spin axis
circles the anti-Sun point at 7 deg with a period of half a year, so its ecliptic
colatitude varies by +-7 deg.  The spin axis is repointed once per pointing period (1 h,
a step of ~2.5'); during a pointing period each horn retraces the same circle on the sky
once per spin (60 times).  Fourteen months re-observe about a third of the sky once more.

Two products, two samplings of the same scan:

* ``hit_map``: a coarse all-sky map (HEALPix, ecliptic) from a single boresight 85 deg from
  the spin axis, one spin-axis position per ``step_hours`` and ``samples_per_ring`` points per
  circle.  It draws Figure 1 and defines the two noise zones (the low-noise zone is the
  ``low_zone_fraction`` of the sky with most hits, the high-noise zone the rest).
* ``patch_hits``: the hits of one channel in the 3' pixels of one gnomonic patch, from the
  channel's own samples.  For every pointing period and horn the scan circle (radius: the
  horn's angle from the spin axis; along-scan phase: the horn's offset) is intersected
  analytically with the patch, only the arc of samples near the patch is generated (sample
  phases on the grid 2 pi (k + delta) / samples_per_spin, delta the sub-sample phase of the
  pointing period), the samples are projected with the patch's own gnomonic projection and
  counted in its pixels, each with weight spins_per_pointing x detectors of the horn.  No
  hit count is interpolated anywhere.

The per-pixel noise rms is proportional to 1 / sqrt(hits); each zone's pool of rms maps is
normalised so that its mean rms per pixel is the paper's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from psng.flatsky import FlatPatch
from psng.integrity import IntermediateFileError, load_npz, rm_fix

__all__ = [
    "ScanStrategy",
    "STRATEGY_KEYS",
    "HIT_MAP_KEYS",
    "Horn",
    "FocalPlane",
    "ScanRings",
    "channel_rings",
    "hit_map",
    "zone_masks",
    "patch_projection",
    "pixel_index",
    "patch_hits",
    "grid_directions",
    "patch_hits_healpix",
    "hit_pool",
    "rms_from_hits",
    "pool_k4",
    "hit_histogram",
    "histogram_k4",
    "half_sky_k4",
    "RmsMapPool",
    "HIT_QUANTILES",
    "coarse_hit_map",
    "hits_figure",
    "rms_pools",
]

DAYS_PER_YEAR = 365.25
RING_PHASES = ("random", "synchronous")


@dataclass(frozen=True)
class ScanStrategy:
    """Parameters of the scan; defaults follow section 3 of the paper.

    ``step_hours`` and ``samples_per_ring`` only set the coarse sampling of ``hit_map``;
    ``repointing_hours`` and ``spin_rpm`` are the physical scan of ``patch_hits``.

    Parameters
    ----------
    duration_days : float, optional
        The mission's length (days; default 426, 14 months).
    step_hours : float, optional
        The coarse map's time step between spin-axis positions (hours; default 1).
    samples_per_ring : int, optional
        The coarse map's points per scan circle (default 8192).
    opening_angle_deg : float, optional
        The coarse map's boresight angle from the spin axis (deg; default 85).
    cycloid_amplitude_deg : float, optional
        The spin axis's excursion about the anti-Sun point (deg; default 7).
    cycloid_period_days : float, optional
        The period of that excursion (days; default half a year).
    repointing_hours : float, optional
        The pointing period (hours; default 1).
    spin_rpm : float, optional
        The spin rate (revolutions per minute; default 1).
    ring_phase : str, optional
        The sub-sample phase of each pointing period's sample grid: ``"random"`` (default;
        independent per pointing period: the sample clock is not synchronised to the spin
        phase at repointing) or ``"synchronous"`` (the same grid for every period).

    Raises
    ------
    ValueError
        If ``ring_phase`` is unknown, or a pointing period is not a whole number (>= 1) of
        spins.
    """

    duration_days: float = 426.0  # 14 months
    step_hours: float = 1.0
    samples_per_ring: int = 8192
    opening_angle_deg: float = 85.0
    cycloid_amplitude_deg: float = 7.0
    cycloid_period_days: float = DAYS_PER_YEAR / 2
    repointing_hours: float = 1.0
    spin_rpm: float = 1.0
    ring_phase: str = "random"

    @classmethod
    def from_config(cls, block: dict) -> ScanStrategy:
        """The strategy of the ``noise.scanning`` block's keys.

        Parameters
        ----------
        block : dict
            Some of :data:`STRATEGY_KEYS` (those it lacks take their defaults), in the units of
            the fields.

        Returns
        -------
        ScanStrategy
            The strategy.

        Raises
        ------
        ValueError
            If ``block`` has a key that is not a field, or a value is invalid.
        """
        unknown = sorted(set(block) - set(cls.__dataclass_fields__))
        if unknown:
            raise ValueError(f"not keys of the scanning strategy: {unknown}")
        return cls(**block)

    def __post_init__(self):
        if self.ring_phase not in RING_PHASES:
            raise ValueError(f"ring_phase must be one of {RING_PHASES}, got {self.ring_phase!r}")
        spins = self.repointing_hours * 60.0 * self.spin_rpm
        if abs(spins - round(spins)) > 1e-9 or round(spins) < 1:
            raise ValueError(f"repointing_hours x 60 x spin_rpm must be a whole number of spins, got {spins!r}")

    @property
    def spins_per_pointing(self) -> int:
        """Spins (retraced circles) per pointing period: 60 for 1 h at 1 rpm."""
        return round(self.repointing_hours * 60.0 * self.spin_rpm)

    def axes(self, step_hours: float) -> np.ndarray:
        """Unit vectors (ecliptic) of the spin axis every ``step_hours`` of the mission.

        Parameters
        ----------
        step_hours : float
            The time step (hours).

        Returns
        -------
        numpy.ndarray
            Shape (n, 3): the spin axis's unit vectors (ecliptic Cartesian, dimensionless) at
            t = 0, step, ... < ``duration_days``.
        """
        t = np.arange(0.0, self.duration_days, step_hours / 24.0)
        lon0 = 2 * np.pi * t / DAYS_PER_YEAR + np.pi  # anti-Sun longitude
        phase = 2 * np.pi * t / self.cycloid_period_days
        amp = np.radians(self.cycloid_amplitude_deg)
        lat = amp * np.sin(phase)
        lon = lon0 + amp * np.cos(phase)
        return np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=1)

    def spin_axes(self) -> np.ndarray:
        """Spin axis at each coarse time step of ``hit_map``.

        Returns
        -------
        numpy.ndarray
            Shape (n, 3): unit vectors (ecliptic), one per ``step_hours``.
        """
        return self.axes(self.step_hours)

    def pointing_axes(self) -> np.ndarray:
        """Spin axis of each pointing period.

        Returns
        -------
        numpy.ndarray
            Shape (n_pointings, 3): unit vectors (ecliptic), one per ``repointing_hours``.
        """
        return self.axes(self.repointing_hours)


#: The keys of ``noise.scanning`` that make the strategy (rule rms_pool); the block's others are
#: the coarse map's ``nside``, the zones' ``low_zone_fraction`` and the pools' ``pool_size``.
STRATEGY_KEYS = tuple(ScanStrategy.__dataclass_fields__)
#: The layout of the rms pool files (:func:`rms_pools`): raise it when their arrays change.  Rule
#: rms_pool passes it as a param, so that Snakemake remakes the pools of an existing results/
#: (version 2: each map's hit histogram, ``hit_histogram_<zone>``, read by the noise check).
POOL_FORMAT = 2
#: The keys of ``noise.scanning`` that the coarse hit map reads (rule hit_map): its ``nside`` and
#: the strategy's coarse sampling, not the physical scan's repointing, spin and ring phase.
HIT_MAP_KEYS = (
    "nside",
    "duration_days",
    "step_hours",
    "samples_per_ring",
    "opening_angle_deg",
    "cycloid_amplitude_deg",
    "cycloid_period_days",
)


@dataclass(frozen=True)
class Horn:
    """One feed horn: the radius of its scan circle, its phase along it and its detectors.

    Parameters
    ----------
    ring_radius_deg : float
        Its angle from the spin axis (deg): the radius of its scan circle.
    phase_deg : float, optional
        Its phase along the circle relative to the line of sight (deg; default 0).
    detectors : int, optional
        The number of detectors (radiometers or bolometers) behind it, which share its beam
        centre (default 1).
    name : str, optional
        Its label (default ``""``).
    """

    ring_radius_deg: float
    phase_deg: float = 0.0
    detectors: int = 1
    name: str = ""


@dataclass(frozen=True)
class FocalPlane:
    """The horns of one channel and its sample rate.

    Parameters
    ----------
    sample_rate_hz : float
        Samples per second of each detector (Hz).
    horns : tuple of Horn, optional
        The channel's horns (default none).
    """

    sample_rate_hz: float
    horns: tuple = field(default_factory=tuple)

    @classmethod
    def from_config(cls, scan: dict) -> FocalPlane:
        """The focal plane of an ``instrument.<channel>.scan`` block.

        Parameters
        ----------
        scan : dict
            ``sample_rate_hz`` (Hz) and ``horns``: per horn ``ring_radius_deg``, ``phase_deg``
            (deg), ``detectors`` and ``name``.

        Returns
        -------
        FocalPlane
            The channel's horns and sample rate.
        """
        horns = tuple(Horn(float(h["ring_radius_deg"]), float(h["phase_deg"]), int(h["detectors"]), str(h["name"])) for h in scan["horns"])
        return cls(float(scan["sample_rate_hz"]), horns)

    @property
    def n_detectors(self) -> int:
        """The number of detectors of the channel, all horns."""
        return sum(h.detectors for h in self.horns)

    def samples_per_spin(self, strategy: ScanStrategy) -> float:
        """The samples of a detector per spin of the satellite.

        Parameters
        ----------
        strategy : ScanStrategy
            The scan (its ``spin_rpm``).

        Returns
        -------
        float
            sample_rate_hz x 60 / spin_rpm (samples per spin; not necessarily whole).
        """
        return self.sample_rate_hz * 60.0 / strategy.spin_rpm


def _ring_bases(axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal basis (u, v) perpendicular to each spin axis; the spin phase psi is
    measured from u (towards v), u along the ecliptic (s x z)."""
    u = np.cross(axes, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(axes, u)
    return u, v


@dataclass(frozen=True)
class ScanRings:
    """The pointing periods of one channel's scan: spin axes, ring bases and sub-sample phases.

    Parameters
    ----------
    strategy : ScanStrategy
        The scan.
    focal_plane : FocalPlane
        The channel's horns and sample rate.
    axes : numpy.ndarray
        Shape (n, 3): the spin axis of each pointing period (unit vectors, ecliptic).
    u, v : numpy.ndarray
        Shape (n, 3): an orthonormal basis perpendicular to each spin axis; the spin phase is
        measured from u (along the ecliptic) towards v.
    sample_phase : numpy.ndarray
        Shape (n,): the sub-sample phase of each period's sample grid (in samples, [0, 1)).
    """

    strategy: ScanStrategy
    focal_plane: FocalPlane
    axes: np.ndarray
    u: np.ndarray
    v: np.ndarray
    sample_phase: np.ndarray

    @classmethod
    def build(cls, strategy: ScanStrategy, focal_plane: FocalPlane, rng: np.random.Generator | None = None) -> ScanRings:
        """The mission's pointing periods, with their sub-sample phases.

        Parameters
        ----------
        strategy : ScanStrategy
            The scan.
        focal_plane : FocalPlane
            The channel's horns and sample rate.
        rng : numpy.random.Generator, optional
            Draws the sub-sample phases, one uniform number per period; needed for the
            ``random`` ring phase (unused for ``synchronous``, whose phases are 0).

        Returns
        -------
        ScanRings
            One ring per pointing period (:meth:`ScanStrategy.pointing_axes`).

        Raises
        ------
        ValueError
            If the ring phase is ``random`` and no ``rng`` is given.
        """
        axes = strategy.pointing_axes()
        if strategy.ring_phase == "random":
            if rng is None:
                raise ValueError("ring_phase 'random' needs a generator")
            phase = rng.random(len(axes))
        else:
            phase = np.zeros(len(axes))
        return cls.from_axes(strategy, focal_plane, axes, phase)

    @classmethod
    def from_axes(cls, strategy: ScanStrategy, focal_plane: FocalPlane, axes: np.ndarray, sample_phase: np.ndarray) -> ScanRings:
        """The rings of given pointing periods.

        Parameters
        ----------
        strategy : ScanStrategy
            The scan.
        focal_plane : FocalPlane
            The channel's horns and sample rate.
        axes : numpy.ndarray
            Shape (n, 3): the spin axes (unit vectors, ecliptic).
        sample_phase : numpy.ndarray
            Shape (n,): the sub-sample phases (in samples, [0, 1)).

        Returns
        -------
        ScanRings
            The rings, with their bases (u, v).
        """
        axes = np.atleast_2d(np.asarray(axes, dtype=np.float64))
        u, v = _ring_bases(axes)
        return cls(strategy, focal_plane, axes, u, v, np.asarray(sample_phase, dtype=np.float64))


def channel_rings(channel: str, seed: int, scanning: dict, scan: dict | None) -> ScanRings:
    """The pointing periods of one channel's scan, with the sub-sample phases of its own stream.

    The one place that builds a channel's rings from the configuration, so that the flat pools
    (:func:`rms_pools`) and the full-sky hit maps (:func:`psng.sphere.noise.scan_hits`) see the
    same scan: the sub-sample phases come from :func:`psng.seeds.stream` (purpose ``scan``,
    component ``ring_phase``, zone ``all``, index 0), one number per pointing period.

    Parameters
    ----------
    channel : str
        The channel's name (its stream's).
    seed : int
        The configuration's ``seed``.
    scanning : dict
        The :data:`STRATEGY_KEYS` of ``noise.scanning`` (:meth:`ScanStrategy.from_config`).
    scan : dict or None
        ``instrument.<channel>.scan`` (:meth:`FocalPlane.from_config`); None is an error naming it.

    Returns
    -------
    ScanRings
        One ring per pointing period (:meth:`ScanRings.build`).

    Raises
    ------
    ValueError
        If ``scan`` is None (the message names the key), or ``scanning`` is invalid.
    """
    from psng.seeds import stream

    if scan is None:
        raise ValueError(f"config key 'instrument.{channel}.scan': the scanning noise model needs the channel's horns and sample rate")
    strategy = ScanStrategy.from_config(scanning)
    focal_plane = FocalPlane.from_config(scan)
    return ScanRings.build(strategy, focal_plane, stream(seed, "scan", channel, "ring_phase", "all", 0))


def hit_map(strategy: ScanStrategy, nside: int, batch: int = 64) -> np.ndarray:
    """Coarse hits per HEALPix pixel of the whole mission, single boresight (Figure 1, the zones).

    One spin-axis position per ``step_hours``, ``samples_per_ring`` points of the boresight
    ``opening_angle_deg`` from it on each circle.

    Parameters
    ----------
    strategy : ScanStrategy
        The scan (its coarse sampling).
    nside : int
        The HEALPix resolution of the map.
    batch : int, optional
        Spin-axis positions projected at a time (default 64; memory only).

    Returns
    -------
    numpy.ndarray
        Hits (samples, float) per HEALPix pixel, ecliptic coordinates, RING ordering, shape
        (12 nside^2,).
    """
    import healpy as hp

    axes = strategy.spin_axes()
    psi = np.linspace(0.0, 2 * np.pi, strategy.samples_per_ring, endpoint=False)
    cos_o, sin_o = np.cos(np.radians(strategy.opening_angle_deg)), np.sin(np.radians(strategy.opening_angle_deg))
    hits = np.zeros(hp.nside2npix(nside))
    cos_psi, sin_psi = np.cos(psi)[None, :], np.sin(psi)[None, :]
    for start in range(0, len(axes), batch):
        s = axes[start : start + batch]
        u, v = _ring_bases(s)
        # cos(o) s + sin(o) (cos(psi) u + sin(psi) v), component by component
        x, y, z = (cos_o * s[:, c, None] + sin_o * (cos_psi * u[:, c, None] + sin_psi * v[:, c, None]) for c in range(3))
        pix = hp.vec2pix(nside, x.ravel(), y.ravel(), z.ravel())
        hits += np.bincount(pix, minlength=hits.size)
    return hits


def zone_masks(hits: np.ndarray, low_zone_fraction: float) -> dict:
    """Boolean pixel masks of the two noise zones of a hit map.

    ``low`` is the ``low_zone_fraction`` of the sky with most hits (the deep ring of Figure
    1), ``high`` the rest.

    Parameters
    ----------
    hits : numpy.ndarray
        Hits per pixel (e.g. :func:`hit_map`).
    low_zone_fraction : float
        The fraction of the pixels in the low-noise zone, in [0, 1].

    Returns
    -------
    dict
        ``"low"`` and ``"high"`` -> bool array of the shape of ``hits``.
    """
    threshold = np.quantile(hits, 1.0 - low_zone_fraction)
    return {"low": hits >= threshold, "high": hits < threshold}


def patch_projection(lon_deg: float, lat_deg: float, patch: FlatPatch):
    """The gnomonic projection of a patch centred on (lon, lat) (healpy ``GnomonicProj``).

    The convention of the patch grid: pixel [row, col] has its centre at
    x = (col + 1/2) l - L/2, y = (row + 1/2) l - L/2 in the tangent plane.

    Parameters
    ----------
    lon_deg, lat_deg : float
        The patch's centre (deg), in the map's coordinates.
    patch : psng.flatsky.FlatPatch
        The patch geometry (``npix`` pixels of ``pixel_arcmin``).

    Returns
    -------
    healpy.projector.GnomonicProj
        The projection, ``npix`` x ``npix`` pixels of ``pixel_arcmin`` arcmin.
    """
    import healpy as hp

    return hp.projector.GnomonicProj(rot=(lon_deg, lat_deg, 0.0), xsize=patch.npix, ysize=patch.npix, reso=patch.pixel_arcmin)


def pixel_index(proj, vec: np.ndarray, patch: FlatPatch) -> np.ndarray:
    """Flat pixel index (row * npix + col) of unit vectors in the patch, -1 outside it.

    Parameters
    ----------
    proj : healpy.projector.GnomonicProj
        The patch's projection (:func:`patch_projection`).
    vec : numpy.ndarray
        Shape (n, 3): unit vectors.
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    numpy.ndarray
        Shape (n,), int64: each vector's pixel, -1 outside the patch (or behind the tangent
        plane).
    """
    return _pixel_index_xyz(proj, vec[:, 0], vec[:, 1], vec[:, 2], patch)


def _pixel_index_xyz(proj, vx: np.ndarray, vy: np.ndarray, vz: np.ndarray, patch: FlatPatch) -> np.ndarray:
    """:func:`pixel_index` of unit vectors given by their components (each of shape (n,))."""
    x, y = proj.vec2xy(vx, vy, vz)  # NaN behind the tangent plane: outside below
    scale = 1.0 / patch.pixel_rad
    half = patch.npix / 2.0
    col = np.floor(x * scale + half)
    row = np.floor(y * scale + half)
    inside = (col >= 0) & (col < patch.npix) & (row >= 0) & (row < patch.npix)
    return np.where(inside, row * patch.npix + col, -1).astype(np.int64)


#: Samples projected at a time: their (n, 3) temporaries stay in a core's cache.
_SAMPLE_BLOCK = 65536


def _arc_samples(rings: ScanRings, horn: Horn, centre: np.ndarray, radius: float):
    """Unit vectors of the horn's samples within angle ``radius`` of ``centre``, over all
    pointing periods (each sample stands for the spins of its period): an iterator over
    blocks of at most :data:`_SAMPLE_BLOCK` of them, each as its three components (x, y, z),
    each of shape (n,), in sample order."""
    rho = np.radians(horn.ring_radius_deg)
    sc = rings.axes @ centre
    dist = np.arccos(np.clip(sc, -1.0, 1.0))
    sel = np.flatnonzero(np.abs(dist - rho) < radius)
    if sel.size == 0:
        return
    uc, vc = rings.u[sel] @ centre, rings.v[sel] @ centre
    a = np.cos(rho) * sc[sel]
    b = np.sin(rho) * np.hypot(uc, vc)
    psi0 = np.arctan2(vc, uc)
    half_arc = np.arccos(np.clip((np.cos(radius) - a) / b, -1.0, 1.0))
    n_spin = rings.focal_plane.samples_per_spin(rings.strategy)
    step = 2 * np.pi / n_spin
    offset = np.radians(horn.phase_deg)
    delta = rings.sample_phase[sel]
    k_lo = np.ceil((psi0 - half_arc - offset) / step - delta).astype(np.int64)
    k_hi = np.floor((psi0 + half_arc - offset) / step - delta).astype(np.int64)
    count = np.maximum(k_hi - k_lo + 1, 0)
    ring = np.repeat(np.arange(sel.size), count)  # each sample's ring, among the selected
    # the samples k_lo, k_lo + 1, ... of each ring: k = (place in the list) + k_lo - (the ring's first place)
    k_shift = k_lo - (np.cumsum(count) - count)
    # cos(rho) axis + sin(rho) (cos(psi) u + sin(psi) v), component by component from the
    # selected rings' vectors (small tables) and in place
    axis_part = (np.cos(rho) * rings.axes[sel]).T.copy()
    u, v, sin_rho = rings.u[sel].T.copy(), rings.v[sel].T.copy(), np.sin(rho)
    for start in range(0, ring.size, _SAMPLE_BLOCK):
        at = ring[start : start + _SAMPLE_BLOCK]
        k = np.arange(start, start + at.size) + k_shift.take(at)
        part = (k + delta.take(at)) * step + offset  # psi
        cos_psi, sin_psi = np.cos(part), np.sin(part)
        vec = np.empty((3, part.size))
        scratch = np.empty(part.size)
        for c in range(3):
            np.multiply(cos_psi, u[c].take(at), out=vec[c])
            vec[c] += np.multiply(sin_psi, v[c].take(at), out=scratch)
            vec[c] *= sin_rho
            vec[c] += axis_part[c].take(at)
        yield vec


def patch_hits(rings: ScanRings, lon_deg: float, lat_deg: float, patch: FlatPatch) -> np.ndarray:
    """Hits in each pixel of the patch centred on (lon, lat), from the channel's own samples.

    Parameters
    ----------
    rings : ScanRings
        The channel's pointing periods.
    lon_deg, lat_deg : float
        The patch's centre (deg, ecliptic).
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    numpy.ndarray
        Shape (npix, npix), int64: the hits (samples x spins, all detectors of the channel) in
        each pixel.
    """
    proj = patch_projection(lon_deg, lat_deg, patch)
    hits = np.zeros(patch.n_pixels, dtype=np.int64)
    for block, weight in _patch_samples(rings, lon_deg, lat_deg, patch, 0.0):
        pix = _pixel_index_xyz(proj, block[0], block[1], block[2], patch)
        hits += np.bincount(pix[pix >= 0], minlength=patch.n_pixels) * weight
    return hits.reshape(patch.npix, patch.npix)


def _patch_samples(rings: ScanRings, lon_deg: float, lat_deg: float, patch: FlatPatch, margin: float):
    """The blocks of samples (:func:`_arc_samples`) of every horn near the patch centred on
    (lon, lat), to ``margin`` (rad) past its corners, each with its weight (spins x detectors)."""
    import healpy as hp

    centre = hp.ang2vec(lon_deg, lat_deg, lonlat=True)
    half = patch.npix * patch.pixel_rad / 2.0
    radius = np.arctan(np.sqrt(2.0) * half) + 2 * patch.pixel_rad + margin  # the patch's corners, with margin
    for horn in rings.focal_plane.horns:
        weight = rings.strategy.spins_per_pointing * horn.detectors
        for block in _arc_samples(rings, horn, centre, radius):
            yield block, weight


def grid_directions(proj, patch: FlatPatch) -> np.ndarray:
    """Unit vectors of the centres of the patch's pixels, in pixel order (row * npix + col).

    The grid convention of :func:`patch_projection`: pixel [row, col] has its centre at
    x = (col + 1/2) l - L/2, y = (row + 1/2) l - L/2 in the tangent plane.

    Parameters
    ----------
    proj : healpy.projector.GnomonicProj
        The patch's projection (:func:`patch_projection`).
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    numpy.ndarray
        Shape (npix * npix, 3): the directions.
    """
    coords = (np.arange(patch.npix) + 0.5) * patch.pixel_rad - patch.npix * patch.pixel_rad / 2.0
    x, y = np.meshgrid(coords, coords)
    return np.array(proj.xy2vec(x.ravel(), y.ravel())).T


def patch_hits_healpix(rings: ScanRings, lon_deg: float, lat_deg: float, patch: FlatPatch, nside: int) -> np.ndarray:
    """Hits of a patch counted in HEALPix pixels of ``nside``, put on its grid by nearest pixel.

    The patch is centred on (lon, lat).

    The channel's own samples (those of :func:`patch_hits`) are binned in the HEALPix pixels
    (NESTED) that hold the centres of the patch's pixels; each patch pixel takes the hits of the
    HEALPix pixel holding its centre (:func:`grid_directions`), as a gnomonic view of a HEALPix
    map does (healpy ``gnomview``): a map made at ``nside`` and projected onto the 3' grid,
    without interpolation.

    Parameters
    ----------
    rings : ScanRings
        The channel's pointing periods.
    lon_deg, lat_deg : float
        The patch's centre (deg, ecliptic).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    nside : int
        The HEALPix resolution of the hit map (e.g. 1024: 3.4' pixels, 2048: 1.7').

    Returns
    -------
    numpy.ndarray
        Shape (npix, npix), int64: the hits (samples x spins, all detectors) of the HEALPix
        pixel under each patch pixel.
    """
    import healpy as hp

    grid = grid_directions(patch_projection(lon_deg, lat_deg, patch), patch)
    local, under = np.unique(hp.vec2pix(nside, grid[:, 0], grid[:, 1], grid[:, 2], nest=True), return_inverse=True)
    counts = np.zeros(local.size, dtype=np.int64)
    for block, weight in _patch_samples(rings, lon_deg, lat_deg, patch, hp.max_pixrad(nside)):  # the corners' cells
        pix = hp.vec2pix(nside, block[0], block[1], block[2], nest=True)
        at = np.minimum(np.searchsorted(local, pix), local.size - 1)
        held = local[at] == pix
        counts += np.bincount(at[held], minlength=local.size) * weight
    return counts[under.reshape(-1)].reshape(patch.npix, patch.npix)


def hit_pool(rings: ScanRings, coarse_hits: np.ndarray, zone: np.ndarray, n_maps: int, patch: FlatPatch, rng: np.random.Generator):
    """Hit maps of ``n_maps`` patches centred at random pixels of ``zone``, and their centres.

    Parameters
    ----------
    rings : ScanRings
        The channel's pointing periods.
    coarse_hits : numpy.ndarray
        The coarse hit map (:func:`hit_map`; its size gives the nside).
    zone : numpy.ndarray
        A bool mask of the coarse map's pixels (:func:`zone_masks`).
    n_maps : int
        The number of patches, at most the zone's pixels (drawn without replacement).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    rng : numpy.random.Generator
        Draws the centres.

    Returns
    -------
    maps : numpy.ndarray
        Shape (n_maps, npix, npix), int64: the hits per pixel (:func:`patch_hits`).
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

    The noise of a pixel with N hits is Gaussian with variance v = c^2 / N (:func:`rms_from_hits`:
    rms = c / sqrt(N), c fixed by the pool's mean rms ``mean_rms``).  Over the n pixels of a map
    the noise n_p = sqrt(v_p) g_p has <n^2> = E(v) and <n^4> = 3 E(v^2), so

        K4 = 3 Var(v),   K4 / sigma^4 = 3 Var(1/N) / E(1/N)^2

    (E and Var over the map's pixels, i.e. weighted by the histogram; exact for any distribution
    of N, with no large-N or Poisson approximation).  A patch's k4 is the sample cumulant
    m4 - 3 m2^2 of its n pixels (:func:`psng.filters.statistics.moments`): its mean is K4 to
    O(1/n) and its variance, to leading order in 1/n (delta method; Var(g^4) = 96,
    Var(g^2) = 2, Cov(g^4, g^2) = 12),

        Var(k4) = [96 E(v^4) + 72 E(v)^2 E(v^2) - 144 E(v) E(v^3)] / n   (24 v^4 / n if uniform).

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


def coarse_hit_map(scanning: dict) -> np.ndarray:
    """The coarse hit map of rule hit_map (:func:`hit_map`), logged with its totals.

    Parameters
    ----------
    scanning : dict
        The :data:`HIT_MAP_KEYS` of ``noise.scanning`` (``nside`` and the strategy's,
        :meth:`ScanStrategy.from_config`).

    Returns
    -------
    numpy.ndarray
        Hits (samples) per HEALPix pixel, ecliptic coordinates, RING ordering.
    """
    import time

    nside = scanning["nside"]
    strategy = ScanStrategy.from_config({k: v for k, v in scanning.items() if k != "nside"})
    t0 = time.perf_counter()
    hits = hit_map(strategy, nside)
    print(f"nside {nside}: {hits.sum():.3g} samples, mean {hits.mean():.1f} hits per pixel, min {hits.min():.0f}, max {hits.max():.0f}")
    print(f"{time.perf_counter() - t0:.1f} s")
    return hits


def hits_figure(hits: np.ndarray, path) -> None:
    """Figure 1: log10 of the coarse hits on a Mollweide view in ecliptic coordinates.

    A pixel with no hit is drawn as one.

    Parameters
    ----------
    hits : numpy.ndarray
        The coarse hit map (:func:`coarse_hit_map`).
    path : str or pathlib.Path
        The file written (PNG, 120 dpi).
    """
    import healpy as hp
    import matplotlib.pyplot as plt

    hp.mollview(np.log10(np.maximum(hits, 1)), title="log10 hits, simulated scan (ecliptic coordinates)", unit="log10 hits", cmap="viridis")
    hp.graticule(dpar=30, dmer=60, alpha=0.4)
    plt.savefig(path, dpi=120, bbox_inches="tight")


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

    Per zone, ``pool_size`` patches centred at random pixels of the zone (:func:`zone_masks` of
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
        The coarse hit map (:func:`coarse_hit_map`).
    channel : str
        The channel's name (its streams').
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    seed : int
        The configuration's ``seed``.
    scanning : dict
        The :data:`STRATEGY_KEYS` of ``noise.scanning`` (:meth:`ScanStrategy.from_config`).
    scan : dict or None
        ``instrument.<channel>.scan`` (:meth:`FocalPlane.from_config`); None is an error naming it.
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
