"""Anisotropic noise from a Planck-like scanning strategy (section 3 and Figure 1 of the paper).

The scan (:class:`ScanStrategy`, :class:`FocalPlane`), the all-sky :func:`hit_map` (Figure 1, the noise zones)
and a patch's hits :func:`patch_hits`.  The scan's numbers and how hits are counted: ``docs/models.md``,
"Anisotropic noise from the scanning strategy"; the rms-map pools: :mod:`psng.sky.rms_pool`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from psng.flatsky import FlatPatch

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
    "coarse_hit_map",
    "hits_figure",
    "patch_projection",
    "pixel_index",
    "patch_hits",
    "sample_directions",
    "grid_directions",
    "patch_hits_healpix",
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
#: The layout of the rms pool files (:func:`psng.sky.rms_pool.rms_pools`): raise it when their arrays change.  Rule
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
    (:func:`psng.sky.rms_pool.rms_pools`) and the full-sky hit maps (:func:`psng.sphere.noise.scan_hits`) see the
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

    Examples
    --------
    >>> import numpy as np
    >>> from psng.sky.scanning import zone_masks
    >>> zones = zone_masks(np.array([1, 2, 3, 4, 5, 6]), low_zone_fraction=1 / 3)
    >>> zones["low"].tolist()
    [False, False, False, False, True, True]
    """
    threshold = np.quantile(hits, 1.0 - low_zone_fraction)
    return {"low": hits >= threshold, "high": hits < threshold}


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


def sample_directions(psi: np.ndarray, ring: np.ndarray, axis_part: np.ndarray, u: np.ndarray, v: np.ndarray, sin_rho: float) -> np.ndarray:
    """The unit vectors cos(rho) s + sin(rho) (cos(psi) u + sin(psi) v) of a horn's samples.

    The patches' (:func:`patch_hits`) and the sphere's (:func:`psng.sphere.noise.ring_samples`)
    samples are made by this one function, so they are the same bits.

    Parameters
    ----------
    psi : numpy.ndarray
        Each sample's spin phase (rad).
    ring : numpy.ndarray
        Each sample's ring, an index into the per-ring tables.
    axis_part : numpy.ndarray
        cos(rho) s of each ring, shape (3, rings) (dimensionless).
    u, v : numpy.ndarray
        Each ring's basis, shape (3, rings) (dimensionless).
    sin_rho : float
        The sine of the horn's ring radius rho.

    Returns
    -------
    numpy.ndarray
        Shape (3, samples): the unit vectors (dimensionless).
    """
    cos_psi, sin_psi = np.cos(psi), np.sin(psi)
    vec = np.empty((3, psi.size))
    scratch = np.empty(psi.size)
    for c in range(3):
        np.multiply(cos_psi, u[c].take(ring), out=vec[c])
        vec[c] += np.multiply(sin_psi, v[c].take(ring), out=scratch)
        vec[c] *= sin_rho
        vec[c] += axis_part[c].take(ring)
    return vec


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
        yield sample_directions(part, at, axis_part, u, v, sin_rho)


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
