"""Integrity of the per-patch dataset: every reader checks each chunk file against the plan
(a copied, truncated or stray file stops the run naming the file and the fix), and an
interrupted write leaves nothing that a dataset reader picks up."""

import os
import re
import shutil
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pytest

from psng.config.plan import patch_plan
from psng.config.schema import load, validate
from psng.io import PATCH_SCHEMA, PatchFileError, read_patches, verify_patches, write_table
from psng.labels import MHW_FILTERS

from .conftest import REPO

ZONE_CELL = ("power", "70GHz", "500mJy", "high")


def chunk_table(sim_set, channel, case, zone, start, stop):
    """A small valid chunk: rows (total, pixel) and (total, beam) per patch."""
    n = 2 * (stop - start)
    cols = {name: [None] * n for name in PATCH_SCHEMA.names}
    cols.update(
        sim_set=[sim_set] * n,
        channel=[channel] * n,
        case=[case] * n,
        zone=[zone] * n,
        patch=[p for p in range(start, stop) for _ in range(2)],
        component=["total"] * n,
        filter=["pixel", "beam"] * (stop - start),
        k2=[float(p) for p in range(n)],
        k3=[0.0] * n,
        k4=[0.0] * n,
        skewness=[0.0] * n,
        kurtosis=[3.0] * n,
    )
    return pa.table(cols)


def write_chunk(root, sim_set, channel, case, zone, chunk, start, stop):
    path = Path(root) / "results" / "patches" / sim_set / channel / case / zone / f"chunk{chunk:03d}.parquet"
    params = {"sim_set": sim_set, "channel": channel, "case": case, "zone": zone, "patches": [start, stop], "seed": 7}
    write_table(chunk_table(sim_set, channel, case, zone, start, stop), path, params)
    return path


@pytest.fixture()
def cells(tmp_path, monkeypatch):
    """Two cells of 12 patches in chunks of 5 (0-4, 5-9, 10-11), written as the workflow
    writes them; returns the plan (relative path -> what the file holds)."""
    monkeypatch.chdir(tmp_path)
    plan = {}
    for case in ("500mJy", "1000mJy"):
        for chunk, (start, stop) in enumerate([(0, 5), (5, 10), (10, 12)]):
            path = write_chunk(".", "power", "70GHz", case, "high", chunk, start, stop)
            rel = str(path.relative_to("."))
            plan[rel] = {"sim_set": "power", "channel": "70GHz", "case": case, "zone": "high", "patches": [start, stop]}
    return plan


def test_intact_chunks_read_as_pandas_reads_them(cells):
    files = list(cells)
    verify_patches(files, expected=cells)
    filters = [("filter", "==", "beam")]
    got = read_patches(files, expected=cells, columns=["case", "patch", "k2"], filters=filters)
    pd.testing.assert_frame_equal(got, pd.read_parquet(files, columns=["case", "patch", "k2"], filters=filters), check_exact=True)
    assert sorted(got[got["case"] == "500mJy"].patch) == list(range(12))


def test_a_chunk_copied_over_another_is_refused_naming_the_file(cells):
    # The defect: chunk001 (patches 5-9) copied over chunk000 (0-4) gave duplicated patches
    # 5-9 and no 0-4, and Tables 1-5 changed with rc 0.
    target = "results/patches/power/70GHz/500mJy/high/chunk000.parquet"
    shutil.copy("results/patches/power/70GHz/500mJy/high/chunk001.parquet", target)
    with pytest.raises(PatchFileError) as err:
        read_patches(list(cells), expected=cells)
    text = str(err.value)
    assert target in text and f"rm {target}" in text
    assert "5-9" in text and "0-4" in text, text
    assert len(text.splitlines()) <= 3


def test_a_chunk_of_another_case_is_refused(cells):
    # Same patch range, another cell: only the file's own identity (its metadata) tells.
    target = "results/patches/power/70GHz/500mJy/high/chunk002.parquet"
    shutil.copy("results/patches/power/70GHz/1000mJy/high/chunk002.parquet", target)
    with pytest.raises(PatchFileError, match=re.escape(target) + r".*1000mJy.*rm " + re.escape(target)):
        verify_patches(list(cells), expected=cells)
    # without a plan the file's path is what it must hold
    with pytest.raises(PatchFileError, match=re.escape(target)):
        verify_patches(list(cells))


def test_a_truncated_chunk_is_refused_naming_the_file_and_the_rm(cells):
    target = Path("results/patches/power/70GHz/1000mJy/high/chunk001.parquet")
    data = target.read_bytes()
    target.write_bytes(data[: len(data) // 2])
    with pytest.raises(PatchFileError, match=re.escape(f"rm {target}")) as err:
        read_patches(list(cells), expected=cells)
    assert "truncated" in str(err.value) or "corrupt" in str(err.value)


def test_patches_disagreeing_with_the_metadata_are_refused(cells):
    target = "results/patches/power/70GHz/500mJy/high/chunk001.parquet"
    params = {"sim_set": "power", "channel": "70GHz", "case": "500mJy", "zone": "high", "patches": [5, 10]}
    write_table(chunk_table(*ZONE_CELL, 5, 9), target, params)  # claims 5-9, holds 5-8
    with pytest.raises(PatchFileError, match=re.escape(target) + ".*5-8"):
        verify_patches(list(cells), expected=cells)


def test_a_missing_chunk_and_an_unplanned_file_are_refused(cells):
    files = list(cells)
    missing = files.pop(1)
    with pytest.raises(PatchFileError, match=re.escape(missing)):
        verify_patches(files, expected=cells)
    stray = write_chunk(".", "power", "70GHz", "500mJy", "high", 3, 12, 14)
    with pytest.raises(PatchFileError, match=re.escape(str(stray)) + ".*not in the plan"):
        verify_patches([*cells, str(stray)], expected=cells)


def test_duplicated_patches_are_refused_without_a_plan(tmp_path):
    a = write_chunk(tmp_path, *ZONE_CELL, 0, 0, 5)
    b = write_chunk(tmp_path, *ZONE_CELL, 1, 3, 8)
    with pytest.raises(PatchFileError, match="3-4"):
        verify_patches([a, b])


def test_an_interrupted_write_leaves_nothing_a_dataset_reader_reads(tmp_path, monkeypatch):
    # A job killed between the write and the rename left chunkNNN.parquet.tmp beside the
    # data, which pd.read_parquet("results/patches") (the README's example) then read.
    good = write_chunk(tmp_path, *ZONE_CELL, 0, 0, 5)

    def killed(self, target):
        raise KeyboardInterrupt("killed before the rename")

    with monkeypatch.context() as m:
        m.setattr(Path, "replace", killed)
        with pytest.raises(KeyboardInterrupt):
            write_chunk(tmp_path, *ZONE_CELL, 1, 5, 10)
    root = tmp_path / "results" / "patches"
    leftovers = [p for p in root.rglob("*") if p.is_file() and p != good]
    assert leftovers, "the interrupted write left no temporary file: the test does not test"
    assert all(p.name.startswith((".", "_")) for p in leftovers), leftovers
    expect = pd.read_parquet(good)
    pd.testing.assert_frame_equal(pd.read_parquet(root), expect, check_exact=True)
    assert ds.dataset(root, format="parquet").count_rows() == len(expect)
    duckdb = pytest.importorskip("duckdb")
    n = duckdb.sql(f"select count(*) n from '{root}/**/*.parquet'").df().n[0]
    assert n == len(expect)


def test_the_plan_is_the_workflow_file_list():
    cfg = validate(load(REPO / "config" / "test.yaml"))
    plan = patch_plan(cfg)
    assert len(plan) == 2 * (8 + 3 * 3 + 2 * 3)
    cell = {k: v for k, v in plan.items() if k.startswith("results/patches/gaussian/70GHz/gaussian/high/")}
    assert [v["patches"] for v in cell.values()] == [[0, 5], [5, 10], [10, 15], [15, 20], [20, 24]]
    assert plan["results/patches/fit/100GHz/1000mJy/low/chunk000.parquet"] == {
        "sim_set": "fit",
        "channel": "100GHz",
        "case": "1000mJy",
        "zone": "low",
        "patches": [0, 4],
    }


# The scripts of the rules whose inputs are chunk files (patch_files / channel_patch_files).
# (map_gaussianity no longer reads the flat sets: its combined test is trained on its own null and training skies)
PATCH_READERS = {"table1", "table1_explained", "table2", "cumulant_fit", "noise_check", "powerlaw_check", "eq14_check", "foreground_check"}


def test_every_chunk_reader_of_the_workflow_verifies_its_inputs():
    scripts = {p.stem: p.read_text() for p in (REPO / "workflow" / "scripts").glob("*.py")}
    unverified = {name for name, text in scripts.items() if re.search(r"read_parquet\(\s*list\(\s*sm\.input", text)}
    assert not unverified, f"chunk files read without verification in {sorted(unverified)}"
    verified = {name for name, text in scripts.items() if "read_patches(" in text}
    assert verified == PATCH_READERS


def test_a_figure_saved_at_another_time_is_the_same_bytes(tmp_path, monkeypatch):
    """psng.io.save_figure: a PDF drawn from the same numbers at another time is the same
    file (results reproducible bit for bit).  matplotlib's default, the deliberately wrong
    variant, stamps the time in it (SOURCE_DATE_EPOCH stands in for the clock)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from psng.io import save_figure

    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    saved, plain = {}, {}
    for epoch in ("1000000000", "1700000000"):
        monkeypatch.setenv("SOURCE_DATE_EPOCH", epoch)
        save_figure(fig, [tmp_path / f"a{epoch}.pdf", tmp_path / f"a{epoch}.png"])
        saved[epoch] = [(tmp_path / f"a{epoch}.{ext}").read_bytes() for ext in ("pdf", "png")]
        fig.savefig(tmp_path / f"b{epoch}.pdf")
        plain[epoch] = (tmp_path / f"b{epoch}.pdf").read_bytes()
    plt.close(fig)
    assert saved["1000000000"] == saved["1700000000"]
    assert plain["1000000000"] != plain["1700000000"]


def test_columns_from_buffers_equal_pyarrows_own_conversion():
    """psng.io.column and string_column (the per-patch tables' columns, built from numpy
    buffers) hold the same values and nulls as pa.array of the same values; a wrong mask, the
    deliberately wrong variant, does not."""
    import numpy as np

    from psng.io import column, string_column

    values = np.array([0.5, -1.25, 3.0, 7.0, 1e-300, 2.0, 4.0, 8.0, 9.0])
    valid = np.array([True, False, True, True, False, True, True, True, False])
    assert column(values, valid).equals(pa.array(values, mask=~valid))
    assert column(values.astype(np.int32)).equals(pa.array(values.astype(np.int32)))
    assert not column(values, ~valid).equals(pa.array(values, mask=~valid))
    labels, codes = ["total", None, "mhw2", "db4"], np.array([0, 2, 1, 3, 3, 0, 1, 2, 0])
    assert string_column(labels, codes).equals(pa.array([labels[c] for c in codes], type=pa.string()))
    with pytest.raises(TypeError, match="bool"):
        column(valid)


def test_a_simulation_job_never_imports_pandas(tmp_path):
    """pa.array imports pandas on its first call (0.3-0.6 s here, a tenth of a simulation
    job's time): a simulation job builds and writes its table without it."""
    import subprocess
    import sys

    code = f"""
import sys
from psng.io import write_table
from psng.simulation.products import products_for
from psng.simulation.simulate import _rows_table
import numpy as np
scales = {{f"mhw{{n}}": {{"scale_arcmin": 5.0, "fit_scales_arcmin": [4.0, 5.0, 6.0]}} for n in (1, 2, 3)}}
products = products_for("fit", True, scales)
table = _rows_table(products, np.ones((2, len(products), 5)), np.array([3, 4]), "fit", "70GHz", "400mJy", 0.4, "low", np.arange(2), 1)
write_table(table, {str(tmp_path / "x.parquet")!r}, {{}})
assert "pandas" not in sys.modules, "pandas was imported"
assert "pyarrow.compute" not in sys.modules, "pyarrow.compute was imported (a cast)"
"""
    subprocess.run([sys.executable, "-c", code], check=True)
    rows = pd.read_parquet(tmp_path / "x.parquet")
    assert rows.n_sources.notna().sum() == 2 * 11 and set(rows.half_sky) == {0, 1}  # 11 sources rows per patch


@pytest.mark.parametrize("script", ["simulate_chunk", "simulate_background", "simulate_powerlaw"])
def test_the_imports_of_a_simulation_job_load_neither_pandas_nor_scipy(script):
    """Each of the grid's ~100 simulation jobs pays its imports at start-up: pandas costs
    about 0.3 s there and scipy (its integrate, through psng.theory) as much, against a few
    seconds of simulation per job; the judging modules import them where they run.  The
    script's own top-level imports are run in a fresh interpreter."""
    import ast
    import subprocess
    import sys

    tree = ast.parse((REPO / "workflow" / "scripts" / f"{script}.py").read_text())
    imports = [ast.unparse(node) for node in tree.body if isinstance(node, (ast.Import, ast.ImportFrom))]
    assert any("psng" in line for line in imports), imports
    check = ['heavy = sorted(m for m in ("pandas", "scipy") if m in sys.modules)', "assert not heavy, heavy"]
    code = "\n".join(["import sys", *imports, *check])
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, f"{script}: {result.stderr.strip().splitlines()[-1]}"


# --- The background files (rule simulate_background), read by the flux limits' jobs -------------
#
# Each corruption below was measured on main by a tester (issue #27, item 1): a spectra file of
# another channel, or 64 KiB of zeros in one, gave rc 0 and a changed Table 1; 4 KiB of random
# bytes gave "test statistics missing" naming no file; a truncated rows file a bare BadZipFile.
# A flux limit's job must refuse each, naming the file and the rm that makes Snakemake write
# the pair again (rule simulate_background).

BG_PATCHES = {"000": range(0, 3), "001": range(3, 6)}


def _background_sky(patch):
    """Cheap inputs of a background job: a power-law C_l, uniform noise, power-law counts, no foregrounds."""
    import numpy as np

    from psng.simulation.inputs import SkyInputs
    from psng.sky.counts import power_law
    from psng.sky.noise import UniformNoise

    ell = np.arange(int(patch.ell_max) + 10)
    cl = 1e-10 / (ell + 20.0) ** 2
    scales = {f: {"scale_arcmin": 6.0, "fit_scales_arcmin": [5.0, 6.0, 7.0]} for f in MHW_FILTERS}
    noise = UniformNoise(patch, {"high": 2e-5, "low": 1e-5})
    return SkyInputs(cl=cl, scales=scales, noise=noise, counts=power_law(20.0, 2.3, 1e-3, 10.0, name="test_counts"))


@pytest.fixture()
def backgrounds(tmp_path, monkeypatch):
    """The background files of power/<channel>/high chunk000 (patches 0-2) of 70 and 100 GHz and
    chunk001 (3-5) of 70 GHz, written by simulate_background as the workflow lays them out, on a
    128 x 128 patch; returns (paths, read) where read(channel, chunk) is the 1000mJy job of those
    patches reading them (simulate_chunk with the files)."""
    from psng.flatsky import FlatPatch
    from psng.simulation.background import BackgroundFiles
    from psng.simulation.inputs import SimJob
    from psng.simulation.simulate import simulate_background, simulate_chunk
    from psng.sky.instrument import Channel

    monkeypatch.chdir(tmp_path)
    patch = FlatPatch(128, 3.0)
    sky = _background_sky(patch)
    channels = {"70GHz": Channel("70GHz", 70.0, 14.0), "100GHz": Channel("100GHz", 100.0, 9.5)}
    paths = {}
    for name, chunk in [("70GHz", "000"), ("70GHz", "001"), ("100GHz", "000")]:
        root = Path("results/background/power") / name / "high"
        root.mkdir(parents=True, exist_ok=True)
        spectra, rows = root / f"chunk{chunk}.spectra.npy", root / f"chunk{chunk}.rows.npz"
        simulate_background(SimJob("power", None, "high", BG_PATCHES[chunk]), channels[name], patch, sky, 7, spectra, rows)
        paths[name, chunk] = (str(spectra), str(rows))

    def read(name, chunk):
        job = SimJob("power", "1000mJy", "high", BG_PATCHES[chunk])
        with BackgroundFiles(*paths[name, chunk]) as files:
            return simulate_chunk(job, channels[name], patch, sky, 7, background=files).to_pandas()

    return paths, read


def _refused(read, paths, name="70GHz", chunk="000", culprit=None):
    """The job of (name, chunk) stops with one message naming the culprit file and the rm of the pair."""
    spectra, rows = paths[name, chunk]
    with pytest.raises(ValueError) as err:
        read(name, chunk)
    text = str(err.value)
    assert (culprit or spectra) in text, text
    assert f"rm {spectra} {rows} and rerun the same snakemake command" in text, text
    assert len(text.splitlines()) == 1, text
    return text


def test_intact_background_files_are_read(backgrounds):
    paths, read = backgrounds
    rows = read("70GHz", "000")
    assert sorted(set(rows.patch)) == [0, 1, 2] and rows.k2.notna().all()


def test_a_spectra_file_of_another_channel_is_refused(backgrounds):
    # the tester's: cp .../power/100GHz/high/chunk000.spectra.npy .../power/70GHz/high/chunk000.spectra.npy
    paths, read = backgrounds
    shutil.copy(paths["100GHz", "000"][0], paths["70GHz", "000"][0])
    text = _refused(read, paths)
    assert "digest" in text


def test_a_zeroed_block_in_a_spectra_file_is_refused(backgrounds):
    # 64 KiB of zeros written into the spectra (dd conv=notrunc): the header intact, patch 1's spectrum zeroed
    paths, read = backgrounds
    spectra = paths["70GHz", "000"][0]
    with open(spectra, "r+b") as f:
        f.seek(128 * 65 * 8 + 1000)  # inside patch 1 (128 x 65 complex64 per patch, after the 128-byte header)
        f.write(bytes(64 * 1024))
    text = _refused(read, paths)
    assert "patch 1" in text or "patch 2" in text


def test_random_bytes_in_a_spectra_file_are_refused(backgrounds):
    # 4 KiB of random bytes (NaNs among them: on main, "test statistics missing" in table1, naming no file)
    import numpy as np

    paths, read = backgrounds
    spectra = paths["70GHz", "000"][0]
    with open(spectra, "r+b") as f:
        f.seek(20_000)
        f.write(np.random.default_rng(1).bytes(4096))
    _refused(read, paths)


def test_a_truncated_rows_file_is_refused(backgrounds):
    # on main a bare zipfile.BadZipFile traceback
    paths, read = backgrounds
    rows = Path(paths["70GHz", "000"][1])
    data = rows.read_bytes()
    rows.write_bytes(data[: len(data) // 2])
    text = _refused(read, paths, culprit=str(rows))
    assert "truncated" in text or "corrupt" in text


def test_a_damaged_array_in_a_rows_file_is_refused(backgrounds):
    # one flipped byte inside an array of the .npz (its CRC-32 and its SHA-256 both fail)
    import numpy as np

    paths, read = backgrounds
    rows = Path(paths["70GHz", "000"][1])
    with np.load(rows) as data:
        target = data["summary"].tobytes()[8:16]
    blob = bytearray(rows.read_bytes())
    at = blob.index(target)
    blob[at] ^= 0x40
    rows.write_bytes(bytes(blob))
    _refused(read, paths, culprit=str(rows))


def test_a_rows_file_of_another_chunk_is_refused(backgrounds):
    paths, read = backgrounds
    shutil.copy(paths["70GHz", "001"][1], paths["70GHz", "000"][1])
    text = _refused(read, paths, culprit=paths["70GHz", "000"][1])
    assert "patches" in text and "[3, 4, 5]" in text and "[0, 1, 2]" in text, text


def test_a_rows_file_of_another_channel_is_refused(backgrounds):
    paths, read = backgrounds
    shutil.copy(paths["100GHz", "000"][1], paths["70GHz", "000"][1])
    text = _refused(read, paths, culprit=paths["70GHz", "000"][1])
    assert "'100GHz'" in text and "'70GHz'" in text


def test_background_files_record_their_chunk_and_configuration(backgrounds, tmp_path):
    """With the job's configuration slice (background_config, as the workflow's two rules pass
    it), the files record their chunk and the slice's SHA-256: a rows file of another chunk is
    refused naming the chunk, and the files of another configuration (here another beam, which
    the rest of the identity does not hold) naming the key that differs."""
    from psng.flatsky import FlatPatch
    from psng.simulation.background import BackgroundFiles
    from psng.simulation.inputs import SimJob
    from psng.simulation.jobs import background_config
    from psng.simulation.simulate import simulate_background, simulate_chunk
    from psng.sky.instrument import Channel

    patch = FlatPatch(128, 3.0)
    sky = _background_sky(patch)
    params = {"seed": 7, "patch": {"npix": 128, "pixel_arcmin": 3.0, "border_pixels": 0}, "noise": {"model": "uniform"}}
    beams = {"70GHz": 14.0, "70GHz_other_beam": 13.0}
    files, configs = {}, {}
    for label, chunk in [("70GHz", "000"), ("70GHz", "001"), ("70GHz_other_beam", "000")]:
        block = {"frequency_ghz": 70.0, "fwhm_arcmin": beams[label], "noise_rms": {"high": 2e-5, "low": 1e-5}}
        p = {**params, "instrument": block, "patches": [BG_PATCHES[chunk].start, BG_PATCHES[chunk].stop]}
        configs[label, chunk] = background_config(p, sim_set="power", channel="70GHz", zone="high", chunk=chunk)
        files[label, chunk] = (tmp_path / f"{label}{chunk}.spectra.npy", tmp_path / f"{label}{chunk}.rows.npz")
        job = SimJob("power", None, "high", BG_PATCHES[chunk])
        simulate_background(job, Channel.from_config("70GHz", block), patch, sky, 7, *files[label, chunk], config=configs[label, chunk])

    def read(spectra, rows):
        job = SimJob("power", "1000mJy", "high", BG_PATCHES["000"])
        with BackgroundFiles(spectra, rows) as bg:
            simulate_chunk(job, Channel("70GHz", 70.0, 14.0), patch, sky, 7, background=bg, background_config=configs["70GHz", "000"])

    spectra, rows = files["70GHz", "000"]
    read(spectra, rows)  # its own
    shutil.copy(files["70GHz", "001"][1], rows)
    fix = r": rm .*70GHz000.spectra.npy .*70GHz000.rows.npz and rerun"
    with pytest.raises(ValueError, match=r"chunk is '001', this job needs '000' .*" + fix):
        read(spectra, rows)
    for source, target in zip(files["70GHz_other_beam", "000"], (spectra, rows), strict=True):
        shutil.copy(source, target)
    with pytest.raises(ValueError, match=r"config.instrument.fwhm_arcmin is 13.0, this job needs 14.0 .*: rm .*70GHz000.spectra.npy"):
        read(spectra, rows)


def test_the_background_rules_pass_the_configuration_slice_the_files_record():
    """psng.simulation.jobs.BACKGROUND_PARAMS is the params of rule simulate_background, and
    rule simulate_chunk has each of them (it rebuilds the slice to compare it with the files')."""
    from psng.simulation.jobs import BACKGROUND_PARAMS

    text = (REPO / "workflow" / "rules" / "simulation.smk").read_text()

    def params_of(rule):
        block = text.split(f"rule {rule}:", 1)[1].split("\nrule ", 1)[0]
        lines = block.split("    params:\n", 1)[1].split("    script:", 1)[0].splitlines()
        return [line.strip().split("=", 1)[0] for line in lines if re.match(r"^        \w+=", line)]

    assert tuple(params_of("simulate_background")) == BACKGROUND_PARAMS
    assert set(BACKGROUND_PARAMS) <= set(params_of("simulate_chunk"))


# --- The pools every simulation job reads (rules rms_pool, foreground_pool) ----------------------


def _write_pools(root):
    """A 70 and a 100 GHz rms pool and foreground pool, as rules rms_pool and foreground_pool write them."""
    import numpy as np

    from psng.integrity import job_identity, save_npz
    from psng.sky.foregrounds import ForegroundPool

    rng = np.random.default_rng(3)
    for channel in ("70GHz", "100GHz"):
        maps = {zone: rng.uniform(1e-5, 4e-5, (4, 32, 32)).astype(np.float32) for zone in ("high", "low")}
        save_npz(root / f"{channel}_rms_pool.npz", job_identity({"seed": 7}, channel=channel), **maps)
        pool = ForegroundPool(rng.normal(size=(3, 32, 32)), np.full(3, 1 / 3), ("a", "b", "c"))
        pool.save(root / f"{channel}_pool.npz", job_identity({"seed": 7}, channel=channel))


def _open_pool(kind, path):
    import numpy as np

    from psng.sky.foregrounds import ForegroundPool
    from psng.sky.rms_pool import RmsMapPool

    if kind == "rms":
        pool = RmsMapPool.load(path, ("high", "low"), channel="70GHz")
        return pool.rms_map("high", np.random.default_rng(0))  # reads (and checks) the zone's maps
    return ForegroundPool.load(path, channel="70GHz")


@pytest.mark.parametrize("kind, name", [("rms", "{}_rms_pool.npz"), ("foreground", "{}_pool.npz")])
@pytest.mark.parametrize("damage", ["another channel", "zeroed block", "truncated"])
def test_a_pool_of_another_channel_or_damaged_is_refused(tmp_path, kind, name, damage):
    """A pool copied from another channel was read on trust (the noise or foregrounds of one
    channel in the other's patches, rc 0); zeroed bytes and a truncated file too, or as a bare
    zip error.  Each is refused naming the file and its rm."""
    _write_pools(tmp_path)
    target = tmp_path / name.format("70GHz")
    _open_pool(kind, target)  # intact
    data = bytearray(target.read_bytes())
    if damage == "another channel":
        shutil.copy(tmp_path / name.format("100GHz"), target)
    elif damage == "zeroed block":
        data[len(data) // 3 : len(data) // 3 + 1024] = bytes(1024)
        target.write_bytes(bytes(data))
    else:
        target.write_bytes(bytes(data[: len(data) // 2]))
    with pytest.raises(ValueError) as err:
        _open_pool(kind, target)
    text = str(err.value)
    assert str(target) in text and f"rm {target} and rerun the same snakemake command" in text, text
    if damage == "another channel":
        assert "'100GHz'" in text and "'70GHz'" in text


# --- No stale chunks: the README's readers of results/patches see only the plan's files ---------


def test_stale_files_are_the_visible_files_the_plan_does_not_list_and_move_aside(tmp_path, monkeypatch):
    """psng.io.stale_files / move_stale: what a dataset reader sees beside the plan's files (a
    hidden chunk being written is not stale) goes to results/stale/<stamp>/ with its path,
    and the folders it leaves empty go."""
    from psng.io import move_stale, stale_files

    monkeypatch.chdir(tmp_path)
    planned = [str(write_chunk(".", *ZONE_CELL, 0, 0, 3)), str(write_chunk(".", *ZONE_CELL, 1, 3, 5))]
    old = [str(write_chunk(".", *ZONE_CELL, 2, 4, 5)), str(write_chunk(".", "power", "70GHz", "300mJy", "high", 0, 0, 2))]
    hidden = Path("results/patches/power/70GHz/500mJy/high/.chunk003.parquet.tmp")
    hidden.write_bytes(b"being written")
    planned = [os.path.normpath(p) for p in planned]
    assert stale_files(["results/patches", "results/nowhere"], planned) == sorted(os.path.normpath(p) for p in old)
    where = move_stale(stale_files(["results/patches"], planned), stamp="T0")
    assert where == os.path.join("results", "stale", "T0")
    assert sorted(str(p) for p in Path(where).rglob("*.parquet")) == sorted(os.path.join(where, os.path.relpath(p, "results")) for p in old)
    assert stale_files(["results/patches"], planned) == [] and hidden.exists()
    assert not Path("results/patches/power/70GHz/300mJy").exists() and Path("results/patches").is_dir()
    assert move_stale([]) is None


def _readme_readers():
    """The Python block of README.md's "Outputs and how to read them": the documented readers of results/patches."""
    text = (REPO / "README.md").read_text()
    section = text.split("## Outputs and how to read them", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1 and "results/patches" in blocks[0], blocks
    return blocks[0]


#: A small plan on one channel (uniform noise, no foregrounds): 3 + 2 patches per zone of the
#: gaussian and power sets, 2 half skies of 1 + 1 of the fit set, one flux limit.
TINY = """
channels: [70GHz]
noise: {model: uniform}
foregrounds: {enabled: false}
source_counts: {model: dezotti2005}
flux_limits_jy: [1.0]
powerlaw_check: {flux_limits_jy: [1.0]}
reporting: {flux_limits_jy: [1.0], separation_flux_limits_jy: [1.0], fit_flux_limit_jy: 1.0}
sets: {gaussian: {high: 3, low: 2}, power: {high: 3, low: 2}, fit: {half_skies: 2, high: 1, low: 1}}
"""


@pytest.mark.workflow
def test_after_a_chunk_size_change_the_readmes_readers_see_no_stale_rows(tmp_path, monkeypatch, capsys):
    """The tester's defect: after a change of chunk_size the README's pandas and DuckDB readers
    of results/patches read the older chunking's files beside the new ones (3,572 duplicated
    rows on config/test.yaml).  Here: the Monte Carlo of a tiny plan in chunks of 2, then of 3
    (`--config chunk_size=3`, the same command otherwise); the README's own code, pyarrow's
    dataset and DuckDB's glob then read each patch once, and the older files are in
    results/stale/."""
    import subprocess
    import sys

    from .conftest import copy_workflow

    work = copy_workflow(tmp_path)
    (work / "config" / "tiny.yaml").write_text(TINY)
    run = [sys.executable, "-m", "snakemake", "--cores", "2", "--until", "simulate_chunk"]
    run += ["--configfile", "config/test.yaml", "config/tiny.yaml"]
    for chunk_size in (2, 3):
        cmd = [*run, "--config", f"chunk_size={chunk_size}"]
        proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    patches = {"gaussian": {"high": 3, "low": 2}, "power": {"high": 3, "low": 2}, "fit": {"high": 2, "low": 2}}
    cases = {"gaussian": 1, "power": 2, "fit": 1}
    keys = ["sim_set", "channel", "case", "zone", "patch", "component", "filter", "scale_arcmin", "dwt_level", "dwt_band"]
    readers = {}
    monkeypatch.chdir(work)
    exec(_readme_readers(), readers)  # noqa: S102 - the README's own code
    capsys.readouterr()  # (its DuckDB table, shown)
    dataset = ds.dataset("results/patches", format="parquet").to_table().to_pandas()
    globbed = readers["duckdb"].sql("select * from 'results/patches/**/*.parquet'").df()
    stale = sorted(str(p.relative_to("results/stale")) for p in Path("results/stale").rglob("*.parquet"))
    for name, df in {"README pandas": readers["df"], "pyarrow.dataset": dataset, "DuckDB glob": globbed}.items():
        assert not df.duplicated(keys).any(), f"{name}: {int(df.duplicated(keys).sum())} duplicated rows"
        n = df.groupby(["sim_set", "case", "zone"]).patch.nunique()
        assert n.groupby(level="sim_set").size().to_dict() == {s: 2 * c for s, c in cases.items()}, name
        for (sim_set, _case, zone), count in n.items():
            assert count == patches[sim_set][zone], (name, sim_set, zone, count)
    assert len(readers["df"]) == len(dataset) == len(globbed)
    assert not readers["mhw2"].duplicated(keys).any()
    # chunks of 2 leave chunk001 of every 3-patch zone (patch 2), now in chunk000; the run said so
    assert "files of an older plan" in proc.stderr, proc.stderr[-3000:]
    assert any(s.endswith("patches/gaussian/70GHz/gaussian/high/chunk001.parquet") for s in stale), stale


# --- The checks' Monte Carlos: their files name what they hold, and the readers compare ----------


def test_a_known_answer_file_copied_across_channels_is_refused(tmp_path, monkeypatch):
    """The known-answer sky's files (rule simulate_powerlaw, read by powerlaw_check without a
    plan) were read on trust: another channel's copied over one passed.  Its path names its
    channel, case and zone, which its metadata must hold."""
    monkeypatch.chdir(tmp_path)
    files = {}
    for channel in ("70GHz", "100GHz"):
        path = Path("results/checks/powerlaw") / channel / "1000mJy" / "high.parquet"
        params = {"sim_set": "fit", "channel": channel, "case": "1000mJy", "zone": "high", "patches": [0, 4]}
        write_table(chunk_table("fit", channel, "1000mJy", "high", 0, 4), path, params)
        files[channel] = str(path)
    verify_patches(list(files.values()))
    shutil.copy(files["100GHz"], files["70GHz"])
    target = re.escape(files["70GHz"])
    with pytest.raises(PatchFileError, match=target + r": holds fit/100GHz/1000mJy/high .*: rm " + target):
        read_patches(list(files.values()))


def test_a_source_counts_file_of_another_model_is_refused(tmp_path):
    """The source-only patches (rule simulate_source_counts, read by counts_check and table4)
    were read on trust: another model's file copied over one changed Table 4 with rc 0."""
    from psng.io import read_checked

    table = pa.table({"model": ["m"], "channel": ["70GHz"], "patch": [0], "k3": [1.0]})
    paths = {}
    for model in ("paper_fit", "dezotti2005"):
        paths[model] = tmp_path / model / "70GHz.parquet"
        write_table(table, paths[model], {"counts_model": model, "channel": "70GHz"}, schema=None)
    assert len(read_checked(paths["paper_fit"], {"counts_model": "paper_fit", "channel": "70GHz"})) == 1
    shutil.copy(paths["dezotti2005"], paths["paper_fit"])
    target = re.escape(str(paths["paper_fit"]))
    with pytest.raises(PatchFileError, match=target + r": holds counts_model 'dezotti2005', this job needs 'paper_fit' .*: rm " + target):
        read_checked(paths["paper_fit"], {"counts_model": "paper_fit", "channel": "70GHz"})
    paths["paper_fit"].write_bytes(paths["dezotti2005"].read_bytes()[:100])
    with pytest.raises(PatchFileError, match=target + r": not a readable .*: rm " + target):
        read_checked(paths["paper_fit"], {"counts_model": "paper_fit", "channel": "70GHz"})


def test_the_hit_map_is_checked_against_its_digest(tmp_path):
    """The coarse hit map (rule hit_map) stays a plain .npy file (the sphere's rules read it with
    numpy.load); its digest is in hits.json beside it, which rms_pool and fig1 check: zeroed
    bytes in it, or a file of another shape, were read on trust (every rms pool, hence every
    patch's noise, changed with rc 0)."""
    import numpy as np

    from psng.integrity import IntermediateFileError, load_npy, save_npy

    hits, digest = tmp_path / "hits.npy", tmp_path / "hits.json"
    values = np.arange(12 * 16**2, dtype=np.float64)
    save_npy(hits, digest, {"config_hash": "x"}, values)
    assert (load_npy(hits, digest) == values).all() and (np.load(hits) == values).all()
    fix = f"rm {hits} {digest} and rerun the same snakemake command"
    with open(hits, "r+b") as f:
        f.seek(1000)
        f.write(bytes(512))
    with pytest.raises(IntermediateFileError, match=re.escape(f"{hits}: differs from the digest in {digest}") + ".*" + re.escape(fix)):
        load_npy(hits, digest)
    hits.write_bytes(hits.read_bytes()[:100])
    with pytest.raises(IntermediateFileError, match=re.escape(f"{hits}: not a readable .npy file") + ".*" + re.escape(fix)):
        load_npy(hits, digest)
    digest.write_text("{")
    with pytest.raises(IntermediateFileError, match=re.escape(f"{digest}: not the digest of {hits}") + ".*" + re.escape(fix)):
        load_npy(hits, digest)


def test_the_simulation_jobs_json_inputs_must_be_their_channels(tmp_path):
    """The optimal scales and the counts model a simulation job reads (SkyInputs.from_files):
    another channel's copied over one was read on trust (a counts model of 100 GHz in the 70 GHz
    patches, rc 0); a truncated one was a bare JSONDecodeError."""
    import json

    from psng.flatsky import FlatPatch
    from psng.integrity import IntermediateFileError
    from psng.simulation.inputs import SkyInputs
    from psng.sky.counts import power_law, to_json_dict
    from psng.sky.instrument import Channel

    channel = Channel("70GHz", 70.0, 14.0, {"high": 2e-5, "low": 1e-5})
    patch = FlatPatch(64, 3.0)
    (tmp_path / "cl.txt").write_text("".join(f"{ell} {1e-10 / (ell + 20.0) ** 2}\n" for ell in range(400)))
    scales = {"channel": "70GHz", **{f: {"scale_arcmin": 6.0, "fit_scales_arcmin": [5.0, 6.0, 7.0]} for f in MHW_FILTERS}}
    (tmp_path / "scales.json").write_text(json.dumps(scales))
    counts = to_json_dict(power_law(20.0, 2.3, 1e-3, 10.0, name="m"))
    for ghz in (70.0, 100.0):
        (tmp_path / f"counts{ghz:.0f}.json").write_text(json.dumps({**counts, "model": {"name": "m", "channel_ghz": ghz}}))
    files = dict(cl=tmp_path / "cl.txt", scales=tmp_path / "scales.json", channel=channel, noise_model="uniform", patch=patch)
    sky = SkyInputs.from_files(**files, counts=tmp_path / "counts70.json")
    assert sky.counts is not None and sky.scales["channel"] == "70GHz"
    with pytest.raises(IntermediateFileError, match=r"counts100.json: a counts model of 100.0 GHz, this job's channel is 70.0 GHz .*: rm "):
        SkyInputs.from_files(**files, counts=tmp_path / "counts100.json")
    other = Channel("100GHz", 100.0, 9.5, {"high": 2e-5, "low": 1e-5})
    with pytest.raises(
        IntermediateFileError, match=r"scales.json: channel is '70GHz', this job needs '100GHz' .*: rm .*scales.json and rerun"
    ):
        SkyInputs.from_files(**{**files, "channel": other})
    (tmp_path / "scales.json").write_text(json.dumps(scales)[:50])
    with pytest.raises(
        IntermediateFileError, match=r"scales.json: not a readable JSON file, truncated or corrupt .*: rm .*scales.json and rerun"
    ):
        SkyInputs.from_files(**files)
