"""One Monte Carlo job: simulate patches, filter them, measure their statistics.

Each row is one component under one filter as it enters the total map.  The model: ``docs/models.md``, "The
flat patch"; what each set records :mod:`psng.simulation.products`, a job's inputs :mod:`psng.simulation.inputs`,
the rule's job :mod:`psng.simulation.jobs`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import pyarrow as pa

from psng.filters.statistics import KERNEL, STATISTICS, crop_border, from_moments, moments
from psng.filters.wavelets import mhw_transfer
from psng.flatsky import FlatPatch, cl_on_grid, forward, inverse
from psng.integrity import job_identity
from psng.io import PATCH_SCHEMA, column, string_column
from psng.seeds import stream
from psng.simulation.background import Background, BackgroundFiles, counts_identity, write_background
from psng.simulation.inputs import SimJob, SkyInputs
from psng.simulation.products import Product, dwt_moments, products_for
from psng.sky.counts import SourceCounts
from psng.sky.foregrounds import ForegroundPool
from psng.sky.instrument import Channel
from psng.sky.noise import NoiseModel, noise_map
from psng.sky.sources import PointSources, draw_point_sources
from psng.units import arcmin_to_rad

__all__ = [
    "MAP_DTYPE",
    "BACKGROUND_COMPONENTS",
    "simulate_chunk",
    "simulate_background",
    "background_identity",
    "total_pixel_moments",
    "example_maps",
]

#: The precision of the simulated maps and their transforms; the random draws, the pixel-level
#: sums and the moments are float64 in either.  float32 changes every statistic by under 1e-3
#: of its patch scatter (tests/test_simulate.py) and makes the transforms cheaper
#: (``benchmarks/bench_patch.py --dtype`` compares the two); float64 stays an option.
MAP_DTYPE = np.float32


#: The components that do not depend on the case (the flux limit): in a set of several cases,
#: :func:`simulate_background` draws them once per patch for every case's job.
BACKGROUND_COMPONENTS = ("cmb", "noise", "foregrounds")


def simulate_chunk(
    job: SimJob,
    channel: Channel,
    patch: FlatPatch,
    sky: SkyInputs,
    seed: int,
    *,
    daubechies=(),
    border: int = 0,
    timings: dict | None = None,
    outputs: dict | None = None,
    background: BackgroundFiles | None = None,
    background_config: dict | None = None,
) -> pa.Table:
    """Simulate the patches of ``job`` for ``channel`` and return their rows.

    Components are drawn from the streams of :func:`psng.seeds.stream` keyed by
    (seed, sim_set, channel, component, zone, patch), so a patch is identical in every
    case of its set and in every chunking.  With ``background``, the case-independent part
    is read instead of drawn; either way the rows are the same numbers
    (tests/test_simulate.py).

    Parameters
    ----------
    job : SimJob
        The set, case, zone and patches.
    channel : psng.sky.instrument.Channel
        The channel (beam FWHM in arcmin, frequency in GHz).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    sky : SkyInputs
        What the patches are drawn from.
    seed : int
        The workflow's seed.
    daubechies : sequence of str, optional
        The DWT wavelets of the :data:`DWT_SETS` (default none).
    border : int, optional
        Pixels left out at each edge of the statistics (default 0).
    timings : dict, optional
        If given, accumulates the seconds spent in "generation", "filtering" and "statistics".
    outputs : dict, optional
        Component -> scales; replaces the set's :data:`psng.simulation.products.OUTPUTS` (default the set's).
    background : psng.simulation.background.BackgroundFiles, optional
        The case-independent part of the same patches (set, channel, zone), as
        :func:`simulate_background` wrote it; default None: each patch's is drawn here.
    background_config : dict, optional
        The configuration slice that the background job of these patches was given
        (:func:`psng.simulation.jobs.background_config`), which its files must record (default None: not checked).

    Returns
    -------
    pyarrow.Table
        One row per patch and :class:`Product`, in :data:`psng.io.PATCH_SCHEMA`: k2,
        k3, k4 ((Delta T / T)^2, ^3, ^4), skewness and kurtosis (dimensionless).

    Raises
    ------
    ValueError
        If the case has a flux limit but no counts model, or a flux limit above the model's
        S_max; if the gaussian set is given foregrounds; or if ``background`` is not this
        job's (:meth:`psng.simulation.background.BackgroundFiles.check`).
    """
    sim_set, case, flux_limit_jy = job.sim_set, job.case, job.flux_limit_jy
    counts, foregrounds = sky.counts, sky.foregrounds
    has_sources = flux_limit_jy is not None
    if has_sources and counts is None:
        raise ValueError(f"case {case!r} has a flux limit but no counts model was given")
    if has_sources and flux_limit_jy > counts.s_max_jy:
        raise ValueError(f"flux limit {flux_limit_jy} Jy above the counts model's s_max_jy={counts.s_max_jy}")
    if foregrounds is not None and sim_set == "gaussian":
        raise ValueError("the gaussian set is CMB + noise only: it takes no foregrounds")
    products = products_for(sim_set, has_sources, sky.scales, foregrounds is not None, daubechies, patch.npix, outputs)
    sim = _Simulator(channel, patch, sky, flux_limit_jy, products, border, timings)
    if background is not None:
        its_counts = counts if has_sources else None
        expected = background_identity(job, channel, seed, sim.background_labels, border, its_counts, background_config)
        background.check(expected)

    patch_indices = np.asarray(list(job.patches), dtype=np.int64)
    central = np.empty((patch_indices.size, len(products), 3))  # mu2, mu3, mu4 of each row
    n_sources = np.zeros(patch_indices.size, dtype=np.int64)
    for row, index in enumerate(patch_indices):
        key = _stream_key(job, seed, channel, index)
        if background is None:
            all_sources = sim.all_sources(key) if has_sources else None
            bg = sim.background(key, all_sources)
        else:  # the sources as the background job drew them (from the same stream)
            bg = background.read(row, sim.work.total_obs)
            all_sources = bg.sources
            sim.clock.lap("generation")
        n_sources[row] = sim.patch_moments(bg, all_sources, central[row])
    stats = from_moments(central)
    sim.clock.lap("statistics")

    return _rows_table(products, stats, n_sources, sim_set, channel.name, case, flux_limit_jy, job.zone, patch_indices, job.half_sky_size)


def simulate_background(
    job: SimJob,
    channel: Channel,
    patch: FlatPatch,
    sky: SkyInputs,
    seed: int,
    spectra_path,
    rows_path,
    *,
    border: int = 0,
    timings: dict | None = None,
    config: dict | None = None,
) -> None:
    """Write the case-independent part of the patches of ``job`` for every case of the set.

    For :func:`simulate_chunk` of every case of the set, per patch: the observed spectrum of
    CMB + noise + foregrounds, the rows of those components (:data:`BACKGROUND_COMPONENTS`),
    and what the total ``pixel`` row needs of their pixel-level sum (its mean and central
    moments, and its values at the pixels of the patch's sources:
    :func:`total_pixel_moments`), in the files of :mod:`psng.simulation.background`.

    Parameters
    ----------
    job : SimJob
        The set, zone and patches (its case is not used).
    channel : psng.sky.instrument.Channel
        The channel.
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    sky : SkyInputs
        What the patches are drawn from; ``sky.counts`` is the set's counts model (the sources
        are drawn, uncut, only for their pixels; None: no sources in the set).
    seed : int
        The workflow's seed.
    spectra_path, rows_path : str or pathlib.Path
        The two files written (:data:`psng.config.plan.BACKGROUND_FILES`).
    border : int, optional
        Pixels left out at each edge of the statistics (default 0).
    timings : dict, optional
        If given, accumulates the seconds spent per stage.
    config : dict, optional
        The job's configuration slice (:func:`psng.simulation.jobs.background_config`), recorded with its SHA-256 in
        the files' identity (default None: not recorded).

    Raises
    ------
    ValueError
        If the job is of the gaussian set (one case: its jobs draw their own background).
    """
    if job.sim_set == "gaussian":
        raise ValueError("the gaussian set has one case: its jobs draw their own background")
    products = products_for(job.sim_set, sky.counts is not None, sky.scales, sky.foregrounds is not None, (), patch.npix)
    sim = _Simulator(channel, patch, sky, None, products, border, timings)

    def backgrounds():  # each patch's, drawn as the file takes it (one spectrum in memory)
        for index in job.patches:
            key = _stream_key(job, seed, channel, index)
            yield sim.background(key, sim.all_sources(key) if sky.counts is not None else None)

    identity = background_identity(job, channel, seed, sim.background_labels, border, sky.counts, config)
    work = sim.work.total_obs
    write_background(spectra_path, rows_path, identity, backgrounds(), len(job.patches), work.shape, work.dtype, len(sim.background_labels))


def background_identity(
    job: SimJob, channel: Channel, seed: int, rows: list[str], border: int, counts: SourceCounts | None, config: dict | None = None
) -> dict:
    """What the files of a background job are, which a flux limit's job checks before it reads them.

    The identity in the ``meta`` of :func:`psng.simulation.background.write_background`, checked
    by :meth:`~psng.simulation.background.BackgroundFiles.check`.

    Parameters
    ----------
    job : SimJob
        The job (its set, zone and patches).
    channel : psng.sky.instrument.Channel
        The channel (its name).
    seed : int
        The workflow's seed.
    rows : list of str
        The background rows' labels.
    border : int
        Pixels left out at each edge of the statistics.
    counts : psng.sky.counts.SourceCounts or None
        The counts model of the sources (None: no sources).
    config : dict, optional
        The background job's configuration slice (:func:`psng.simulation.jobs.background_config`; default None: the
        identity has no ``chunk``, ``config`` and ``config_hash``).

    Returns
    -------
    dict
        ``sim_set``, ``channel``, ``zone``, (``chunk``), ``seed``, ``patches`` (list of int),
        ``rows``, ``border`` (pixels), ``map_dtype`` (:data:`MAP_DTYPE`'s name),
        ``moments_kernel`` (:data:`psng.filters.statistics.KERNEL`), ``counts``
        (:func:`~psng.simulation.background.counts_identity`) and (``config``, ``config_hash``:
        the slice and its :func:`psng.integrity.config_hash`, as the patch files' ``psng.params`` and
        ``psng.config_hash``): JSON values.
    """
    identity = dict(sim_set=job.sim_set, channel=channel.name, zone=job.zone)
    if config is not None:
        identity["chunk"] = config["chunk"]
    identity.update(
        seed=int(seed),
        patches=[int(i) for i in job.patches],
        rows=list(rows),
        border=int(border),
        map_dtype=np.dtype(MAP_DTYPE).name,
        moments_kernel=KERNEL,
        counts=counts_identity(counts),
    )
    if config is not None:
        identity.update(job_identity(config))  # config and config_hash, as the files hold them
    return identity


def _stream_key(job: SimJob, seed: int, channel: Channel, index) -> dict:
    return dict(seed=seed, purpose=job.stream_purpose or job.sim_set, channel=channel.name, zone=job.zone, patch=int(index))


def total_pixel_moments(summary, at_sources, source_values, inside, n: int) -> np.ndarray:
    """mu2, mu3, mu4 of the pixel-level total b + s over ``n`` pixels, from b's summary and the sparse sources s.

    The background b enters through its mean m and central moments M2, M3, M4 over the ``n``
    pixels, and its values at the pixels that hold sources.  With d = sum(s) / n and
    y = b - m - d,

        n mu_p = sum over all pixels of (b - m - d)^p + sum over the sources' pixels of ((y + s)^p - y^p),

    the first sum from M2..M4 by the binomial theorem (sum (b - m) = 0), the second written so
    that nothing cancels: s (2y + s), s (3y^2 + 3ys + s^2), s (4y^3 + 6y^2 s + 4y s^2 + s^3).
    Exact to rounding (tests/test_simulate.py against a two-pass sum in long double); without
    sources, M2..M4 as they are.

    Parameters
    ----------
    summary : sequence of float
        m, M2, M3, M4 of the background over the ``n`` pixels (Delta T / T and its powers).
    at_sources : array_like
        b (Delta T / T) at the distinct pixels that hold sources.
    source_values : array_like
        s (Delta T / T) at those pixels, the sources below the flux limit summed per pixel.
    inside : numpy.ndarray
        Bool, per such pixel: whether it is among the ``n`` pixels (not in the border).
    n : int
        The number of pixels of the statistics.

    Returns
    -------
    numpy.ndarray
        mu2, mu3, mu4 of b + s ((Delta T / T)^2, ^3, ^4), shape (3,).
    """
    mean, m2, m3, m4 = (float(v) for v in summary)
    s = np.asarray(source_values, dtype=np.float64)[inside]
    if s.size == 0:
        return np.array([m2, m3, m4])
    d = float(s.sum()) / n
    y = np.asarray(at_sources, dtype=np.float64)[inside] - mean - d
    c2 = float(s @ (2.0 * y + s))
    c3 = float(s @ (y * (3.0 * y + 3.0 * s) + s * s))
    c4 = float(s @ (y * (y * (4.0 * y + 6.0 * s) + 4.0 * s * s) + s * s * s))
    return np.array(
        [
            m2 + d * d + c2 / n,
            m3 - 3.0 * d * m2 - d**3 + c3 / n,
            m4 - 4.0 * d * m3 + 6.0 * d * d * m2 + d**4 + c4 / n,
        ]
    )


class _Simulator:
    """What one job draws its patches with: the channel's beam and sqrt(C_l), the rows and their
    transfers, the scratch arrays and the clock; :meth:`background` and :meth:`patch_moments`
    are the two halves of a patch (the case-independent components, then the sources and the
    total)."""

    def __init__(self, channel: Channel, patch: FlatPatch, sky: SkyInputs, flux_limit_jy, products, border: int, timings):
        self.channel, self.patch, self.products, self.border = channel, patch, products, border
        beam = channel.beam_transfer(patch).astype(MAP_DTYPE)
        self.drawn = _Draws(beam, np.sqrt(cl_on_grid(sky.cl, patch.ell)), sky.noise, sky.counts, flux_limit_jy, sky.foregrounds)
        # Fourier rows: a transfer applied to the component's observed-level spectrum (None for
        # "beam", the MHW transfer for "mhwN"), one array per filter and scale for every component
        kernels = {}
        for p in products:
            if p.in_fourier and p.filter != "beam" and (p.filter, p.scale_arcmin) not in kernels:
                kernels[p.filter, p.scale_arcmin] = mhw_transfer(patch.ell, p.mhw_order, float(arcmin_to_rad(p.scale_arcmin))).astype(
                    MAP_DTYPE
                )
        self.transfers = {i: kernels.get((p.filter, p.scale_arcmin)) for i, p in enumerate(products) if p.in_fourier}
        # the order in which patch_moments measures the rows: the case's Fourier rows a filter and
        # scale at a time (its transfer read once for the total and the sources, while in cache),
        # then the others; each row's numbers do not depend on the order
        fourier = [i for i, p in enumerate(products) if p.in_fourier and p.component not in BACKGROUND_COMPONENTS]
        first_of = {}
        for i in fourier:
            first_of.setdefault((products[i].filter, products[i].scale_arcmin), i)
        grouped = sorted(fourier, key=lambda i: (first_of[products[i].filter, products[i].scale_arcmin], i))
        self.case_order = grouped + sorted(set(range(len(products))) - set(fourier))
        self.work = _Workspace(patch)
        self.clock = _Clock(timings)
        self.background_index = [i for i, p in enumerate(products) if p.component in BACKGROUND_COMPONENTS]
        self.background_labels = [_label(products[i]) for i in self.background_index]
        self.background_slot = {i: j for j, i in enumerate(self.background_index)}  # row -> its place in Background.rows
        self.dwt_rows = any(p.is_dwt for p in products)
        self.n_inside = crop_border(self.work.map, border).size  # the statistics' pixels (the border checked)

    @cached_property
    def foreground_moments(self) -> dict:
        """The moments of the pool's maps (:meth:`_Draws.foreground_moments`), once per job and
        only in a job that draws its foregrounds."""
        return self.drawn.foreground_moments(self.border)

    def all_sources(self, key) -> PointSources:
        """The patch's sources before any flux cut (one draw, shared by every case)."""
        return draw_point_sources(stream(component="sources", **key), self.drawn.counts, self.patch)

    def _inside(self, pixels: np.ndarray) -> np.ndarray:
        """Which flat pixel indices are among the statistics' pixels (all, without a border)."""
        if self.border == 0:
            return np.ones(pixels.size, dtype=bool)
        npix, b = self.patch.npix, self.border
        r, c = np.divmod(pixels, npix)
        return (r >= b) & (r < npix - b) & (c >= b) & (c < npix - b)

    def background(self, key, all_sources: PointSources | None) -> Background:
        """Draw a patch's CMB, noise and foregrounds and measure their rows (``all_sources``:
        the patch's sources, uncut, whose pixels the total's pixel row needs; None: none)."""
        work, clock = self.work, self.clock
        real, observed, region = _draw_background(key, self.patch, self.drawn, work)
        clock.lap("generation")
        rows = np.empty((len(self.background_index), 3))
        real_moments = {}
        for j, i in enumerate(self.background_index):
            p = self.products[i]
            if p.component == "foregrounds":  # a map of the pool: its moments are computed once per job
                rows[j] = self.foreground_moments[p.filter][region]
            elif p.in_fourier:
                work.filter(observed[p.component], self.transfers[i])
                clock.lap("filtering")
                rows[j] = moments(work.map, self.border)
            else:  # one real map may serve two rows (noise pixel and beam)
                if p.component not in real_moments:
                    real_moments[p.component] = moments(real[p.component], self.border)
                rows[j] = real_moments[p.component]
            clock.lap("statistics")
        pixel_sum = real["total"]
        summary = np.concatenate([[crop_border(pixel_sum, self.border).mean()], moments(pixel_sum, self.border)])
        at = np.empty(0) if all_sources is None else pixel_sum.reshape(-1)[all_sources.distinct_pixels[0]]
        clock.lap("statistics")
        return Background(observed["total"], summary, at, rows, region, all_sources)

    def patch_moments(self, bg: Background, all_sources: PointSources | None, out: np.ndarray) -> int:
        """Add the sources below the job's flux limit to the background ``bg`` (whose spectrum is
        the workspace's ``total_obs``) and fill ``out`` (rows x 3) with every row's mu2, mu3,
        mu4; returns the number of sources."""
        work, clock, patch, border = self.work, self.clock, self.patch, self.border
        if bg.observed is not work.total_obs:
            np.copyto(work.total_obs, bg.observed)
        observed = {"total": work.total_obs}
        sources = source_values = None
        if all_sources is not None:
            sources = all_sources.below(self.drawn.flux_limit_jy)
            src_pix = sources.pixel_map(patch, self.channel.frequency_ghz)
            observed["sources"] = np.multiply(self.drawn.beam, forward(work.staged(src_pix), out=work.src_k), out=work.src_obs)
            work.total_obs += observed["sources"]
            source_values = all_sources.values_at_distinct_pixels(self.drawn.flux_limit_jy, patch, self.channel.frequency_ghz)
        clock.lap("generation")
        inside = np.empty(0, dtype=bool) if sources is None else self._inside(all_sources.distinct_pixels[0])
        src_moments = None
        have_total = False  # the observed total map (the total "beam" row) kept for the DWTs
        dwt = {}
        for i in self.case_order:
            p = self.products[i]
            if i in self.background_slot:
                out[i] = bg.rows[self.background_slot[i]]
            elif p.is_dwt:
                if p.filter not in dwt:
                    if not have_total:
                        np.copyto(work.observed_total, work.filter(observed["total"], None))
                        have_total = True
                    dwt[p.filter] = dwt_moments(work.observed_total, p.filter)
                    clock.lap("filtering")  # the transform and its bands' moments
                out[i] = dwt[p.filter][p.dwt_level, p.dwt_band]
            elif p.in_fourier:
                work.filter(observed[p.component], self.transfers[i])
                clock.lap("filtering")
                if p.component == "total" and p.filter == "beam" and self.dwt_rows:
                    np.copyto(work.observed_total, work.map)
                    have_total = True
                out[i] = moments(work.map, border)
            elif p.component == "total":  # the pixel-level total, from the background's summary and the sparse sources
                out[i] = total_pixel_moments(bg.summary, bg.at_sources, [] if sources is None else source_values, inside, self.n_inside)
            else:  # the sources' pixel row
                if src_moments is None:
                    if border == 0:  # from the occupied pixels alone: the same moments
                        src_moments = sources.pixel_moments(patch, self.channel.frequency_ghz)
                    else:
                        src_moments = moments(src_pix, border)
                out[i] = src_moments
            clock.lap("statistics")
        return 0 if sources is None else sources.flux_jy.size


def _label(p: Product) -> str:
    """A background row's name in the files of :func:`simulate_background`."""
    scale = "" if p.scale_arcmin is None else f"@{p.scale_arcmin:g}"
    return f"{p.component}/{p.filter}{scale}"


@dataclass(frozen=True)
class _Draws:
    """What a job's patches are drawn from: beam transfer, sqrt(C_l) on the grid, noise
    model, counts and flux limit, and the foreground pool with its beam-convolved spectra."""

    beam: np.ndarray
    amplitude: np.ndarray
    noise: NoiseModel
    counts: SourceCounts | None
    flux_limit_jy: float | None
    foregrounds: ForegroundPool | None

    @cached_property
    def foreground_spectra(self) -> np.ndarray:
        return self.beam * forward(self.foregrounds.maps.astype(self.beam.dtype, copy=False))

    def foreground_moments(self, border: int) -> dict:
        """filter ("pixel", "beam") -> mu2, mu3, mu4 of each map of the pool (n_maps x 3), as
        the per-patch rows would compute them: the same numbers, once per job."""
        npix = self.foregrounds.maps.shape[-1]
        return {
            "pixel": moments(self.foregrounds.maps, border),
            "beam": moments(inverse(self.foreground_spectra, npix), border),
        }


def _draw_background(key, patch, sky: _Draws, work):
    """One patch's case-independent components: pixel-level maps and observed-level spectra
    (beam * sky, and noise as drawn), each with their sum ("total": float64 at pixel level);
    and the index of its foreground map in the pool (None without foregrounds)."""
    zone = key["zone"]
    # CMB: Gaussian field with the lensed C_l
    cmb_k = patch.gaussian_field_spectrum(stream(component="cmb", **key), sky.amplitude, out=work.cmb_k, dtype=MAP_DTYPE)
    cmb_pix = inverse(cmb_k, patch.npix, out=work.cmb_pix)
    # noise: white, per-pixel rms of the zone, added after the beam (drawn in float64)
    rng_noise = stream(component="noise", **key)
    noise_pix = noise_map(rng_noise, sky.noise.rms_map(zone, rng_noise))
    noise_k = forward(work.staged(noise_pix), out=work.noise_k)
    real = {"cmb": cmb_pix, "noise": noise_pix}
    observed = {"cmb": np.multiply(sky.beam, cmb_k, out=work.cmb_obs), "noise": noise_k}
    real["total"] = np.add(cmb_pix, noise_pix, out=work.total_pix)
    observed["total"] = np.add(observed["cmb"], noise_k, out=work.total_obs)
    # Galactic foregrounds: one region map of the pool, drawn by weight
    region = None
    if sky.foregrounds is not None:
        region = sky.foregrounds.draw(stream(component="foregrounds", **key))
        real["foregrounds"] = sky.foregrounds.maps[region]
        observed["foregrounds"] = sky.foreground_spectra[region]
        real["total"] += real["foregrounds"]
        observed["total"] += observed["foregrounds"]
    return real, observed, region


def example_maps(job: SimJob, channel: Channel, patch: FlatPatch, sky: SkyInputs, seed: int) -> dict:
    """The maps of the first patch of ``job`` as the workflow simulates it.

    Each component as observed (sky beam-convolved, noise as drawn), the total and the total
    filtered with MHW2 at its optimal scale.

    Parameters
    ----------
    job : SimJob
        The set, case (its flux limit, if any) and zone; its first patch is drawn.
    channel : psng.sky.instrument.Channel
        The channel.
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    sky : SkyInputs
        What the patch is drawn from.
    seed : int
        The workflow's seed.

    Returns
    -------
    dict
        ``cmb``, ``noise``, ``foregrounds`` (where the sky has them), ``sources`` (where the
        case has a flux limit), ``total`` and ``total_mhw2`` -> the map (Delta T / T), shape
        (npix, npix).
    """
    beam = channel.beam_transfer(patch).astype(MAP_DTYPE)
    drawn = _Draws(beam, np.sqrt(cl_on_grid(sky.cl, patch.ell)), sky.noise, sky.counts, job.flux_limit_jy, sky.foregrounds)
    work = _Workspace(patch)
    key = _stream_key(job, seed, channel, job.patches[0])
    _, observed, _ = _draw_background(key, patch, drawn, work)
    if job.flux_limit_jy is not None:
        sources = draw_point_sources(stream(component="sources", **key), sky.counts, patch).below(job.flux_limit_jy)
        observed["sources"] = beam * forward(work.staged(sources.pixel_map(patch, channel.frequency_ghz)))
        observed["total"] = observed["total"] + observed["sources"]
    maps = {name: inverse(spec, patch.npix) for name, spec in observed.items()}
    mhw2 = mhw_transfer(patch.ell, 2, float(arcmin_to_rad(sky.scales["mhw2"]["scale_arcmin"])))
    maps["total_mhw2"] = inverse(mhw2 * observed["total"], patch.npix)
    return maps


class _Workspace:
    """Scratch arrays reused across the patches of a job (no allocation in the hot loop)."""

    def __init__(self, patch: FlatPatch):
        self.npix = patch.npix
        complex_dtype = np.result_type(MAP_DTYPE, np.complex64)
        for name in ("spectrum", "cmb_k", "cmb_obs", "noise_k", "src_k", "src_obs", "total_obs"):
            setattr(self, name, np.empty(patch.spectrum_shape, dtype=complex_dtype))
        for name in ("map", "cmb_pix", "observed_total"):
            setattr(self, name, np.empty((patch.npix, patch.npix), dtype=MAP_DTYPE))
        self.total_pix = np.empty((patch.npix, patch.npix))  # pixel-level sums in float64
        # float32 maps only: the stage of a float64 map before a transform
        self.stage = np.empty((patch.npix, patch.npix), dtype=MAP_DTYPE) if MAP_DTYPE != np.float64 else None

    def staged(self, pixel_map: np.ndarray) -> np.ndarray:
        """A float64 map in the transforms' precision (itself when that is float64)."""
        if pixel_map.dtype == MAP_DTYPE:
            return pixel_map
        np.copyto(self.stage, pixel_map, casting="same_kind")
        return self.stage

    def filter(self, spectrum: np.ndarray, transfer: np.ndarray | None) -> np.ndarray:
        """The map whose spectrum is ``transfer * spectrum``, into ``self.map``."""
        if transfer is None:
            self.spectrum[...] = spectrum
        else:
            np.multiply(transfer, spectrum, out=self.spectrum)
        return inverse(self.spectrum, self.npix, out=self.map, scratch_input=True)


class _Clock:
    """Accumulates wall time per stage into a dict (does nothing without one)."""

    def __init__(self, timings: dict | None):
        self.timings = timings
        self.last = time.perf_counter()

    def lap(self, stage: str) -> None:
        if self.timings is not None:
            now = time.perf_counter()
            self.timings[stage] = self.timings.get(stage, 0.0) + now - self.last
            self.last = now


def _rows_table(products, stats, n_sources, sim_set, channel, case, flux_limit_jy, zone, patch_indices, half_sky_size) -> pa.Table:
    """The rows of :data:`psng.io.PATCH_SCHEMA`, patch by patch and, within a patch, product by
    product; built from numpy buffers (:func:`psng.io.column`: no pandas import in the job)."""
    n_patch, n_prod = stats.shape[:2]
    n = n_patch * n_prod
    product = np.tile(np.arange(n_prod), n_patch)  # each row's product

    def const(value):
        return string_column([value], np.zeros(n, dtype=np.intp))

    def per_product(attribute, dtype):  # a numeric attribute of the products, null where None
        values = [getattr(p, attribute) for p in products]
        valid = np.array([v is not None for v in values])
        return column(np.array([0 if v is None else v for v in values], dtype=dtype)[product], valid[product])

    def per_product_label(attribute):
        labels = list(dict.fromkeys(getattr(p, attribute) for p in products))
        return string_column(labels, np.array([labels.index(getattr(p, attribute)) for p in products])[product])

    patches = np.repeat(patch_indices, n_prod).astype(np.int32)
    all_null = np.zeros(n, dtype=bool)
    columns = {
        "sim_set": const(sim_set),
        "channel": const(channel),
        "case": const(case),
        "flux_limit_jy": column(
            np.full(n, np.nan if flux_limit_jy is None else flux_limit_jy), all_null if flux_limit_jy is None else None
        ),
        "zone": const(zone),
        "patch": column(patches),
        "half_sky": column(patches // half_sky_size if half_sky_size else np.zeros(n, dtype=np.int32), None if half_sky_size else all_null),
        "component": per_product_label("component"),
        "filter": per_product_label("filter"),
        "scale_arcmin": per_product("scale_arcmin", np.float64),
        "scale_offset_arcmin": per_product("scale_offset_arcmin", np.float64),
        "dwt_level": per_product("dwt_level", np.int32),
        "dwt_band": per_product_label("dwt_band"),
        "n_sources": column(np.repeat(n_sources, n_prod).astype(np.int32), np.tile([p.component == "sources" for p in products], n_patch)),
    }
    flat = stats.reshape(n, len(STATISTICS))
    for k, name in enumerate(STATISTICS):
        columns[name] = column(flat[:, k])
    return pa.Table.from_arrays([columns[name] for name in PATCH_SCHEMA.names], schema=PATCH_SCHEMA)
