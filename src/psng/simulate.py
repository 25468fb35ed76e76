"""One Monte Carlo job: simulate patches, filter them, measure their statistics.

A patch of a channel and noise zone is (section 3 of the paper)

    observed = beam * (CMB + foregrounds + sources) + noise,

with sources cut at the case's flux limit (none in the ``gaussian`` and ``nosources``
cases) and Galactic foregrounds from the channel's region pool (:mod:`psng.foregrounds`;
none in the ``gaussian`` set, the paper's CMB + noise simulations).  Each row of the
output describes one component under one filter, as the component enters the total map:

- ``pixel``: no instrumental smoothing (the sky at pixel level; the noise as drawn);
- ``beam``: as in the observed map (sky components convolved with the beam, noise as
  drawn, so the noise ``beam`` and ``pixel`` rows coincide);
- ``mhwN`` at scale R: the observed-level map filtered with MHWN (eqs 3, 5), so that the
  sky components have gone through beam and wavelet, as in eq. 14.

With these definitions the cumulants of the ``total`` rows are, up to sampling
correlations, the sums of the component rows with the same filter.

What each set records (:data:`OUTPUTS`): the total map always gets every filter; the
wavelet scales are the optimal scale R_n (``optimal``) or R_n - 1', R_n, R_n + 1' (``fit``,
for the cumulant fit of section 4.1).  In the sets of the Gaussianity tests
(:data:`DWT_SETS`) the observed total map also goes through a periodic 2-D discrete wavelet
transform for each Daubechies wavelet asked for (PyWavelets names: ``db2`` has 4 taps,
``db4`` 8), with one row per level and detail band (``h``, ``v``, ``d``): filter ``db2``,
``dwt_level`` 1 (finest) ... L, ``dwt_band``; the statistics are those of the band's
coefficients (section 3, last paragraphs).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pyarrow as pa

from .counts import SourceCounts
from .flatsky import FlatPatch, forward, inverse
from .foregrounds import ForegroundPool
from .instrument import Channel
from .labels import DWT_SETS, MHW_ORDERS, SIM_SETS, case_flux_limit, mhw_order
from .seeds import stream
from .sky import NoiseModel, draw_point_sources, noise_map
from .spectra import cl_on_grid
from .statistics import STATISTICS, from_moments, moments
from .units import arcmin_to_rad
from .wavelets import mhw_transfer

__all__ = [
    "OUTPUTS",
    "DWT_BANDS",
    "MAP_DTYPE",
    "SkyInputs",
    "SimJob",
    "Product",
    "products_for",
    "fft_count",
    "dwt_levels",
    "simulate_chunk",
    "example_maps",
]

#: component -> wavelet scales recorded (None: only ``pixel`` and ``beam``), per set.
OUTPUTS = {
    # null distribution (thresholds), covariance C and D, mean noise contribution
    "gaussian": {"total": "fit", "cmb": None, "noise": "fit"},
    # power of the tests at the optimal scales (Table 1)
    "power": {"total": "optimal", "cmb": None, "noise": None, "foregrounds": None, "sources": None},
    # the cumulant fit and the source-only cumulants (Tables 2-5)
    "fit": {"total": "fit", "cmb": None, "noise": None, "foregrounds": None, "sources": "fit"},
}


#: The precision of the simulated maps and their transforms; the random draws, the pixel-level
#: sums and the moments are float64 in either.  float32 changes every statistic by under 1e-3
#: of its patch scatter (tests/test_simulate.py).  It became the default once the moments were
#: cheap enough for the transforms to matter (bench_patch.py --dtype, interleaved in one
#: sitting: the closing note of #12); float64 stays an option for comparison.
MAP_DTYPE = np.float32

#: Detail bands of a 2-D DWT level, in PyWavelets' order (cH, cV, cD).
DWT_BANDS = ("h", "v", "d")


def dwt_levels(npix: int, wavelet: str) -> int:
    """Levels of a periodic DWT of an ``npix``-wide map: as many as PyWavelets allows."""
    import pywt

    try:
        w = pywt.Wavelet(wavelet)
    except ValueError as err:
        raise ValueError(f"unknown Daubechies wavelet {wavelet!r} (PyWavelets names such as 'db2', 'db4')") from err
    return pywt.dwt_max_level(npix, w.dec_len)


@dataclass(frozen=True)
class SkyInputs:
    """What a channel's patches are drawn from, loaded once per job: the lensed C_l
    (:func:`psng.spectra.read_cl`), the optimal and fit scales of MHW1-3 (rule
    optimal_scales), the noise model, and, where the job has them, the counts model and the
    Galactic-foreground region pool."""

    cl: np.ndarray
    scales: dict
    noise: NoiseModel
    counts: SourceCounts | None = None
    foregrounds: ForegroundPool | None = None

    @classmethod
    def from_files(
        cls, *, cl, scales, channel: Channel, noise_model: str, patch: FlatPatch, counts=None, noise_pool=None, foregrounds=None
    ) -> SkyInputs:
        """From the workflow's files: ``cl`` (rule cmb_spectrum), ``scales`` (optimal_scales),
        ``counts`` (counts_model), ``noise_pool`` (rms_pool; for ``noise_model`` scanning) and
        ``foregrounds`` (foreground_pool); the last three may be None."""
        import json

        from .counts import from_json_dict
        from .instrument import noise_model as make_noise
        from .spectra import read_cl

        with open(scales) as f:
            scales = json.load(f)
        if counts is not None:
            with open(counts) as f:
                counts = from_json_dict(json.load(f))
        return cls(
            cl=read_cl(cl),
            scales=scales,
            noise=make_noise(noise_model, channel, patch, noise_pool),
            counts=counts,
            foregrounds=None if foregrounds is None else ForegroundPool.load(foregrounds),
        )

    @classmethod
    def load(cls, files, channel: Channel, noise_model: str, patch: FlatPatch) -> SkyInputs:
        """From a rule's input files (``snakemake.input``: ``cl``, ``scales`` and, each a
        file or a list of zero or one file, ``counts``, ``noise``, ``foregrounds``)."""

        def one(name):
            found = getattr(files, name, None) or []
            found = [found] if isinstance(found, (str, Path)) else list(found)
            if len(found) > 1:
                raise ValueError(f"input {name!r}: one file expected, got {len(found)}: {found}")
            return found[0] if found else None

        return cls.from_files(
            cl=files.cl,
            scales=files.scales,
            channel=channel,
            noise_model=noise_model,
            patch=patch,
            counts=one("counts"),
            noise_pool=one("noise"),
            foregrounds=one("foregrounds"),
        )


@dataclass(frozen=True)
class SimJob:
    """One simulation job's share of the Monte Carlo: set, case (its flux limit, if any), noise
    zone and patch indices; the patches of half sky h are ``h * half_sky_size ...`` (fit set);
    ``stream_purpose`` replaces the set in the stream key (default: the set itself), for checks
    that need a sky of their own."""

    sim_set: str
    case: str
    zone: str
    patches: range
    half_sky_size: int | None = None
    stream_purpose: str | None = None

    @property
    def flux_limit_jy(self) -> float | None:
        return case_flux_limit(self.case)


@dataclass(frozen=True)
class Product:
    """One statistic row per patch: a component under a filter at a scale."""

    component: str
    filter: str
    scale_arcmin: float | None = None
    scale_offset_arcmin: float | None = None
    dwt_level: int | None = None
    dwt_band: str | None = None

    @property
    def is_dwt(self) -> bool:
        return self.dwt_level is not None

    @property
    def in_fourier(self) -> bool:
        """Computed by a Fourier transfer and an inverse FFT; the rest are real-space maps
        (every "pixel" row, the noise "beam" row, which is the noise as drawn, and the DWT
        rows, computed from the observed total map)."""
        return self.filter != "pixel" and not self.is_dwt and not (self.component == "noise" and self.filter == "beam")

    @property
    def mhw_order(self) -> int | None:
        return mhw_order(self.filter) if self.filter.startswith("mhw") else None


def products_for(
    sim_set: str,
    has_sources: bool,
    scales: dict,
    has_foregrounds: bool = False,
    daubechies=(),
    npix: int | None = None,
    outputs: dict | None = None,
) -> list[Product]:
    """The rows recorded per patch in ``sim_set`` (``outputs``: component -> scales, as in
    :data:`OUTPUTS`, replaces the set's own, for a job that needs fewer rows).

    ``scales`` maps "mhw1".."mhw3" to ``{"scale_arcmin": R_opt, "fit_scales_arcmin": [...]}``
    as written by the optimal-scale rule; ``daubechies`` names the DWT wavelets of the
    :data:`DWT_SETS` (``npix`` sets their number of levels).
    """
    if sim_set not in OUTPUTS:
        raise ValueError(f"unknown sim_set {sim_set!r} (known: {SIM_SETS})")
    out = []
    for component, which in (OUTPUTS[sim_set] if outputs is None else outputs).items():
        if (component == "sources" and not has_sources) or (component == "foregrounds" and not has_foregrounds):
            continue
        out += [Product(component, "pixel"), Product(component, "beam")]
        if which is None:
            continue
        for n in MHW_ORDERS:
            entry = scales[f"mhw{n}"]
            r_opt = float(entry["scale_arcmin"])
            chosen = [r_opt] if which == "optimal" else [float(r) for r in entry["fit_scales_arcmin"]]
            out += [Product(component, f"mhw{n}", r, round(r - r_opt, 9)) for r in chosen]
    if sim_set in DWT_SETS:
        for wavelet in daubechies:
            for level in range(1, dwt_levels(npix, wavelet) + 1):
                out += [Product("total", wavelet, dwt_level=level, dwt_band=band) for band in DWT_BANDS]
    return out


def fft_count(products: list[Product]) -> dict:
    """The real 2-D FFTs that one patch of a job with these rows costs (:func:`simulate_chunk`):
    ``forward``, the CMB's white noise, the noise map and the sources' map; ``inverse``, the CMB
    pixel map and one per Fourier row, less the foreground rows (the maps of the pool are
    transformed once per job, not per patch).  ``*_per_case``: those that depend on the case
    (the sources and the total), the rest being the same in every case of a set."""
    components = {p.component for p in products}
    has_sources = "sources" in components
    inverse_case = sum(p.in_fourier for p in products if p.component in ("total", "sources"))
    return {
        "forward": 2 + has_sources,
        "inverse": 1 + sum(p.in_fourier for p in products if p.component != "foregrounds"),
        "forward_per_case": int(has_sources),
        "inverse_per_case": inverse_case,
    }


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
) -> pa.Table:
    """Simulate the patches of ``job`` for ``channel`` and return their rows.

    Components are drawn from the streams of :func:`psng.seeds.stream` keyed by
    (seed, sim_set, channel, component, zone, patch), so a patch is identical in every
    case of its set and in every chunking.  ``daubechies``: the DWT wavelets of the
    :data:`DWT_SETS`; ``border``: pixels left out at each edge of the statistics;
    ``timings``, if given, accumulates seconds spent in "generation", "filtering" and
    "statistics"; ``outputs`` (component -> scales) replaces the set's :data:`OUTPUTS`.
    """
    sim_set, case, zone, flux_limit_jy = job.sim_set, job.case, job.zone, job.flux_limit_jy
    counts, foregrounds, scales = sky.counts, sky.foregrounds, sky.scales
    has_sources = flux_limit_jy is not None
    if has_sources and counts is None:
        raise ValueError(f"case {case!r} has a flux limit but no counts model was given")
    if has_sources and flux_limit_jy > counts.s_max_jy:
        raise ValueError(f"flux limit {flux_limit_jy} Jy above the counts model's s_max_jy={counts.s_max_jy}")
    if foregrounds is not None and sim_set == "gaussian":
        raise ValueError("the gaussian set is CMB + noise only: it takes no foregrounds")
    products = products_for(sim_set, has_sources, scales, foregrounds is not None, daubechies, patch.npix, outputs)

    beam = channel.beam_transfer(patch).astype(MAP_DTYPE)
    drawn = _Draws(beam, np.sqrt(cl_on_grid(sky.cl, patch.ell)), sky.noise, counts, flux_limit_jy, foregrounds)
    # Fourier rows: a transfer applied to the component's observed-level spectrum (None for
    # "beam", the MHW transfer for "mhwN")
    transfers = {
        i: None if p.filter == "beam" else mhw_transfer(patch.ell, p.mhw_order, float(arcmin_to_rad(p.scale_arcmin))).astype(MAP_DTYPE)
        for i, p in enumerate(products)
        if p.in_fourier
    }
    work = _Workspace(patch)
    clock = _Clock(timings)
    dwt_rows = any(p.is_dwt for p in products)

    foreground_rows = any(p.component == "foregrounds" for p in products)
    foreground_moments = drawn.foreground_moments(border) if foreground_rows else None
    patch_indices = np.asarray(list(job.patches), dtype=np.int64)
    central = np.empty((patch_indices.size, len(products), 3))  # mu2, mu3, mu4 of each row
    n_sources = np.zeros(patch_indices.size, dtype=np.int64)
    for row, index in enumerate(patch_indices):
        key = dict(seed=seed, purpose=job.stream_purpose or sim_set, channel=channel.name, zone=zone, patch=int(index))
        real, observed, sources, region = _generate(key, patch, channel, drawn, work)
        n_sources[row] = 0 if sources is None else sources.flux_jy.size
        clock.lap("generation")

        real_moments = {}
        dwt = {}
        have_total = False  # the observed total map (the total "beam" row) kept for the DWTs
        for i, p in enumerate(products):
            if p.is_dwt:
                if p.filter not in dwt:
                    if not have_total:
                        np.copyto(work.observed_total, work.filter(observed["total"], None))
                        have_total = True
                    dwt[p.filter] = _dwt_details(work.observed_total, p.filter)
                    clock.lap("filtering")
                central[row, i] = moments(dwt[p.filter][p.dwt_level][DWT_BANDS.index(p.dwt_band)])
            elif p.component == "foregrounds":  # a map of the pool: its moments are computed once per job
                central[row, i] = foreground_moments[p.filter][region]
            elif p.in_fourier:
                work.filter(observed[p.component], transfers[i])
                clock.lap("filtering")
                if p.component == "total" and p.filter == "beam" and dwt_rows:
                    np.copyto(work.observed_total, work.map)
                    have_total = True
                central[row, i] = moments(work.map, border)
            else:  # one real map may serve two rows (noise pixel and beam)
                if p.component not in real_moments:
                    if p.component == "sources" and border == 0:  # from the occupied pixels alone: the same moments
                        real_moments[p.component] = sources.pixel_moments(patch, channel.frequency_ghz)
                    else:
                        real_moments[p.component] = moments(real[p.component], border)
                central[row, i] = real_moments[p.component]
            clock.lap("statistics")
    stats = from_moments(central)
    clock.lap("statistics")

    return _rows_table(products, stats, n_sources, sim_set, channel.name, case, flux_limit_jy, zone, patch_indices, job.half_sky_size)


def _dwt_details(sky_map: np.ndarray, wavelet: str) -> dict:
    """Detail coefficients of a periodic 2-D DWT: level (1 = finest) -> (cH, cV, cD)."""
    import pywt

    coeffs = pywt.wavedec2(sky_map, wavelet, mode="periodization", level=dwt_levels(sky_map.shape[0], wavelet))
    n = len(coeffs) - 1
    return {n - k: coeffs[1 + k] for k in range(n)}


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


def _generate(key, patch, channel, sky: _Draws, work):
    """One patch's components: pixel-level maps and observed-level spectra (beam * sky, and
    noise as drawn), with the total; the sources below the flux limit (None without a flux
    limit); and the index of its foreground map in the pool (None without foregrounds)."""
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
    # point sources: drawn once per patch, cut at the flux limit
    sources = None
    if sky.flux_limit_jy is not None:
        sources = draw_point_sources(stream(component="sources", **key), sky.counts, patch).below(sky.flux_limit_jy)
        real["sources"] = sources.pixel_map(patch, channel.frequency_ghz)
        observed["sources"] = np.multiply(sky.beam, forward(work.staged(real["sources"]), out=work.src_k), out=work.src_obs)
        real["total"] += real["sources"]
        observed["total"] += observed["sources"]
    return real, observed, sources, region


def example_maps(job: SimJob, channel: Channel, patch: FlatPatch, sky: SkyInputs, seed: int) -> dict:
    """The maps of the first patch of ``job`` as the workflow simulates it: each component as
    observed (sky beam-convolved, noise as drawn), the total and the total filtered with MHW2
    at its optimal scale; Delta T / T."""
    beam = channel.beam_transfer(patch).astype(MAP_DTYPE)
    drawn = _Draws(beam, np.sqrt(cl_on_grid(sky.cl, patch.ell)), sky.noise, sky.counts, job.flux_limit_jy, sky.foregrounds)
    work = _Workspace(patch)
    key = dict(seed=seed, purpose=job.stream_purpose or job.sim_set, channel=channel.name, zone=job.zone, patch=int(job.patches[0]))
    _, observed, _, _ = _generate(key, patch, channel, drawn, work)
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
        return inverse(self.spectrum, self.npix, out=self.map)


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
    n_patch, n_prod = stats.shape[:2]
    n = n_patch * n_prod

    def const(value, typ):
        return pa.array([value] * n, type=typ)

    patches = np.repeat(patch_indices, n_prod)
    half_sky = pa.array(patches // half_sky_size, type=pa.int32()) if half_sky_size else pa.nulls(n, pa.int32())
    is_src = np.tile([p.component == "sources" for p in products], n_patch)
    columns = {
        "sim_set": const(sim_set, pa.string()),
        "channel": const(channel, pa.string()),
        "case": const(case, pa.string()),
        "flux_limit_jy": const(flux_limit_jy, pa.float64()),
        "zone": const(zone, pa.string()),
        "patch": pa.array(patches, type=pa.int32()),
        "half_sky": half_sky,
        "component": pa.array(np.tile([p.component for p in products], n_patch), type=pa.string()),
        "filter": pa.array(np.tile([p.filter for p in products], n_patch), type=pa.string()),
        "scale_arcmin": pa.array(np.tile([p.scale_arcmin for p in products], n_patch).tolist(), type=pa.float64()),
        "scale_offset_arcmin": pa.array(np.tile([p.scale_offset_arcmin for p in products], n_patch).tolist(), type=pa.float64()),
        "dwt_level": pa.array(np.tile(np.array([p.dwt_level for p in products], dtype=object), n_patch).tolist(), type=pa.int32()),
        "dwt_band": pa.array(np.tile(np.array([p.dwt_band for p in products], dtype=object), n_patch).tolist(), type=pa.string()),
        "n_sources": pa.array(np.repeat(n_sources, n_prod), type=pa.int32(), mask=~is_src),
    }
    flat = stats.reshape(n, len(STATISTICS))
    for k, name in enumerate(STATISTICS):
        columns[name] = pa.array(flat[:, k], type=pa.float64())
    return pa.table(columns)
