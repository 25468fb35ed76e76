"""The files of a background job (rule simulate_background): the case-independent part of a chunk.

``chunkNNN.spectra.npy`` (the patches' observed spectra, memory-mapped) and ``chunkNNN.rows.npz`` (rows,
foreground maps, uncut sources, digests: :mod:`psng.integrity`).  What a reader checks: ``docs/architecture.md``,
"Checked files"; the format's choice: ``benchmarks/bench_background.py``.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from psng.integrity import IntermediateFileError, check_identity, load_npz, rm_fix, save_npz, sha256_of
from psng.sky.counts import SourceCounts
from psng.sky.sources import PointSources

__all__ = ["Background", "counts_identity", "write_background", "BackgroundFiles"]


@dataclass(frozen=True)
class Background:
    """The case-independent part of one patch: its CMB, noise and foregrounds.

    Parameters
    ----------
    observed : numpy.ndarray
        The half-plane spectrum of beam * (CMB + foregrounds) + noise (complex, shape
        ``(npix, npix // 2 + 1)``; :func:`psng.flatsky.forward` of a Delta T / T map).
    summary : numpy.ndarray
        Shape (4,): mean (Delta T / T) and central moments mu2, mu3, mu4 ((Delta T / T)^2, ^3,
        ^4) of their pixel-level sum over the statistics' pixels.
    at_sources : numpy.ndarray
        That pixel-level sum (Delta T / T) at the distinct pixels of the patch's sources (sorted;
        all of them, before any flux cut).
    rows : numpy.ndarray
        Shape (n_rows, 3): mu2, mu3, mu4 of the background components' rows ((Delta T / T)^2,
        ^3, ^4).
    region : int or None
        The index of the foreground map of the pool (None without foregrounds).
    sources : psng.sky.sources.PointSources, optional
        The patch's sources, uncut (default None: a set without sources).
    """

    observed: np.ndarray
    summary: np.ndarray
    at_sources: np.ndarray
    rows: np.ndarray
    region: int | None
    sources: PointSources | None = None


def counts_identity(counts: SourceCounts | None) -> str | None:
    """A counts model's name and a digest of its nodes.

    What a flux limit's job checks of the sources that the background files hold.

    Parameters
    ----------
    counts : psng.sky.counts.SourceCounts or None
        The set's counts model (None: no sources).

    Returns
    -------
    str or None
        ``"<name>:<16 hex digits>"`` (of the SHA-256 of its nodes, fluxes in Jy and dn/dS in
        Jy^-1 sr^-1, little-endian float64); None for None.
    """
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
    """Write the files of one background job, a patch at a time.

    Each patch is taken as it comes: its ``observed`` may be a workspace that the next patch
    overwrites.

    Parameters
    ----------
    spectra_path : str or pathlib.Path
        The ``.npy`` file of the spectra, shape ``(n_patches, *spectrum_shape)``.
    rows_path : str or pathlib.Path
        The ``.npz`` file of the rest (summaries, rows, regions, the background at the sources'
        pixels, the sources) and ``meta``.
    identity : dict
        What :meth:`BackgroundFiles.check` compares (JSON values: the rows file's ``meta``),
        :func:`psng.simulation.simulate.background_identity`.
    backgrounds : iterable of Background
        The ``n_patches`` patches' backgrounds, in order.
    n_patches : int
        The number of patches.
    spectrum_shape : tuple of int
        The shape of each ``observed``.
    dtype : numpy.dtype
        The dtype of each ``observed`` (complex64 or complex128).
    n_rows : int
        The background rows per patch.

    Raises
    ------
    ValueError
        If ``backgrounds`` yields other than ``n_patches`` patches.
    """
    spectra = np.lib.format.open_memmap(spectra_path, mode="w+", dtype=dtype, shape=(n_patches, *spectrum_shape))
    summaries = np.empty((n_patches, 4))
    rows = np.empty((n_patches, n_rows, 3))
    regions = np.full(n_patches, -1, dtype=np.int64)
    at_sources, offsets = [], [0]
    drawn = []  # each patch's sources (uncut), for the flux limits' jobs
    digests = []  # of each patch's spectrum as the file holds it
    written = 0
    for row, bg in enumerate(backgrounds):
        spectra[row] = bg.observed
        digests.append(sha256_of(spectra[row]))
        if bg.sources is not None:
            drawn.append(bg.sources)
        summaries[row], rows[row] = bg.summary, bg.rows
        regions[row] = -1 if bg.region is None else bg.region
        at_sources.append(bg.at_sources)
        offsets.append(offsets[-1] + bg.at_sources.size)
        written = row + 1
    stored = {"dtype": spectra.dtype.str, "shape": list(spectra.shape), "sha256": digests}
    del spectra  # unmapped: the pages go to the file as any write's do (no msync: the benchmark)
    if written != n_patches:
        raise ValueError(f"{spectra_path}: {written} patches written, {n_patches} expected")
    save_npz(
        rows_path,
        {**identity, "spectra": stored},
        summary=summaries,
        rows=rows,
        region=regions,
        at_sources=np.concatenate(at_sources) if at_sources else np.empty(0),
        offsets=np.asarray(offsets, dtype=np.int64),
        **_sources_arrays(drawn),
    )


class BackgroundFiles:
    """The files of one background job (:func:`write_background`), read patch by patch.

    The spectra memory-mapped, the rest in memory (a few kB per patch).  ``BackgroundFiles.of``
    a job's list of input files gives None for an empty one (a job that draws its own).

    Parameters
    ----------
    spectra_path : str or pathlib.Path
        The job's ``.npy`` file of spectra.
    rows_path : str or pathlib.Path
        The job's ``.npz`` file of rows and ``meta``.

    Raises
    ------
    psng.integrity.IntermediateFileError
        If the rows file cannot be read, has no digests or an array differs from its digest
        (:func:`psng.integrity.load_npz`), or the spectra file is truncated, not ``.npy``, or not
        the dtype, shape and size that the rows file says (each spectrum is checked against its
        digest as :meth:`read` reads it).
    """

    def __init__(self, spectra_path, rows_path):
        self.spectra_path, self.rows_path = Path(spectra_path), Path(rows_path)
        self.meta, data = load_npz(self.rows_path, fix=self._fix())
        self.summary, self.rows, self.region = data["summary"], data["rows"], data["region"]
        self.at_sources, self.offsets = data["at_sources"], data["offsets"]
        self.sources = {name: data[name] for name in SOURCE_ARRAYS if name in data}
        stored = self.meta["spectra"]
        try:
            self.spectra = np.load(self.spectra_path, mmap_mode="r")
        except (ValueError, OSError) as err:  # shorter than its header says (a full disk), or not .npy
            raise IntermediateFileError(f"{self.spectra_path}: truncated or not a .npy file ({err}): {self._fix()}") from None
        held = {"dtype": self.spectra.dtype.str, "shape": list(self.spectra.shape)}
        if held != {k: stored[k] for k in held}:
            raise IntermediateFileError(
                f"{self.spectra_path}: {held['dtype']} spectra of shape {held['shape']}, {self.rows_path} says "
                f"{stored['dtype']} {stored['shape']} (another job's file copied over it?): {self._fix()}"
            )
        size = os.path.getsize(self.spectra_path)
        if size != self.spectra.offset + self.spectra.nbytes:
            raise IntermediateFileError(
                f"{self.spectra_path}: {size} bytes, its header says {self.spectra.offset + self.spectra.nbytes}: {self._fix()}"
            )
        self._digests = stored["sha256"]

    @classmethod
    def of(cls, files) -> BackgroundFiles | None:
        """The files of a job's input list (``[spectra, rows]``, the order of BACKGROUND_FILES), or None where it is empty.

        Parameters
        ----------
        files : sequence of str or pathlib.Path
            ``[spectra, rows]`` (:data:`psng.config.plan.BACKGROUND_FILES`), or empty.

        Returns
        -------
        BackgroundFiles or None
            The files, opened; None for an empty list (a job that draws its own background).
        """
        return cls(*files) if len(files) else None

    def _fix(self) -> str:
        return rm_fix(self.spectra_path, self.rows_path)

    def check(self, expected: dict) -> None:
        """Refuse files that are not those of this job.

        Each key of ``expected`` must have the same value in the files' ``meta``.

        Parameters
        ----------
        expected : dict
            The identity this job needs (:func:`psng.simulation.simulate.background_identity`).

        Raises
        ------
        psng.integrity.IntermediateFileError
            At the first key whose value differs (the message names the files and their ``rm``).
        """
        check_identity(f"background {self.rows_path}", self.meta, expected, self._fix())

    def read(self, row: int, out: np.ndarray) -> Background:
        """Patch ``row`` (in order) of the files, its spectrum copied into ``out``.

        Parameters
        ----------
        row : int
            The patch's place in the job (0 for its first patch).
        out : numpy.ndarray
            The array the spectrum is copied into: the files' spectrum shape and dtype.

        Returns
        -------
        Background
            The patch's background, ``observed`` being ``out``.

        Raises
        ------
        ValueError
            If ``out`` has another shape or dtype than the files' spectra.
        psng.integrity.IntermediateFileError
            If the spectrum differs from its digest in the rows file.
        """
        if out.shape != self.spectra.shape[1:] or out.dtype != self.spectra.dtype:
            raise ValueError(f"background spectra are {self.spectra.dtype} {self.spectra.shape[1:]}, the job's are {out.dtype} {out.shape}")
        np.copyto(out, self.spectra[row])
        if sha256_of(out) != self._digests[row]:
            patch = self.meta["patches"][row]
            raise IntermediateFileError(
                f"{self.spectra_path}: the spectrum of patch {patch} differs from its digest in {self.rows_path} "
                f"(corrupt bytes, or another job's spectra copied over it?): {self._fix()}"
            )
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
