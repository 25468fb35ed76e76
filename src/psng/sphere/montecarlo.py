"""The paper's Monte Carlo on the whole sphere: one full sky of a channel, every case of it.

A job is one channel and one sky (a seed), its statistics on the kept sky and its regions
(:func:`psng.sphere.regions.region_statistics`).  The model: ``docs/models.md``, "The whole sphere";
a job's peak memory: ``benchmarks/sphere_montecarlo.py``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa

from psng.filters.statistics import STATISTICS
from psng.io import PATCH_SCHEMA
from psng.labels import CASE_GAUSSIAN, CASE_NOSOURCES, MHW_ORDERS, case_label, mhw_label
from psng.seeds import stream
from psng.sphere.filters import SphereKernel, analysis, map_window, synthesis
from psng.sphere.healpix import gaussian_alm, lmax_of
from psng.sphere.regions import WHOLE_SKY, WHOLE_SKY_ZONE, Regions, region_statistics
from psng.sphere.sources import point_source_alm, uniform_directions
from psng.units import flux_to_temperature_factor

__all__ = [
    "SET_SPHERE",
    "SPHERE_SCHEMA",
    "SPHERE_STREAM",
    "FilterColumn",
    "filter_columns",
    "profile_radius",
    "SourceProfiles",
    "SphereSky",
    "simulate_sky",
]

#: The ``sim_set`` of the rows of the full-sky Monte Carlo.
SET_SPHERE = "sphere"
#: The ``purpose`` of its random streams (independent of the flat sets').
SPHERE_STREAM = "sphere"
#: The stream label standing for "every channel" (CMB and foreground fields are one sky).
ALL_CHANNELS = "all"

#: The per-region rows: the flat contract (:data:`psng.io.PATCH_SCHEMA`) plus the region
#: (its NESTED superpixel of ``region_nside``, -1 the whole kept sky), the sky (the job's
#: seed index; ``half_sky`` is the same: a sky's kept sky is the paper's half sky), nside
#: and the number of pixels the statistics are over.
SPHERE_SCHEMA = pa.schema(
    list(PATCH_SCHEMA)
    + [
        pa.field("region", pa.int32(), nullable=False),
        pa.field("sky", pa.int32(), nullable=False),
        pa.field("nside", pa.int32(), nullable=False),
        pa.field("n_pixels", pa.int64(), nullable=False),
    ]
)


@dataclass(frozen=True)
class FilterColumn:
    """One filter of the job: MHWn at scale R = R_opt + offset (arcmin), and its kernel.

    Parameters
    ----------
    filter : str
        ``mhw1``, ``mhw2`` or ``mhw3``.
    scale_arcmin : float
        The scale R = R_opt + offset (arcmin).
    offset_arcmin : float
        R - R_opt (arcmin; 0 at the tests' optimal scale).
    kernel : psng.sphere.filters.SphereKernel
        The MHWn at R with the map's window W_l (not compared).
    """

    filter: str
    scale_arcmin: float
    offset_arcmin: float
    kernel: SphereKernel = field(compare=False, repr=False)


def filter_columns(scales: dict, offsets, window_l: np.ndarray) -> list[FilterColumn]:
    """The MHW1-3 of the job at R_opt + each offset (the cumulant fit's columns, the tests' at 0).

    Parameters
    ----------
    scales : dict
        ``mhw1`` ... ``mhw3`` -> the optimal scale R_opt on the sphere (arcmin).
    offsets : sequence of float
        R - R_opt (arcmin); 0 must be among them (the tests' scale).
    window_l : numpy.ndarray
        W_l = b_l w_l of the map, l = 0 ... lmax (dimensionless).

    Returns
    -------
    list of FilterColumn
        Ordered by filter, then offset.

    Raises
    ------
    ValueError
        If 0 is not an offset or a scale R_opt + offset is not positive.
    """
    offsets = [float(o) for o in offsets]
    if 0.0 not in offsets:
        raise ValueError(f"the offsets {offsets} must include 0 (the optimal scale of the tests)")
    out = []
    for n in MHW_ORDERS:
        name = mhw_label(n)
        for off in offsets:
            r = float(scales[name]) + off
            if not r > 0:
                raise ValueError(f"{name}: R_opt {scales[name]} + offset {off} arcmin is not a positive scale")
            out.append(FilterColumn(name, r, off, SphereKernel.mhw(n, r, window_l)))
    return out


def profile_radius(kernel: SphereKernel, tolerance: float = 1e-7, n_grid: int = 4096) -> float:
    """The radius (rad) within which a source's filtered profile K(theta) holds all but ``tolerance`` of int K^2 dOmega.

    int K^2 dOmega (sr^-1) is the Parseval sum sum_l (2l + 1) / (4 pi) k_l^2.  The profile is
    evaluated on ``n_grid`` angles up to 40 times the kernel's width (sqrt(R^2 + gamma^2) from
    the band of k_l) and the cumulative int K^2 2 pi sin theta dtheta read off; K^3 and K^4,
    more concentrated, converge within the same radius.

    Parameters
    ----------
    kernel : SphereKernel
        The filter and the map's window (k_l = f_l W_l).
    tolerance : float, optional
        The fraction of int K^2 dOmega allowed outside (dimensionless; default 1e-7).
    n_grid : int, optional
        Angles of the search (default 4096).

    Returns
    -------
    float
        The radius theta (rad); the end of the search grid if the tolerance is not reached.
    """
    ell = np.arange(kernel.lmax + 1)
    k2 = (2 * ell + 1) / (4 * np.pi) * kernel.k_l**2
    total = float(k2.sum())
    l_mean = max(float((k2 * ell).sum() / total), 1.0)
    theta = np.linspace(0.0, min(np.pi, 40.0 / l_mean), n_grid)
    k = kernel.profile(theta)
    inner = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] ** 2 * np.sin(theta[1:]) + k[:-1] ** 2 * np.sin(theta[:-1])) * np.diff(theta))])
    inner *= 2.0 * np.pi
    reached = np.flatnonzero(inner >= (1.0 - tolerance) * total)
    return float(theta[reached[0]] if reached.size else theta[-1])


class SourceProfiles:
    """Bright sources added to filtered maps where they are: g S K_j(n . n_0) for each filter j.

    K_j on a fine grid of angles (spacing ``radius`` / ``n_grid``; linear interpolation, a
    relative error below 1e-6 of the peak at the default grid) up to the largest
    :func:`profile_radius` of the filters; the kept pixels within that radius of each source
    by ``healpy.query_disc``, their exact angles from the pixel centres' vectors.  The
    (source, pixel) pairs are found once and serve every filter, stored compactly (the kept
    pixel's index as int32, the angle as float32: 8 bytes a pair; float32 moves an angle by < 1e-7 of itself, a thousandth of the
    profile grid's spacing).  A filter's map of a run of sources is summed by ``numpy.bincount``
    in blocks of whole sources of at most :attr:`BLOCK_PAIRS` pairs (a few tens of MB of
    temporaries, whatever the run): the blocks are fixed by the sources' order alone, so the
    order of summation, and the bits, do not depend on the machine.

    Parameters
    ----------
    kernels : sequence of SphereKernel
        The filters (with the map's window).
    regions : Regions
        The kept sky (pixels outside it are not evaluated).
    theta, phi : numpy.ndarray
        The sources' colatitudes and longitudes (rad), in the order their runs are taken.
    tolerance : float, optional
        :func:`profile_radius`'s tolerance (dimensionless; default 1e-7).
    n_grid : int, optional
        Angles of the tabulated profiles (default 20000).
    """

    #: The most (source, pixel) pairs summed by one ``numpy.bincount`` (a source with more is a
    #: block of its own): three float64 temporaries of 32 MiB each.
    BLOCK_PAIRS = 1 << 22

    def __init__(self, kernels, regions: Regions, theta, phi, tolerance: float = 1e-7, n_grid: int = 20000):
        import healpy as hp

        self.n_kept = regions.n_kept
        self.radius = max(profile_radius(k, tolerance) for k in kernels)
        self.grid = np.linspace(0.0, self.radius, n_grid)
        self.profiles = np.stack([k.profile(self.grid) for k in kernels])
        kept_index = regions.kept_index()
        where, angle, start = [], [], [0]
        for vec in hp.ang2vec(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float)).reshape(-1, 3):
            pix = hp.query_disc(regions.nside, vec, self.radius)
            index = kept_index[pix]
            inside = index >= 0
            pix, index = pix[inside], index[inside]
            cos = np.clip(np.array(hp.pix2vec(regions.nside, pix)).T @ vec, -1.0, 1.0) if pix.size else np.empty(0)
            where.append(index)
            angle.append(np.arccos(cos))
            start.append(start[-1] + index.size)
        if regions.n_kept >= np.iinfo(np.int32).max:
            raise ValueError(f"{regions.n_kept} kept pixels do not fit the int32 pixel index of SourceProfiles")
        self.where = np.concatenate(where).astype(np.int32) if where else np.empty(0, dtype=np.int32)
        self.angle = np.concatenate(angle).astype(np.float32) if angle else np.empty(0, dtype=np.float32)
        self.start = np.asarray(start, dtype=np.int64)

    @property
    def pairs(self) -> int:
        """The number of (source, kept pixel) pairs evaluated."""
        return int(self.where.size)

    def field(self, j: int, first: int, stop: int, amplitude: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The filtered map (kept pixels) of sources ``first`` ... ``stop`` - 1 through filter j.

        sum_i amplitude_i K_j(theta_i): a source g S delta(n, n_0) (eq. 28) seen through the
        kernel k_l = f_l W_l, K_j its real-space profile (sr^-1).

        Parameters
        ----------
        j : int
            The filter's index in ``kernels``.
        first, stop : int
            The sources ``first`` ... ``stop`` - 1, in the order of ``theta``, ``phi``.
        amplitude : numpy.ndarray
            Shape (stop - first,): g S of those sources ((Delta T / T) sr; g of eq. 28 in
            sr Jy^-1, S in Jy).
        out : numpy.ndarray, optional
            Shape (n_kept,), float64: a map the sources are added to in place (and returned);
            default a new map of zeros.

        Returns
        -------
        numpy.ndarray
            Shape (n_kept,), float64: ``out`` plus the sources' filtered map at the kept pixels,
            in :attr:`Regions.order` (Delta T / T).

        Raises
        ------
        ValueError
            If ``amplitude`` is not one value per source, or ``out`` not a float64 kept-sky map.
        """
        amplitude = np.asarray(amplitude, dtype=float)
        if amplitude.shape != (stop - first,):
            raise ValueError(f"{amplitude.shape} amplitudes for the {stop - first} sources {first} ... {stop - 1}")
        if out is None:
            out = np.zeros(self.n_kept)
        elif out.shape != (self.n_kept,) or out.dtype != np.float64:
            raise ValueError(f"out is {out.dtype} {out.shape}, not float64 ({self.n_kept},)")
        a = int(first)
        while a < stop:
            # the longest run of whole sources from a with at most BLOCK_PAIRS pairs (at least one source)
            b = int(np.searchsorted(self.start, self.start[a] + self.BLOCK_PAIRS, side="right")) - 1
            b = min(max(b, a + 1), int(stop))
            lo, hi = int(self.start[a]), int(self.start[b])
            if hi > lo:
                weights = np.repeat(amplitude[a - first : b - first], np.diff(self.start[a : b + 1]))
                weights *= np.interp(self.angle[lo:hi], self.grid, self.profiles[j])
                out += np.bincount(self.where[lo:hi], weights=weights, minlength=self.n_kept)
            a = b
        return out


@dataclass
class SphereSky:
    """What a job of the full-sky Monte Carlo needs (module docstring).

    Parameters
    ----------
    channel : psng.sky.instrument.Channel
        The channel (beam, frequency).
    nside : int
        The map's HEALPix resolution; lmax = 3 nside - 1.
    cl : numpy.ndarray
        CMB C_l to at least lmax ((Delta T / T)^2 sr).
    pixel_window : numpy.ndarray or None
        w_l of the map's pixels to at least lmax (dimensionless; None: sampled at pixel
        centres).
    rms : numpy.ndarray
        Shape (12 nside^2,): noise rms per RING pixel (Delta T / T); float32 is enough (the
        jobs hold it so: a rounding of < 6e-8 of itself, and half the memory), the noise is
        drawn in float64.
    regions : Regions
        The kept sky and its regions.
    columns : list of FilterColumn
        The filters (:func:`filter_columns`).
    counts : psng.sky.counts.SourceCounts or None
        The source counts (None: no flux-limit case).
    flux_limits_jy : sequence of float
        The flux limits S_lim (Jy).
    foregrounds : callable, optional
        sky index -> the channel's foreground map before the beam (RING, Delta T / T); None:
        no foregrounds (the ``nosources`` case is then CMB + noise).
    iterations : int, optional
        Jacobi iterations of the analyses (default 3, healpy's).
    nthreads : int, optional
        Threads of ducc0's transforms (the job's cores): the harmonic transforms give the same
        bits on any number of threads; the non-uniform transform of the faint sources does not
        (its sums are split between threads: 1e-15 relative), so it always runs on one.
    """

    channel: object
    nside: int
    cl: np.ndarray
    pixel_window: np.ndarray | None
    rms: np.ndarray
    regions: Regions
    columns: list
    counts: object | None
    flux_limits_jy: tuple
    foregrounds: object | None = None
    iterations: int = 3
    nthreads: int = 1

    @property
    def lmax(self) -> int:
        """The band limit of the map and its a_lm, lmax = 3 nside - 1."""
        return lmax_of(self.nside)

    @property
    def window_l(self) -> np.ndarray:
        """The map's window W_l = b_l w_l, l = 0 ... lmax (dimensionless, :func:`psng.sphere.filters.map_window`)."""
        return map_window(self.channel.fwhm_arcmin, self.lmax, None if self.pixel_window is None else self.pixel_window[: self.lmax + 1])


def _rows(
    stats: np.ndarray, case: str, flux_limit, component: str, column: FilterColumn, channel: str, regions: Regions, sky: int, n_sources
) -> dict:
    n = regions.n_regions
    out = {
        "sim_set": [SET_SPHERE] * (n + 1),
        "channel": [channel] * (n + 1),
        "case": [case] * (n + 1),
        "flux_limit_jy": [flux_limit] * (n + 1),
        "zone": list(regions.zones) + [WHOLE_SKY_ZONE],
        "patch": list(range(n + 1)),
        "half_sky": [sky] * (n + 1),
        "component": [component] * (n + 1),
        "filter": [column.filter] * (n + 1),
        "scale_arcmin": [column.scale_arcmin] * (n + 1),
        "scale_offset_arcmin": [column.offset_arcmin] * (n + 1),
        "dwt_level": [None] * (n + 1),
        "dwt_band": [None] * (n + 1),
        "n_sources": [n_sources] * (n + 1),
        "region": [int(r) for r in regions.superpixels] + [WHOLE_SKY],
        "sky": [sky] * (n + 1),
        "nside": [regions.nside] * (n + 1),
        "n_pixels": [regions.region_pixels] * n + [regions.n_kept],
    }
    for i, name in enumerate(STATISTICS):
        out[name] = stats[:, i]
    return out


def simulate_sky(job: SphereSky, seed: int, sky: int, clock: dict | None = None) -> pa.Table:
    """Every case of one full sky of one channel: the rows of each region and of the kept sky.

    Parameters
    ----------
    job : SphereSky
        The channel, map and model inputs.
    seed : int
        The run's master seed (:mod:`psng.seeds`).
    sky : int
        The sky's index (>= 0): its streams are ``SeedSequence(seed, (sphere, channel or all,
        component, "sky", sky))`` (:func:`psng.seeds.stream`).
    clock : dict, optional
        Filled with the seconds spent in ``generate``, ``transforms`` and ``statistics``.

    Returns
    -------
    pyarrow.Table
        Rows of :data:`SPHERE_SCHEMA`: per case, component, filter and region (and the whole
        kept sky, ``region`` -1).
    """
    import healpy as hp

    clock = {} if clock is None else clock
    for key in ("generate", "transforms", "statistics"):
        clock.setdefault(key, 0.0)
    t = time.perf_counter()

    def tick(key):
        nonlocal t
        now = time.perf_counter()
        clock[key] += now - t
        t = now

    nside, lmax, name = job.nside, job.lmax, job.channel.name
    window = job.window_l
    g = float(flux_to_temperature_factor(job.channel.frequency_ghz))
    regions = job.regions
    # --- generate each component and take its a_lm at once (one full-sky pixel map at a time) ---
    threads = int(job.nthreads)
    a_cmb = hp.almxfl(gaussian_alm(stream(seed, SPHERE_STREAM, ALL_CHANNELS, "cmb", "sky", sky), job.cl, lmax), window)
    noise = job.rms * stream(seed, SPHERE_STREAM, name, "noise", "sky", sky).standard_normal(job.rms.size)
    tick("generate")
    a_noise = analysis(noise, lmax, job.iterations, threads)
    del noise
    tick("transforms")
    a_fg = None
    if job.foregrounds is not None:
        fg_map = job.foregrounds(sky)
        tick("generate")
        a_fg = hp.almxfl(analysis(fg_map, lmax, job.iterations, threads), window)
        del fg_map
        tick("transforms")
    limits = sorted(float(s) for s in job.flux_limits_jy) if job.counts is not None else []
    a_faint = None
    if limits:
        rng = stream(seed, SPHERE_STREAM, name, "sources", "sky", sky)
        flux = job.counts.sample(rng, 4.0 * np.pi)
        theta, phi = uniform_directions(rng, flux.size)
        faint = flux < limits[0]
        tick("generate")
        a_faint = hp.almxfl(point_source_alm(theta[faint], phi[faint], g * flux[faint], lmax, 1), window)
        tick("transforms")
    if limits:
        bright = np.flatnonzero(~faint & (flux < limits[-1]))
        bright = bright[np.argsort(flux[bright], kind="stable")]  # increasing flux: each limit a leading run
        runs = np.searchsorted(flux[bright], limits, side="left")  # bright sources below each limit
        profiles = SourceProfiles([c.kernel for c in job.columns], regions, theta[bright], phi[bright])
        print(f"{name} sky {sky}: {flux.size} sources, {int(faint.sum())} below {limits[0]} Jy (harmonic),", end=" ")
        print(
            f"{bright.size} up to {limits[-1]} Jy (profiles within {np.degrees(profiles.radius) * 60:.1f}', {profiles.pairs} pixel pairs)"
        )
    tick("generate")

    tables = []

    rings, position = regions.kept_rings  # only the kept sky's rings are synthesised

    def filtered(alm, f):
        return synthesis(hp.almxfl(alm, f), nside, lmax, threads, rings=rings)[position]

    for j, column in enumerate(job.columns):
        f = column.kernel.filter_l

        def add(stats_of, case, flux_limit, component, n_sources=None, column=column):
            rows = _rows(region_statistics(stats_of, regions), case, flux_limit, component, column, name, regions, sky, n_sources)
            tables.append(pa.Table.from_pydict(rows).select(SPHERE_SCHEMA.names).cast(SPHERE_SCHEMA))

        # one filtered map at a time, summed in place (memory: a few kept-sky maps at any nside)
        background = filtered(a_cmb, f)
        tick("transforms")
        add(background, CASE_GAUSSIAN, None, "cmb")
        noise_map = filtered(a_noise, f)
        tick("transforms")
        add(noise_map, CASE_GAUSSIAN, None, "noise")
        background += noise_map
        del noise_map
        add(background, CASE_GAUSSIAN, None, "total")
        tick("statistics")
        if a_fg is not None:
            fg_map = filtered(a_fg, f)
            tick("transforms")
            add(fg_map, CASE_NOSOURCES, None, "foregrounds")
            background += fg_map
            del fg_map
        add(background, CASE_NOSOURCES, None, "total")
        tick("statistics")
        if limits:
            sources = filtered(a_faint, f)
            tick("transforms")
            done = 0
            for s_lim, upto in zip(limits, runs, strict=True):
                if upto > done:
                    profiles.field(j, done, int(upto), g * flux[bright[done:upto]], out=sources)
                    done = int(upto)
                n_src = int(np.count_nonzero(flux < s_lim))
                add(sources, case_label(s_lim), s_lim, "sources", n_src)
                total = background + sources
                add(total, case_label(s_lim), s_lim, "total", n_src)
                del total
            del sources
            tick("statistics")
    return pa.concat_tables(tables)
