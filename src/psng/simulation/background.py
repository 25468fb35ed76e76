"""The files of a background job (rule simulate_background): the case-independent part of a
chunk of patches, written once for the jobs of every flux limit of the set.

Two standard NumPy files per job (path patterns :data:`psng.config.plan.BACKGROUND_FILES`):

- ``chunkNNN.spectra.npy``: the patches' observed spectra of CMB + noise + foregrounds, one
  (patches, *spectrum shape) complex array, written a patch at a time as the job draws them
  (``numpy.lib.format.open_memmap``: one spectrum in memory, whatever the chunk's size) and read
  a patch at a time, memory-mapped (``numpy.load(mmap_mode="r")``);
- ``chunkNNN.rows.npz``: per patch, the background components' rows, what the total's pixel row
  needs of their pixel-level sum, the foreground map drawn and the patch's sources, uncut
  (``numpy.savez``); its ``meta`` entry, a JSON object, says whose patches these are (set,
  channel, zone, seed, patches, rows, border, precision, moments kernel, counts model), and a
  reader refuses files that are not its job's (:meth:`BackgroundFiles.check`).

The choice of ``.npy`` (against the hand-written layout before, ``numpy.save`` of the stacked
chunk and Arrow IPC) is measured by ``benchmarks/bench_background.py``.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from psng.sky.counts import SourceCounts
from psng.sky.sources import PointSources

__all__ = ["Background", "counts_identity", "write_background", "BackgroundFiles"]


@dataclass(frozen=True)
class Background:
    """The case-independent part of one patch: ``observed``, the spectrum of beam * (CMB +
    foregrounds) + noise; ``summary``, mean, mu2, mu3, mu4 of their pixel-level sum over the
    statistics' pixels; ``at_sources``, that sum at the distinct pixels of the patch's sources
    (sorted; all of them, before any flux cut); ``rows``, mu2, mu3, mu4 of the background
    components' rows; ``region``, the foreground map of the pool (None without foregrounds);
    ``sources``, the patch's sources (uncut; None in a set without sources)."""

    observed: np.ndarray
    summary: np.ndarray
    at_sources: np.ndarray
    rows: np.ndarray
    region: int | None
    sources: PointSources | None = None


def counts_identity(counts: SourceCounts | None) -> str | None:
    """A counts model's name and a digest of its nodes: what a flux limit's job checks of the
    sources that the background files hold (None: no sources)."""
    if counts is None:
        return None
    nodes = np.concatenate([counts.s_nodes_jy, counts.dnds_nodes]).astype("<f8")
    return f"{counts.name}:{hashlib.sha256(nodes.tobytes()).hexdigest()[:16]}"


#: The arrays of the rows file that hold the patches' sources: fluxes and pixels of every
#: source, the distinct pixels and each source's place among them (PointSources.distinct_pixels).
SOURCE_ARRAYS = ("source_flux", "source_pixel", "source_which", "source_offsets", "distinct_pixels")


def _sources_arrays(drawn: list[PointSources]) -> dict:
    """The patches' sources (uncut) as the arrays :data:`SOURCE_ARRAYS`, concatenated over
    patches: ``source_offsets`` delimit each patch's sources; its distinct pixels are delimited
    by the ``offsets`` of ``at_sources``, which are the background at them."""
    if not drawn:
        return {}
    return dict(
        source_flux=np.concatenate([d.flux_jy for d in drawn]),
        source_pixel=np.concatenate([d.pixel for d in drawn]),
        source_which=np.concatenate([d.distinct_pixels[1] for d in drawn]),
        source_offsets=np.cumsum([0] + [d.flux_jy.size for d in drawn], dtype=np.int64),
        distinct_pixels=np.concatenate([d.distinct_pixels[0] for d in drawn]),
    )


def write_background(
    spectra_path, rows_path, identity: dict, backgrounds: Iterable[Background], n_patches: int, spectrum_shape, dtype, n_rows: int
) -> None:
    """Write the files of one background job: ``backgrounds``, the ``n_patches`` patches' in
    order, each taken as it comes (its ``observed`` may be a workspace that the next patch
    overwrites); ``spectrum_shape`` and ``dtype``, those of each ``observed``; ``n_rows``, the
    background rows per patch; ``identity``, what :meth:`BackgroundFiles.check` compares (JSON
    values: the rows file's ``meta``)."""
    spectra = np.lib.format.open_memmap(spectra_path, mode="w+", dtype=dtype, shape=(n_patches, *spectrum_shape))
    summaries = np.empty((n_patches, 4))
    rows = np.empty((n_patches, n_rows, 3))
    regions = np.full(n_patches, -1, dtype=np.int64)
    at_sources, offsets = [], [0]
    drawn = []  # each patch's sources (uncut), for the flux limits' jobs
    written = 0
    for row, bg in enumerate(backgrounds):
        spectra[row] = bg.observed
        if bg.sources is not None:
            drawn.append(bg.sources)
        summaries[row], rows[row] = bg.summary, bg.rows
        regions[row] = -1 if bg.region is None else bg.region
        at_sources.append(bg.at_sources)
        offsets.append(offsets[-1] + bg.at_sources.size)
        written = row + 1
    del spectra  # unmapped: the pages go to the file as any write's do (no msync: the benchmark)
    if written != n_patches:
        raise ValueError(f"{spectra_path}: {written} patches written, {n_patches} expected")
    np.savez(
        rows_path,
        meta=np.array(json.dumps(identity)),
        summary=summaries,
        rows=rows,
        region=regions,
        at_sources=np.concatenate(at_sources) if at_sources else np.empty(0),
        offsets=np.asarray(offsets, dtype=np.int64),
        **_sources_arrays(drawn),
    )


class BackgroundFiles:
    """The files of one background job (:func:`write_background`), read patch by patch: the
    spectra memory-mapped, the rest in memory (a few kB per patch).  ``BackgroundFiles.of``
    a job's list of input files gives None for an empty one (a job that draws its own)."""

    def __init__(self, spectra_path, rows_path):
        self.spectra_path, self.rows_path = Path(spectra_path), Path(rows_path)
        with np.load(self.rows_path) as data:
            self.meta = json.loads(str(data["meta"]))
            self.summary, self.rows, self.region = data["summary"], data["rows"], data["region"]
            self.at_sources, self.offsets = data["at_sources"], data["offsets"]
            self.sources = {name: data[name] for name in SOURCE_ARRAYS if name in data}
        try:
            self.spectra = np.load(self.spectra_path, mmap_mode="r")
        except ValueError as err:  # shorter than its header says (a full disk), or not .npy
            raise ValueError(f"{self.spectra_path}: truncated or not a .npy file: {err} ({self._fix()})") from None
        n = len(self.meta["patches"])
        if self.spectra.shape[0] != n:
            raise ValueError(f"{self.spectra_path}: {self.spectra.shape[0]} spectra for {n} patches in {self.rows_path} ({self._fix()})")

    @classmethod
    def of(cls, files) -> BackgroundFiles | None:
        """The files of a job's input list (``[spectra, rows]``, the order of BACKGROUND_FILES), or None where it is empty."""
        return cls(*files) if len(files) else None

    def _fix(self) -> str:
        return f"rm {self.spectra_path} {self.rows_path} and rerun the same snakemake command"

    def check(self, expected: dict) -> None:
        """Refuse files that are not those of this job: each key of ``expected`` (the identity
        the background job wrote) must have the same value in the files' ``meta``."""
        for name, value in expected.items():
            if self.meta.get(name) != value:
                shown = self.meta.get(name)
                raise ValueError(f"background {self.rows_path}: {name} is {_short(shown)}, this job needs {_short(value)} ({self._fix()})")

    def read(self, row: int, out: np.ndarray) -> Background:
        """Patch ``row`` (in order) of the files, its spectrum copied into ``out``."""
        if out.shape != self.spectra.shape[1:] or out.dtype != self.spectra.dtype:
            raise ValueError(f"background spectra are {self.spectra.dtype} {self.spectra.shape[1:]}, the job's are {out.dtype} {out.shape}")
        np.copyto(out, self.spectra[row])
        region = int(self.region[row])
        pixels = slice(self.offsets[row], self.offsets[row + 1])
        sources = None
        if self.sources:
            src, each = self.sources, slice(self.sources["source_offsets"][row], self.sources["source_offsets"][row + 1])
            flux, pixel, which = (src[name][each] for name in ("source_flux", "source_pixel", "source_which"))
            sources = PointSources.with_distinct_pixels(flux, pixel, src["distinct_pixels"][pixels], which)
        return Background(out, self.summary[row], self.at_sources[pixels], self.rows[row], None if region < 0 else region, sources)

    def close(self) -> None:
        """Unmap the spectra."""
        self.spectra = None

    def __enter__(self) -> BackgroundFiles:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _short(value, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
