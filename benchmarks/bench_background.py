"""Write and read of one background job's spectra (rule simulate_background) in each candidate
file format: time and size.

    python benchmarks/bench_background.py [--patches 1000] [--repeat 3] [--dir DIR]

One paper-size chunk: ``chunk_size`` patches of the paper-scale configuration (config/config.yaml),
each the observed spectrum of the patch's CMB, noise and foregrounds on the half-plane Fourier grid
(``FlatPatch.spectrum_shape``, complex in psng.simulation.simulate.MAP_DTYPE).  A job writes them one
patch at a time, as it draws them; a flux limit's job reads them back one patch at a time, into
its workspace (psng.simulation.background.BackgroundFiles.read).  The formats:

- ``hand``: a .npy header written by hand
  (``numpy.lib.format.write_array_header_2_0``), the patches streamed after it, read back by
  seek and readinto at a computed offset;
- ``npy``: what psng writes and reads (psng.simulation.background: ``write_background``,
  ``BackgroundFiles.read``; with a small rows file beside): a standard .npy file, written a
  patch at a time through ``numpy.lib.format.open_memmap`` and read with
  ``numpy.load(mmap_mode="r")``; ``npy-msync``: the same file flushed (msync) before it is
  unmapped: a synchronous write to disk, which no other output of the workflow pays (an unmapped
  page, like a written one, is in the page cache, and the mapping's close hands it to a shared
  file system as a write's close does);
- ``npy-save``: ``numpy.save`` of the whole chunk, stacked in memory first (the chunk's size in
  memory: 252 MiB at paper scale, 2.5 GiB at config/cluster.yaml's chunk_size of 10000), read as ``npy``;
- ``arrow``: an Arrow IPC (Feather v2) file, one record batch per patch of one
  fixed-size-list<float32> column (Arrow has no complex type), read memory-mapped
  (``pyarrow.memory_map``, ``ipc.open_file(...).get_batch``), zero-copy, viewed as complex.

Times are the best of ``--repeat`` (seconds; the files in the page cache, as a job that reads
what its set's background job has just written finds them; no fsync but ``npy-msync``'s);
every read is checked against what was written.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def spectra(n: int, shape: tuple, dtype) -> np.ndarray:
    """``n`` random spectra (a job's background spectra are noise-like: nothing to compress)."""
    rng = np.random.default_rng(0)
    real = rng.standard_normal((n, *shape, 2)).astype(np.empty(0, dtype).real.dtype)
    return real.view(dtype).reshape(n, *shape)


def write_hand(path, data):
    with open(path, "wb") as out:
        header = {"descr": np.lib.format.dtype_to_descr(data.dtype), "fortran_order": False, "shape": data.shape}
        np.lib.format.write_array_header_2_0(out, header)
        for spectrum in data:
            out.write(memoryview(np.ascontiguousarray(spectrum)).cast("B"))


def read_hand(path, out, n):
    with open(path, "rb") as f:
        np.lib.format.read_magic(f)
        shape, _, dtype = np.lib.format.read_array_header_2_0(f)
        start, size = f.tell(), int(np.prod(shape[1:])) * dtype.itemsize
        for row in range(n):
            f.seek(start + row * size)
            f.readinto(memoryview(out).cast("B"))
            yield out


def _rows_path(path):
    return Path(path).with_suffix(".npz")


def write_psng(path, data):
    """psng.simulation.background.write_background, with a patch's few rows and no sources."""
    from psng.simulation.background import Background, write_background

    rows, summary = np.zeros((5, 3)), np.zeros(4)
    backgrounds = (Background(spectrum, summary, np.empty(0), rows, None) for spectrum in data)
    write_background(path, _rows_path(path), {"patches": list(range(len(data)))}, backgrounds, len(data), data.shape[1:], data.dtype, 5)


def read_psng(path, out, n):
    from psng.simulation.background import BackgroundFiles

    with BackgroundFiles(path, _rows_path(path)) as files:
        for row in range(n):
            yield files.read(row, out).observed


def write_npy_msync(path, data):
    stored = np.lib.format.open_memmap(path, mode="w+", dtype=data.dtype, shape=data.shape)
    for row, spectrum in enumerate(data):
        stored[row] = spectrum
    stored.flush()
    del stored


def read_npy(path, out, n):
    stored = np.load(path, mmap_mode="r")
    for row in range(n):
        np.copyto(out, stored[row])
        yield out
    del stored


def write_npy_save(path, data):
    stacked = np.empty_like(data)  # a job would stack its patches as it draws them
    for row, spectrum in enumerate(data):
        stacked[row] = spectrum
    np.save(path, stacked)


def write_arrow(path, data):
    import pyarrow as pa
    import pyarrow.ipc as ipc

    width = 2 * math.prod(data.shape[1:])
    schema = pa.schema([pa.field("spectrum", pa.list_(pa.float32(), width))], metadata={"shape": str(data.shape[1:])})
    with ipc.new_file(str(path), schema) as writer:
        for spectrum in data:
            values = pa.array(np.ascontiguousarray(spectrum).view(np.float32).reshape(-1))
            writer.write_batch(pa.record_batch([pa.FixedSizeListArray.from_arrays(values, width)], schema=schema))


def read_arrow(path, out, n):
    import pyarrow as pa
    import pyarrow.ipc as ipc

    with pa.memory_map(str(path), "r") as source:
        reader = ipc.open_file(source)
        for row in range(n):
            values = reader.get_batch(row).column(0).values.to_numpy(zero_copy_only=True)
            np.copyto(out, values.view(out.dtype).reshape(out.shape))
            yield out


FORMATS = {
    "hand": (write_hand, read_hand, ".npy"),
    "npy": (write_psng, read_psng, ".npy"),
    "npy-msync": (write_npy_msync, read_npy, ".npy"),
    "npy-save": (write_npy_save, read_npy, ".npy"),
    "arrow": (write_arrow, read_arrow, ".arrow"),
}


def best_of(repeat: int, call) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--patches", type=int, help="patches in the chunk (default: the paper-scale chunk_size)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--dir", type=Path, help="where the files are written (default: a scratch folder)")
    args = parser.parse_args()
    from psng.config.schema import load, validate
    from psng.flatsky import FlatPatch
    from psng.simulation.simulate import MAP_DTYPE

    config = validate(load(REPO / "config" / "config.yaml"))
    patch = FlatPatch.from_config(config["patch"])
    n = args.patches or config["chunk_size"]
    dtype = np.result_type(MAP_DTYPE, np.complex64)
    data = spectra(n, patch.spectrum_shape, dtype)
    out = np.empty(patch.spectrum_shape, dtype=dtype)
    print(f"{n} patches of {patch.spectrum_shape} {dtype}: {data.nbytes / 2**20:.1f} MiB of spectra; best of {args.repeat}")
    print(f"{'format':11} {'write s':>8} {'read s':>8} {'MiB':>8} {'overhead B':>10} {'write MB/s':>10} {'read MB/s':>9}")
    with tempfile.TemporaryDirectory(dir=args.dir) as scratch:
        for name, (write, read, suffix) in FORMATS.items():
            path = Path(scratch) / f"chunk{suffix}"

            def read_all(read=read, path=path, name=name):
                for row, got in enumerate(read(path, out, n)):
                    if row in (0, n - 1) and not np.array_equal(got, data[row]):
                        raise AssertionError(f"{name}: patch {row} read back differs")

            t_write = best_of(args.repeat, lambda write=write, path=path: write(path, data))
            t_read = best_of(args.repeat, read_all)
            size = os.path.getsize(path)
            mb = data.nbytes / 1e6
            rates = f"{mb / t_write:10.0f} {mb / t_read:9.0f}"
            print(f"{name:11} {t_write:8.3f} {t_read:8.3f} {size / 2**20:8.2f} {size - data.nbytes:10d} {rates}")
            for written in (path, _rows_path(path)):
                written.unlink(missing_ok=True)


if __name__ == "__main__":
    main()
