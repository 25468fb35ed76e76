"""The Parquet layout of the per-patch results (:data:`PATCH_SCHEMA`), their checks, logs and figures.

One file per Monte Carlo job, one row per (patch, component, filter, scale); every reader goes
through :func:`read_patches`, which checks each file against the plan first.  The layout and the
checks: ``docs/architecture.md``, "Data flow".
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from psng import __version__
from psng.filters.statistics import KERNEL
from psng.integrity import config_hash, rm_fix  # one definition for the patch files and the checked files

__all__ = [
    "PATCH_SCHEMA",
    "PatchFileError",
    "config_hash",
    "column",
    "string_column",
    "write_table",
    "read_metadata",
    "verify_patches",
    "read_patches",
    "read_checked",
    "pivot_unique",
    "STALE_ROOT",
    "stale_files",
    "move_stale",
    "log_to",
    "save_figure",
]

PATCH_SCHEMA = pa.schema(
    [
        pa.field("sim_set", pa.string(), nullable=False),  # gaussian | power | fit
        pa.field("channel", pa.string(), nullable=False),  # e.g. 70GHz
        pa.field("case", pa.string(), nullable=False),  # gaussian | 400mJy ...
        pa.field("flux_limit_jy", pa.float64()),  # null where no sources
        pa.field("zone", pa.string(), nullable=False),  # high | low
        pa.field("patch", pa.int32(), nullable=False),  # unique within (sim_set, channel, case, zone)
        pa.field("half_sky", pa.int32()),  # fit set only: patch // patches per half sky of the zone
        pa.field("component", pa.string(), nullable=False),  # total | cmb | noise | foregrounds | sources
        pa.field("filter", pa.string(), nullable=False),  # pixel | beam | mhw1 | mhw2 | mhw3 | db2 | db4
        pa.field("scale_arcmin", pa.float64()),  # wavelet scale R; null for pixel and beam
        pa.field("scale_offset_arcmin", pa.float64()),  # R - R_opt: 0 at the optimal scale
        pa.field("dwt_level", pa.int32()),  # Daubechies rows (filter db2, db4): DWT level, 1 = finest
        pa.field("dwt_band", pa.string()),  # Daubechies rows: detail band h | v | d
        pa.field("n_sources", pa.int32()),  # sources rows: number of sources in the patch
        pa.field("k2", pa.float64(), nullable=False),
        pa.field("k3", pa.float64(), nullable=False),
        pa.field("k4", pa.float64(), nullable=False),
        pa.field("skewness", pa.float64(), nullable=False),
        pa.field("kurtosis", pa.float64(), nullable=False),
    ]
)


def column(values, valid=None) -> pa.Array:
    """A pyarrow array of the numpy array ``values`` (1-D; its dtype gives the arrow type), null
    where the boolean ``valid`` is False, built on the array's own buffer.

    ``pa.array`` of a numpy array imports pandas on its first call (pyarrow asks whether the
    values are a pandas categorical); :func:`column` and :func:`string_column` build the same
    arrays from buffers, so a simulation job never imports pandas."""
    values = np.ascontiguousarray(values)
    if values.ndim != 1:
        raise ValueError(f"column: values must be 1-D, got shape {values.shape}")
    if values.dtype.kind not in "iuf":  # arrow booleans are bits, strings have offsets
        raise TypeError(f"column: numeric values expected, got dtype {values.dtype} (strings: string_column)")
    return pa.Array.from_buffers(pa.from_numpy_dtype(values.dtype), values.size, [*_validity(valid, values.size), pa.py_buffer(values)])


def string_column(labels, codes) -> pa.Array:
    """A pyarrow string array whose row i is ``labels[codes[i]]`` (a label None: null), built
    from buffers like :func:`column`: the tidy layout's repeated names (set, channel,
    component, filter ...) as ``codes`` into a few ``labels``."""
    codes = np.asarray(codes, dtype=np.intp)
    encoded = [b"" if label is None else str(label).encode() for label in labels]
    lengths = np.array([len(e) for e in encoded], dtype=np.int64)[codes]
    offsets = np.zeros(codes.size + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    if offsets[-1] > np.iinfo(np.int32).max:
        raise ValueError(f"string_column: {offsets[-1]} bytes of strings do not fit one arrow string array")
    data = b"".join(encoded[c] for c in codes.tolist())
    valid = np.array([label is not None for label in labels], dtype=bool)[codes]
    buffers = [*_validity(valid, codes.size), pa.py_buffer(offsets.astype(np.int32)), pa.py_buffer(data)]
    return pa.Array.from_buffers(pa.string(), codes.size, buffers)


def _validity(valid, n: int) -> tuple:
    """The first buffer of an arrow array of n rows: its validity bitmap (one bit per row,
    least significant first), or None where every row is valid."""
    if valid is None:
        return (None,)
    valid = np.asarray(valid, dtype=bool)
    if valid.shape != (n,):
        raise ValueError(f"validity mask of shape {valid.shape} for {n} rows")
    if valid.all():
        return (None,)
    return (pa.py_buffer(np.packbits(valid, bitorder="little")),)


def write_table(table: pa.Table, path: str | Path, params: dict, schema: pa.Schema | None = PATCH_SCHEMA) -> None:
    """Write ``table`` (cast to ``schema``, by default :data:`PATCH_SCHEMA`; None: as it is)
    with provenance in the file metadata: ``psng.version``, ``psng.config_hash``,
    ``psng.params`` (the job's configuration) and ``psng.moments_kernel`` (the kernel of the
    moments, :data:`psng.filters.statistics.KERNEL`: the two round differently).

    The file is written as a hidden ``.<name>.tmp`` and renamed when complete, so that dataset
    readers (pyarrow, pandas, DuckDB ``*.parquet`` globs) never see a partial file.

    Examples
    --------
    One row of a power-set chunk, written and read back through the checks of :func:`read_patches`:

    >>> import tempfile, pathlib
    >>> row = dict(sim_set="power", channel="70GHz", case="400mJy", flux_limit_jy=0.4, zone="high", patch=0,
    ...            component="total", filter="mhw2", k2=1e-10, k3=2e-16, k4=3e-21, skewness=0.02, kurtosis=3.0)
    >>> params = {"sim_set": "power", "channel": "70GHz", "case": "400mJy", "zone": "high", "patches": [0, 1]}
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = pathlib.Path(tmp.name, "power/70GHz/400mJy/high/chunk000.parquet")
    >>> write_table(pa.Table.from_pylist([row], schema=PATCH_SCHEMA), path, params)
    >>> read_metadata(path)["psng.params"]["patches"]
    [0, 1]
    >>> read_patches([path])[["case", "filter", "k2"]].to_dict("records")
    [{'case': '400mJy', 'filter': 'mhw2', 'k2': 1e-10}]
    >>> tmp.cleanup()
    """
    meta = {
        b"psng.version": __version__.encode(),
        b"psng.moments_kernel": KERNEL.encode(),
        b"psng.config_hash": config_hash(params).encode(),
        b"psng.params": json.dumps(params, sort_keys=True, default=str).encode(),
    }
    if schema is not None and not table.schema.equals(schema):  # a cast imports pyarrow.compute: skip it where not needed
        table = table.cast(schema)
    table = table.replace_schema_metadata(meta)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")  # hidden from dataset readers until renamed
    pq.write_table(table, tmp, compression="zstd")
    tmp.replace(path)


def read_metadata(path: str | Path) -> dict:
    """The ``psng.*`` metadata of a result file, decoded."""
    meta = pq.read_schema(path).metadata or {}
    out = {k.decode(): v.decode() for k, v in meta.items() if k.startswith(b"psng.")}
    if "psng.params" in out:
        out["psng.params"] = json.loads(out["psng.params"])
    return out


#: What a chunk file holds, in its ``psng.params`` metadata and in the plan.
CELL_KEYS = ("sim_set", "channel", "case", "zone")
_CHUNK_PATH = re.compile(r"(?P<sim_set>[^/]+)/(?P<channel>[^/]+)/(?P<case>[^/]+)/(?P<zone>[^/]+)/chunk\d+\.parquet$")
#: The known-answer sky's files (rule simulate_powerlaw): their path names channel, case and zone.
_POWERLAW_PATH = re.compile(r"checks/powerlaw/(?P<channel>[^/]+)/(?P<case>[^/]+)/(?P<zone>[^/]+)\.parquet$")


class PatchFileError(ValueError):
    """A per-patch result file that does not hold what the plan says: the message names the
    file and the fix."""


def _fix(path) -> str:
    return f"rm {path} and rerun the same snakemake command (it simulates that chunk again)"


def _span(start: int, stop: int) -> str:
    return f"patches {start}-{stop - 1}" if stop > start else "no patches"


def _spans(patches) -> str:
    """Consecutive runs of sorted unique ints: [0, 1, 2, 5, 6] -> "0-2, 5-6"."""
    runs, out = [], []
    for p in patches:
        if runs and p == runs[-1][1] + 1:
            runs[-1][1] = p
        else:
            runs.append([p, p])
    for a, b in runs[:4]:
        out.append(f"{a}-{b}" if b > a else f"{a}")
    return ", ".join(out) + (", ..." if len(runs) > 4 else "")


def _cell_of_path(path: str) -> dict:
    """The keys of the cell that a file's path names (all of CELL_KEYS for a chunk file; channel,
    case and zone for a known-answer file; none for another)."""
    path = path.replace(os.sep, "/")
    m = _POWERLAW_PATH.search(path) or _CHUNK_PATH.search(path)
    return m.groupdict() if m else {}


def _read_identity(path: str):
    """The ``psng.params`` metadata and the sorted unique patch indices of a chunk file: the
    footer and one int32 column, not the statistics."""
    import numpy as np

    try:
        schema = pq.read_schema(path)
        patches = pq.read_table(path, columns=["patch"]).column("patch").to_numpy()
    except (pa.ArrowException, OSError) as err:
        raise PatchFileError(f"{path}: not a readable Parquet file, truncated or corrupt ({err}): {_fix(path)}") from err
    meta = schema.metadata or {}
    try:
        params = json.loads(meta[b"psng.params"])
        span = [int(v) for v in params["patches"]]
        held = {k: params[k] for k in CELL_KEYS}
    except (KeyError, TypeError, ValueError) as err:
        raise PatchFileError(f"{path}: no psng.params metadata of a simulate_chunk job ({err!r} missing): {_fix(path)}") from err
    if schema.remove_metadata().names != PATCH_SCHEMA.names:
        raise PatchFileError(f"{path}: columns {schema.names} are not those of psng.io.PATCH_SCHEMA: {_fix(path)}")
    return held, span, np.unique(patches)


def verify_patches(files, expected: dict | None = None) -> None:
    """Check that each chunk file holds what the plan says, or raise :class:`PatchFileError`.

    ``expected`` maps each planned path (as the workflow names it) to what the file holds:
    ``sim_set``, ``channel``, ``case``, ``zone`` and ``patches`` ([start, stop)), e.g.
    :func:`psng.config.plan.patch_plan`.  Each file's own metadata (written by
    :func:`write_table`) must record that cell and patch range, its ``patch`` column must hold
    exactly that range, and every planned file of each cell that ``files`` touch must be among
    them.  Without ``expected``, each file must hold the cell its path names
    (``<set>/<channel>/<case>/<zone>/chunkNNN.parquet``) and the patches its metadata says, and
    no patch may be in two files of a cell (a known-answer file, ``checks/powerlaw/<channel>/<case>/<zone>.parquet``,
    the cell its path names).  Reads the footers and the ``patch`` column only.
    """
    files = [str(f) for f in files]
    plan = {os.path.normpath(k): v for k, v in expected.items()} if expected is not None else None
    seen: dict[tuple, list] = {}
    for path in files:
        want = None
        if plan is not None:
            want = plan.get(os.path.normpath(path))
            if want is None:
                raise PatchFileError(f"{path}: not in the plan of this configuration (a stale chunk of another chunk_size or set size?)")
        held, span, patches = _read_identity(path)
        if want is not None:
            want_cell, want_span = {k: want[k] for k in CELL_KEYS}, [int(v) for v in want["patches"]]
        else:
            want_cell, want_span = {**held, **_cell_of_path(path)}, span
        if held != want_cell or span != want_span:
            what = "/".join(str(held[k]) for k in CELL_KEYS)
            should = "/".join(str(want_cell[k]) for k in CELL_KEYS)
            says = "the plan says" if want is not None else "its path says"
            raise PatchFileError(
                f"{path}: holds {what} {_span(*span)}, {says} {should} {_span(*want_span)} "
                f"(a chunk file copied over another?): {_fix(path)}"
            )
        if patches.size != span[1] - span[0] or (patches.size and (patches[0] != span[0] or patches[-1] != span[1] - 1)):
            held_patches = _spans(patches.tolist())
            raise PatchFileError(f"{path}: its patch column holds {held_patches}, its metadata says {_span(*span)}: {_fix(path)}")
        seen.setdefault(tuple(held[k] for k in CELL_KEYS), []).append((span, path))
    for cell, spans in seen.items():
        spans.sort()
        for (a, path_a), (b, path_b) in zip(spans, spans[1:], strict=False):
            if b[0] < a[1]:
                raise PatchFileError(
                    f"{path_b}: {_span(b[0], min(a[1], b[1]))} of {'/'.join(cell)} are also in {path_a}: "
                    f"rm the file that does not belong and rerun the same snakemake command"
                )
    if plan is not None:
        given = {os.path.normpath(f) for f in files}
        for path, want in plan.items():
            if tuple(want[k] for k in CELL_KEYS) in seen and path not in given:
                raise PatchFileError(f"{path}: a chunk of {'/'.join(str(want[k]) for k in CELL_KEYS)} missing from the files read")


def read_patches(files, expected: dict | None = None, **read_kwargs):
    """:func:`verify_patches`, then ``pandas.read_parquet(files, **read_kwargs)`` (e.g.
    ``columns=``, ``filters=``); a file that fails to read is named with the fix.

    A file copied over another, truncated, or holding other patches than its metadata says
    stops the job with a :class:`PatchFileError` naming the file and the fix (example:
    :func:`write_table`)."""
    import pandas as pd

    files = [str(f) for f in files]
    verify_patches(files, expected)
    try:
        return pd.read_parquet(files, **read_kwargs)
    except (pa.ArrowException, OSError) as err:
        for path in files:  # which one: read each alone
            try:
                pq.read_table(path)
            except (pa.ArrowException, OSError) as err_one:
                raise PatchFileError(f"{path}: not a readable Parquet file, truncated or corrupt ({err_one}): {_fix(path)}") from err
        raise


def read_checked(path, expected: dict, **read_kwargs):
    """``pandas.read_parquet`` of a result file whose ``psng.params`` metadata must hold ``expected``.

    For the simulation files outside the plan of :func:`verify_patches` (e.g. the source-only
    patches of rule simulate_source_counts, whose metadata names their ``counts_model`` and
    ``channel``): a file copied over another, truncated or unreadable stops the job naming it
    and the fix.

    Parameters
    ----------
    path : str or pathlib.Path
        The Parquet file (written by :func:`write_table`).
    expected : dict
        Keys of its ``psng.params`` and the values the reader needs.
    **read_kwargs
        Passed to ``pandas.read_parquet`` (``columns=``, ``filters=``).

    Returns
    -------
    pandas.DataFrame
        The file's rows.

    Raises
    ------
    PatchFileError
        If the file is unreadable, has no ``psng.params`` or holds another value of a key.
    """
    import pandas as pd

    fix = rm_fix(path)
    try:
        params = read_metadata(path)["psng.params"]
    except (pa.ArrowException, OSError, KeyError, ValueError) as err:
        raise PatchFileError(f"{path}: not a readable result file with psng.params, truncated or corrupt ({err!r}): {fix}") from None
    for key, value in expected.items():
        if params.get(key) != value:
            raise PatchFileError(f"{path}: holds {key} {params.get(key)!r}, this job needs {value!r} (a file copied over another?): {fix}")
    try:
        return pd.read_parquet(path, **read_kwargs)
    except (pa.ArrowException, OSError) as err:
        raise PatchFileError(f"{path}: not a readable Parquet file, truncated or corrupt ({err}): {fix}") from None


def pivot_unique(rows, index, columns, values):
    """``rows.pivot(index, columns, values)``, refusing duplicates: each (index, columns) cell
    must come from exactly one row.  Two rows for one cell mean a patch is in the dataset twice
    (e.g. a chunk file copied over another); the error names the first duplicated keys instead
    of silently keeping one of them."""
    keys = list(index) + list(columns)
    dup = rows.duplicated(keys, keep=False)
    if dup.any():
        first = rows.loc[dup, keys].drop_duplicates().head(3).to_dict("records")
        raise ValueError(f"{int(dup.sum())} rows share their {keys} with another row (first: {first}): duplicated patches in the inputs?")
    return rows.pivot(index=list(index), columns=list(columns), values=values)


#: Where :func:`move_stale` puts the files of an older plan: ``results/stale/<UTC time>/`` and
#: their path under ``results/``.
STALE_ROOT = "results/stale"


def stale_files(folders, planned) -> list[str]:
    """The files under ``folders`` that a dataset reader sees and the plan does not list.

    A reader of ``results/patches`` (``pandas.read_parquet`` of the folder, ``pyarrow.dataset``,
    DuckDB's ``**/*.parquet``) reads every file whose name does not start with ``.`` or ``_``
    (a chunk being written is hidden, :func:`write_table`); after a change of ``chunk_size``, of
    a set's size or of the cases, the files of the older plan are such files.

    Parameters
    ----------
    folders : sequence of str
        The folders (relative to the working directory, as the plan names files), e.g.
        ``results/patches``; a missing one holds nothing.
    planned : iterable of str
        Every file the plan's jobs write there (e.g. the keys of
        :func:`psng.config.plan.patch_plan`).

    Returns
    -------
    list of str
        The visible files that are not planned, sorted, as ``folder/...`` paths.
    """
    wanted = {os.path.normpath(p) for p in planned}
    out = []
    for folder in folders:
        for here, dirs, names in os.walk(folder):
            dirs[:] = [d for d in dirs if not d.startswith((".", "_"))]  # hidden from the readers too
            out += [p for p in (os.path.normpath(os.path.join(here, n)) for n in names if not n.startswith((".", "_"))) if p not in wanted]
    return sorted(out)


def move_stale(files, root: str = "results", stale_root: str = STALE_ROOT, stamp: str | None = None) -> str | None:
    """Move files out of the readers' way, keeping their paths, into ``stale_root/<stamp>/``.

    Each file goes to ``stale_root/stamp/<its path under root>``; the folders it leaves empty
    are removed (up to ``root``'s subfolders).

    Parameters
    ----------
    files : sequence of str
        Paths under ``root`` (:func:`stale_files`).
    root : str, optional
        The results folder (default ``results``).
    stale_root : str, optional
        Where the moved files go (default :data:`STALE_ROOT`).
    stamp : str, optional
        The subfolder of this move (default the UTC time, ``YYYYMMDDTHHMMSSZ``).

    Returns
    -------
    str or None
        The folder the files went to; None if there were none.

    Raises
    ------
    ValueError
        If a file is not under ``root`` or is under ``stale_root``.
    """
    import time

    if not files:
        return None
    stamp = stamp or time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target_root = os.path.join(stale_root, stamp)
    for path in files:
        rel = os.path.relpath(path, root)
        if rel.startswith(os.pardir) or os.path.normpath(path).startswith(os.path.normpath(stale_root) + os.sep):
            raise ValueError(f"{path}: not a file of {root}/ outside {stale_root}/")
        target = os.path.join(target_root, rel)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        os.replace(path, target)
        folder = os.path.dirname(path)
        while folder and os.path.normpath(os.path.dirname(folder)) != os.path.normpath(root) and not os.listdir(folder):
            os.rmdir(folder)
            folder = os.path.dirname(folder)
    return target_root


def log_to(path: str | Path):
    """Send this process's stdout and stderr to ``path`` (a workflow job's log)."""
    handle = open(path, "w", buffering=1)  # noqa: SIM115 - open for the life of the job
    sys.stdout = sys.stderr = handle
    return handle


def save_figure(fig, paths, dpi: int = 120) -> None:
    """Save a matplotlib figure to each of ``paths`` (format from the suffix).  A PDF is written
    without the creation date matplotlib stamps in it by default, so that a rerun of the same
    configuration gives the same bytes (PNG carries no date)."""
    for path in [paths] if isinstance(paths, str | Path) else paths:
        pdf = str(path).endswith(".pdf")
        fig.savefig(path, dpi=dpi, metadata={"CreationDate": None} if pdf else None)
