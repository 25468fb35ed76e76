"""A simulation job as a rule runs it.

The background job's configuration slice, the job with its log line (:func:`chunk_job`,
:func:`background_job`) and its provenance (:func:`job_record`).
"""

from __future__ import annotations

import os
import time

import pyarrow as pa

from psng.flatsky import FlatPatch
from psng.simulation.background import BackgroundFiles
from psng.simulation.inputs import SimJob, SkyInputs
from psng.simulation.simulate import simulate_background, simulate_chunk
from psng.sky.instrument import Channel

__all__ = ["BACKGROUND_PARAMS", "background_config", "chunk_job", "background_job", "job_record"]

#: The params of rule simulate_background, which the jobs that read its files (rule
#: simulate_chunk) have too: the configuration slice whose SHA-256 the files record
#: (:func:`background_config`; tests/test_integrity.py keeps it the rule's).
BACKGROUND_PARAMS = ("seed", "patch", "instrument", "noise", "patches")


def background_config(params, *, sim_set: str, channel: str, zone: str, chunk: str) -> dict:
    """The configuration slice of a background job: :data:`BACKGROUND_PARAMS` of a rule's params and the job's cell.

    What the background job records in its files (:func:`simulate_background`) and what a flux
    limit's job of the same patches expects there (:func:`simulate_chunk`).

    Parameters
    ----------
    params : mapping
        The params of the rule (simulate_background or simulate_chunk; Snakemake's params or a dict).
    sim_set, channel, zone, chunk : str
        The job's set, channel, noise zone and chunk (``"000"``: its wildcards).

    Returns
    -------
    dict
        The params of :data:`BACKGROUND_PARAMS`, then ``sim_set``, ``channel``, ``zone``, ``chunk``.
    """
    values = dict(params.items())
    return {**{key: values[key] for key in BACKGROUND_PARAMS}, "sim_set": sim_set, "channel": channel, "zone": zone, "chunk": chunk}


def chunk_job(
    job: SimJob,
    channel: Channel,
    patch: FlatPatch,
    sky: SkyInputs,
    seed: int,
    *,
    daubechies=(),
    border: int = 0,
    background_files=(),
    background_config: dict | None = None,
) -> pa.Table:
    """:func:`simulate_chunk` as a workflow job runs it (rule simulate_chunk).

    The patches' case-independent part is read from ``background_files`` where given, and a
    line on stdout says the job's wall time per patch.

    Parameters
    ----------
    job, channel, patch, sky, seed, daubechies, border, background_config
        As :func:`simulate_chunk`.
    background_files : sequence of str or pathlib.Path, optional
        The set's background job's files, ``[spectra, rows]`` as
        :data:`psng.config.plan.BACKGROUND_FILES` names them (default empty: drawn here).

    Returns
    -------
    pyarrow.Table
        The rows of :func:`simulate_chunk`.
    """
    t0 = time.perf_counter()
    background = BackgroundFiles.of(background_files)
    try:
        table = simulate_chunk(
            job, channel, patch, sky, seed, daubechies=daubechies, border=border, background=background, background_config=background_config
        )
    finally:
        if background is not None:
            background.close()
    seconds, n = time.perf_counter() - t0, len(job.patches)
    how = "background read" if background else "background drawn"
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    per_patch = f"{1e3 * seconds / n:.2f} ms per patch"
    print(f"{n} patches, {table.num_rows} rows in {seconds:.2f} s ({per_patch}, {how}; OPENBLAS_NUM_THREADS={threads})")
    return table


def background_job(
    job: SimJob, channel: Channel, patch: FlatPatch, sky: SkyInputs, seed: int, spectra_path, rows_path, *, border: int = 0, config=None
) -> None:
    """:func:`simulate_background` as a workflow job runs it (rule simulate_background).

    A line on stdout says its wall time per patch.

    Parameters
    ----------
    job, channel, patch, sky, seed, spectra_path, rows_path, border, config
        As :func:`simulate_background`.
    """
    t0 = time.perf_counter()
    simulate_background(job, channel, patch, sky, seed, spectra_path, rows_path, border=border, config=config)
    seconds, n = time.perf_counter() - t0, len(job.patches)
    print(f"{n} patches in {seconds:.2f} s ({1e3 * seconds / n:.2f} ms per patch)")


def job_record(params, sky: SkyInputs | None = None, **cell) -> dict:
    """The provenance a simulation job writes into its Parquet file's metadata.

    For :func:`psng.io.write_table`.

    Parameters
    ----------
    params : mapping
        The rule's params (a mapping, or Snakemake's params with ``items()``).
    sky : SkyInputs, optional
        The job's sky: its scales of MHW1-3 are recorded under ``scales`` (default None: not).
    **cell
        The job's cell (set, channel, case, zone, ...).

    Returns
    -------
    dict
        The params, then the cell, then ``scales`` (``"mhwN"`` -> its entry, arcmin).
    """
    record = dict(params.items())
    record.update(cell)
    if sky is not None:
        record["scales"] = {k: v for k, v in sky.scales.items() if k.startswith("mhw")}
    return record
