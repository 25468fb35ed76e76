"""Checked intermediate files: a job reads only what the job that wrote the file wrote.

A ``.npz`` file (or a ``.npy`` with a JSON file beside it) carries its identity (whose file it is:
cell, seed, the SHA-256 of the writing job's configuration slice) and the SHA-256 of every
array's bytes; the reader checks both and turns any damage into one
:class:`IntermediateFileError` naming the file and the ``rm`` that fixes it.  Which files, and
what each reader checks: ``docs/architecture.md``, "Checked files".
"""

from __future__ import annotations

import hashlib
import json
import zipfile

import numpy as np

__all__ = [
    "IntermediateFileError",
    "rm_fix",
    "config_hash",
    "job_identity",
    "sha256_of",
    "save_npz",
    "load_npz",
    "save_npy",
    "load_npy",
    "load_json",
    "check_identity",
]


class IntermediateFileError(ValueError):
    """An intermediate file that is not what its reader needs; the message names the file and the fix."""


def rm_fix(*paths) -> str:
    """The fix of a refused intermediate file: remove it (and its companions) and rerun.

    Parameters
    ----------
    *paths : str or pathlib.Path
        The files to remove: outputs of one job, which Snakemake then runs again.

    Returns
    -------
    str
        ``"rm A B and rerun the same snakemake command"``.

    Examples
    --------
    >>> rm_fix("a.npz", "a.json")
    'rm a.npz a.json and rerun the same snakemake command'
    """
    return f"rm {' '.join(str(p) for p in paths)} and rerun the same snakemake command"


def config_hash(params: dict) -> str:
    """SHA-256 of the canonical JSON of the configuration a job depends on.

    The patch files' ``psng.config_hash`` (:func:`psng.io.write_table`) and the checked files'
    ``config_hash`` (:func:`job_identity`).

    Parameters
    ----------
    params : dict
        The job's configuration slice (JSON values; others are written as ``str``).

    Returns
    -------
    str
        64 hexadecimal digits of the SHA-256 of the JSON with sorted keys and no spaces.

    Examples
    --------
    >>> config_hash({"seed": 1, "channel": "70GHz"}) == config_hash({"channel": "70GHz", "seed": 1})
    True
    """
    text = json.dumps(params, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def job_identity(params, **cell) -> dict:
    """The identity of a job's file: its cell, its configuration slice and that slice's SHA-256.

    Parameters
    ----------
    params : mapping
        The job's params (Snakemake's params or a dict: anything with ``items()``).
    **cell
        What the job is of (e.g. ``channel="70GHz"``): the keys a reader compares.

    Returns
    -------
    dict
        The cell's keys, ``config`` (the params and the cell, as JSON reads them back) and
        ``config_hash`` (:func:`config_hash` of ``config``).
    """
    config = json.loads(json.dumps({**dict(params.items()), **cell}, default=str))
    return {**cell, "config": config, "config_hash": config_hash(config)}


def sha256_of(array) -> str:
    """The SHA-256 of an array's bytes in C order (its dtype and shape are checked apart).

    Parameters
    ----------
    array : array_like
        The values (a C-contiguous array is hashed without a copy).

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    return hashlib.sha256(np.ascontiguousarray(array).data).hexdigest()


def _record(array: np.ndarray) -> dict:
    return {"dtype": array.dtype.str, "shape": list(array.shape), "sha256": sha256_of(array)}


def save_npz(path, identity: dict, **arrays) -> None:
    """Write ``arrays`` as an uncompressed ``.npz`` file whose ``meta`` holds the identity and the digests.

    ``meta`` is the JSON of ``identity`` with an ``arrays`` entry: per array its dtype, shape
    and :func:`sha256_of`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file written (its name should end with ``.npz``: numpy adds it otherwise).
    identity : dict
        JSON values that say whose file this is (what :func:`load_npz` compares); no key ``arrays``.
    **arrays : array_like
        The arrays, by name (no ``meta``).

    Raises
    ------
    ValueError
        If ``identity`` has a key ``arrays`` or an array is named ``meta``.
    """
    if "arrays" in identity or "meta" in arrays:
        raise ValueError("save_npz: 'arrays' is the digests' key of meta and 'meta' no array's name")
    arrays = {name: np.asarray(value) for name, value in arrays.items()}
    meta = {**identity, "arrays": {name: _record(value) for name, value in arrays.items()}}
    np.savez(path, meta=np.array(json.dumps(meta, sort_keys=True)), **arrays)


#: What reading a damaged ``.npz`` raises: a truncated or overwritten zip (BadZipFile, EOFError,
#: OSError), a member whose CRC-32 fails (BadZipFile), a damaged ``.npy`` header or JSON
#: (ValueError), a missing member (KeyError).
READ_ERRORS = (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError)


def load_npz(path, expected: dict | None = None, fix: str | None = None, names=None) -> tuple[dict, dict]:
    """Read a file of :func:`save_npz`, checking its identity and every array's digest.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.npz`` file.
    expected : dict, optional
        Identity keys and the values the reader needs (:func:`check_identity`; default none).
    fix : str, optional
        What the message tells the user to do (default ``rm_fix(path)``).
    names : sequence of str, optional
        The arrays to read and check (default all of them).

    Returns
    -------
    meta : dict
        The file's ``meta``: its identity, and under ``arrays`` each array's dtype, shape and
        SHA-256.
    arrays : dict
        Name -> numpy.ndarray, each checked against its dtype, shape and SHA-256.

    Raises
    ------
    IntermediateFileError
        If the file cannot be read (truncated, not a ``.npz``, a member damaged), has no
        ``meta`` of :func:`save_npz`, is another job's (:func:`check_identity`) or an array
        differs from its digest.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = pathlib.Path(tmp.name, "pool.npz")
    >>> save_npz(path, job_identity({"seed": 1}, channel="70GHz"), maps=np.zeros((2, 4)))
    >>> meta, arrays = load_npz(path, expected={"channel": "70GHz"})
    >>> meta["channel"], arrays["maps"].shape
    ('70GHz', (2, 4))
    >>> load_npz(path, expected={"channel": "100GHz"})
    Traceback (most recent call last):
    ...
    psng.integrity.IntermediateFileError: ...pool.npz: channel is '70GHz', this job needs '100GHz' ...
    >>> tmp.cleanup()
    """
    fix = fix or rm_fix(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            try:
                meta = json.loads(str(data["meta"]))
                records = meta["arrays"]
            except (KeyError, TypeError, AttributeError, ValueError) as err:
                raise IntermediateFileError(
                    f"{path}: no identity and digests in its meta (written by an older psng, or not by the workflow: {err!r}): {fix}"
                ) from None
            if expected is not None:
                check_identity(path, meta, expected, fix)
            wanted = list(records) if names is None else list(names)
            arrays = {}
            for name in wanted:
                if name not in records:
                    raise IntermediateFileError(f"{path}: no array {name!r} (it holds {sorted(records)}): {fix}")
                arrays[name] = data[name]
    except IntermediateFileError:
        raise
    except READ_ERRORS as err:
        what = f"{type(err).__name__}: {err}"
        raise IntermediateFileError(f"{path}: not a readable .npz file, truncated or corrupt ({what}): {fix}") from None
    for name, value in arrays.items():
        if _record(value) != records[name]:
            raise IntermediateFileError(f"{path}: array {name!r} differs from the digest written with it (corrupt bytes?): {fix}")
    return meta, arrays


def save_npy(path, digest_path, identity: dict, array) -> None:
    """Write ``array`` as a standard ``.npy`` file and, beside it, a JSON file of its identity and digest.

    For a ``.npy`` file that other code reads as it is (``numpy.load``), which therefore cannot
    hold a ``meta`` entry: the JSON file holds the identity, the array's dtype, shape and
    :func:`sha256_of`.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.npy`` file.
    digest_path : str or pathlib.Path
        The JSON file beside it.
    identity : dict
        JSON values that say whose file this is (no keys ``dtype``, ``shape``, ``sha256``).
    array : array_like
        The values.
    """
    array = np.asarray(array)
    np.save(path, array)
    with open(digest_path, "w") as f:
        json.dump({**identity, **_record(array)}, f, indent=1, sort_keys=True)
        f.write("\n")


def load_npy(path, digest_path, expected: dict | None = None) -> np.ndarray:
    """Read a file of :func:`save_npy`, checking it against the identity and digest of its JSON file.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.npy`` file.
    digest_path : str or pathlib.Path
        Its JSON file.
    expected : dict, optional
        Identity keys and the values the reader needs (default none).

    Returns
    -------
    numpy.ndarray
        The array, checked.

    Raises
    ------
    IntermediateFileError
        If either file cannot be read, the identity differs, or the array differs from its
        dtype, shape or digest (the message names the file and the ``rm`` of both).
    """
    fix = rm_fix(path, digest_path)
    try:
        with open(digest_path) as f:
            held = json.load(f)
        record = {key: held[key] for key in ("dtype", "shape", "sha256")}
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise IntermediateFileError(f"{digest_path}: not the digest of {path} ({type(err).__name__}: {err}): {fix}") from None
    if expected is not None:
        check_identity(digest_path, held, expected, fix)
    try:
        array = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        raise IntermediateFileError(
            f"{path}: not a readable .npy file, truncated or corrupt ({type(err).__name__}: {err}): {fix}"
        ) from None
    if _record(array) != record:
        raise IntermediateFileError(
            f"{path}: differs from the digest in {digest_path} (corrupt bytes, or another file copied over it?): {fix}"
        )
    return array


def load_json(path, expected: dict | None = None) -> dict:
    """Read a JSON file a job wrote (an optimal-scales or counts-model file), naming it and its ``rm`` if it is unreadable or another's.

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file.
    expected : dict, optional
        Top-level keys and the values the reader needs (default none).

    Returns
    -------
    dict
        The file's object.

    Raises
    ------
    IntermediateFileError
        If the file cannot be read or parsed (e.g. truncated), or a key of ``expected`` differs.
    """
    fix = rm_fix(path)
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError) as err:
        what = f"{type(err).__name__}: {err}"
        raise IntermediateFileError(f"{path}: not a readable JSON file, truncated or corrupt ({what}): {fix}") from None
    if expected is not None:
        check_identity(path, data, expected, fix)
    return data


def check_identity(path, held: dict, expected: dict, fix: str) -> None:
    """Refuse a file whose identity is not the reader's: the first key whose value differs.

    Parameters
    ----------
    path : str or pathlib.Path
        The file (named in the message).
    held : dict
        The file's identity.
    expected : dict
        Keys and the values the reader needs.
    fix : str
        What the message tells the user to do (:func:`rm_fix`).

    Raises
    ------
    IntermediateFileError
        At the first key of ``expected`` whose value in ``held`` differs (or is missing).
    """
    for key, value in expected.items():
        if held.get(key) != value:
            where, got, want = _first_difference(key, held.get(key), value)
            raise IntermediateFileError(
                f"{path}: {where} is {_short(got)}, this job needs {_short(want)} (another job's file copied over it?): {fix}"
            )


def _first_difference(key: str, got, want) -> tuple:
    """The dotted key of the first difference of two values, and its values there (nested dicts descended)."""
    while isinstance(got, dict) and isinstance(want, dict):
        inner = next((k for k in [*want, *got] if got.get(k) != want.get(k)), None)
        if inner is None:
            break
        key, got, want = f"{key}.{inner}", got.get(inner), want.get(inner)
    return key, got, want


def _short(value, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
