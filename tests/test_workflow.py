"""End to end: the workflow on config/test.yaml, its Parquet dataset, and reproducibility
whatever the number of cores and the chunk size.  The tests read one run (conftest.test_config_run);
a test that changes files does so in a copy, and a test that compares two runs makes its second one."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

import psng.filters.statistics
from psng.io import PATCH_SCHEMA, read_metadata
from psng.labels import COMBINED

from .conftest import copy_workflow
from .conftest import snakemake_test_config as snakemake

pytestmark = pytest.mark.workflow


def sort_rows(df):
    keys = ["sim_set", "channel", "case", "zone", "patch", "component", "filter", "scale_arcmin", "dwt_level", "dwt_band"]
    return df.sort_values(keys, kind="stable").reset_index(drop=True)


def test_every_cell_is_written_and_reads_as_one_dataset(test_config_run):
    duckdb = pytest.importorskip("duckdb")
    # test.yaml, chunks of 5: per channel, gaussian 24+12 patches (5+3 files), power 6+3 for
    # nosources and each of 2 flux limits (3 x 3 files), fit 8+4 for each flux limit (2 x 3 files)
    files = sorted((test_config_run / "results" / "patches").rglob("*.parquet"))
    assert len(files) == 2 * (8 + 3 * 3 + 2 * 3)
    con = duckdb.connect()
    glob = str(test_config_run / "results" / "patches" / "**" / "*.parquet")
    counts = con.sql(f"select sim_set, channel, \"case\", zone, count(distinct patch) n from '{glob}' group by all order by all").df()
    expect = {"gaussian": {"high": 24, "low": 12}, "power": {"high": 6, "low": 3}, "fit": {"high": 8, "low": 4}}
    for row in counts.itertuples():
        assert row.n == expect[row.sim_set][row.zone], row
    assert set(counts["case"]) == {"gaussian", "nosources", "500mJy", "1000mJy"}
    assert len(counts) == 2 * (2 + 3 * 2 + 2 * 2)
    df = pd.read_parquet(test_config_run / "results" / "patches")
    assert list(df.columns)[: len(PATCH_SCHEMA.names)] == PATCH_SCHEMA.names
    assert df.loc[df["case"].isin(["gaussian", "nosources"]), "flux_limit_jy"].isna().all()
    # nosources is the power set's sky less its sources: its CMB rows equal those of 500mJy
    power = df[(df.sim_set == "power") & (df.component == "cmb")].set_index(["channel", "zone", "patch", "filter"])
    assert (power[power["case"] == "nosources"].k2 == power[power["case"] == "500mJy"].k2).all()
    assert "sources" not in set(df[df["case"] == "nosources"].component)
    fit = df[df.sim_set == "fit"]
    assert set(fit.half_sky.dropna().astype(int)) == {0, 1}


def test_metadata_and_products(test_config_run):
    meta = read_metadata(next((test_config_run / "results" / "patches" / "fit").rglob("*.parquet")))
    assert len(meta["psng.config_hash"]) == 64
    assert meta["psng.version"]
    assert meta["psng.moments_kernel"] == psng.filters.statistics.KERNEL  # the jobs' kernel, as this interpreter's
    assert "seed" in meta["psng.params"]
    assert (test_config_run / "results" / "spectra" / "cmb_lensed_tt.txt").exists()
    assert (test_config_run / "results" / "scales" / "70GHz.json").exists()
    check = pd.read_csv(test_config_run / "results" / "checks" / "eq14_sources.csv")
    assert set(check.statistic) == {"K3", "K4", "N"}
    products = ("figures/fig1_hits.png", "figures/example_patches.png", "noise/70GHz_rms_pool.npz", "counts/paper_fit/100GHz.json",
                "foregrounds/70GHz_pool.npz", "tables/table1_power.md", "figures/fig2_power.png", "figures/fig2_power.pdf")  # fmt: skip
    for name in products:
        assert (test_config_run / "results" / name).stat().st_size > 0, name
    noise = pd.read_csv(test_config_run / "results" / "checks" / "noise_k4.csv")
    assert set(noise.zone) == {"high", "low"} and (noise.k4_pool > 0).all()
    counts = pd.read_csv(test_config_run / "results" / "checks" / "counts_models.csv")
    assert {"paper_fit", "dezotti2005"} <= set(counts.model)  # --configfile merges onto config.yaml
    fg = pd.read_csv(test_config_run / "results" / "checks" / "foregrounds.csv")
    assert set(fg.statistic) == {"k3", "k4"} and (fg.n_half_skies == 2).all()
    table1 = pd.read_csv(test_config_run / "results" / "tables" / "table1_power.csv")
    # per channel: nosources + 2 flux limits, each with 3 MHW x 2 statistics, 2 Daubechies
    # wavelets x 2 statistics (best band) and the combined statistic
    assert len(table1) == 2 * 3 * (6 + 4 + 1)
    assert table1.power.between(0, 1).all() and (table1.power_lo <= table1.power).all() and (table1.power <= table1.power_hi).all()
    assert set(table1[table1["filter"] == "mhw2"].n_null) == {36}
    # Tables 2-5, Figure 3, the known-answer check: present, with the paper's columns beside ours
    t2 = pd.read_csv(test_config_run / "results" / "tables" / "table2_component_cumulants.csv")
    assert {"noise_high", "noise_low", "cmb", "galactic_foregrounds", "point_sources_1.0jy", "point_sources_0.5jy"} <= set(t2.component)
    t3 = pd.read_csv(test_config_run / "results" / "tables" / "table3_cumulant_fit.csv")
    # per channel and flux limit, both estimators; the default is marked
    assert len(t3) == 2 * 2 * 2 and {"k3_mean", "k3_rms", "k3_ps_mean", "dk3_mean", "paper_k3_mean", "k4_bias_in_errors"} <= set(t3.columns)
    assert set(t3[t3["default"]].estimator) == {"gaussian_total"} and set(t3.estimator) == {"gaussian_total", "noise_only"}
    t4 = pd.read_csv(test_config_run / "results" / "tables" / "table4_counts_models.csv")
    assert set(t4.model) == {"paper_fit", "dezotti2005", "toffolatti_standin"}
    t5 = pd.read_csv(test_config_run / "results" / "tables" / "table5_powerlaw_fit.csv")
    t5_columns = {"alpha_mean", "alpha_ps_mean", "a_mean", "a_ps_mean", "paper_alpha_mean", "n_excluded", "excluded_half_skies"}
    assert t5_columns <= set(t5.columns)
    assert set(t5.estimator) == {"gaussian_total", "noise_only"}
    recovery = pd.read_csv(test_config_run / "results" / "checks" / "powerlaw_recovery_100GHz.csv")
    assert {"error_of_mean", "offset_in_errors", "bias_pct", "recovered"} <= set(recovery.columns)
    summary = (test_config_run / "results" / "summary.md").read_text()
    for heading in ("What is calibrated and what is predicted", "Run cost", "Table 1", "Table 2", "Table 3", "Table 5", "Known answer"):
        assert f"## {heading}" in summary, heading
    assert "calibrated" in summary and "predicted" in summary
    for name in ("figures/fig3_counts_powerlaw.png", "tables/table3_cumulant_fit.md", "checks/powerlaw_recovery_100GHz.csv"):
        assert (test_config_run / "results" / name).stat().st_size > 0, name


def test_one_core_and_another_chunk_size_give_the_same_rows(test_config_run, tmp_path):
    # a second Monte Carlo of its own (one channel, 1 core, chunks of 4): the comparison is of two runs
    work = tmp_path / "run_b"
    work.mkdir()
    copy_workflow(work)
    shutil.copytree(test_config_run / "results" / "spectra", work / "results" / "spectra")
    snakemake(
        work, "--cores", "1", "--config", "chunk_size=4", "channels=[100GHz]", "--forcerun", "simulate_chunk", "--until", "simulate_chunk"
    )
    a = pd.read_parquet(test_config_run / "results" / "patches")
    b = pd.read_parquet(work / "results" / "patches")
    a = sort_rows(a[a.channel == "100GHz"])
    pd.testing.assert_frame_equal(a, sort_rows(b), check_exact=True)


def test_a_copied_chunk_stops_the_run_naming_the_file(test_config_run, tmp_path):
    # The defect: a chunk file copied over another (patches 5-9 twice, 0-4 missing) changed
    # Tables 1-5 with rc 0.  Now the reader stops, naming the file and the fix; the fix works.
    work = tmp_path / "copied"
    shutil.copytree(test_config_run, work, symlinks=True)
    target = "results/patches/fit/100GHz/500mJy/high/chunk000.parquet"
    shutil.copy(work / "results/patches/fit/100GHz/500mJy/high/chunk001.parquet", work / target)
    cmd = [sys.executable, "-m", "snakemake", "--configfile", "config/test.yaml", "--cores", "1", "--until", "table2"]
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0, text[-3000:]
    assert f"{target}: holds fit/100GHz/500mJy/high patches 5-7" in text and f"rm {target}" in text, text[-3000:]
    (work / target).unlink()
    snakemake(work, "--cores", "1", "--until", "table2")
    name = "tables/table2_component_cumulants.csv"
    pd.testing.assert_frame_equal(pd.read_csv(work / "results" / name), pd.read_csv(test_config_run / "results" / name), check_exact=True)


def test_a_run_killed_mid_way_resumes_to_the_same_tables(test_config_run, tmp_path):
    # kill -9 of the whole run (its process group) once a few chunks are written; then, as
    # README says, `snakemake --unlock` and the same command again: the tables are those of
    # the uninterrupted run.  (The CAMB spectrum is reused: the Monte Carlo is what is cut.)  A run of
    # its own: the run that is killed and resumed is what is tested, against the shared uninterrupted one.
    work = tmp_path / "killed"
    work.mkdir()
    copy_workflow(work)
    shutil.copytree(test_config_run / "results" / "spectra", work / "results" / "spectra")
    cmd = [sys.executable, "-m", "snakemake", "--configfile", "config/test.yaml", "--cores", "2"]
    proc = subprocess.Popen(cmd, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    patches = work / "results" / "patches"
    deadline = time.monotonic() + 900
    try:
        while len(list(patches.rglob("chunk*.parquet"))) < 4:
            assert proc.poll() is None, "the run ended before it was killed"
            assert time.monotonic() < deadline, "no chunk written in 15 minutes"
            time.sleep(0.1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    n_done = len(list(patches.rglob("chunk*.parquet")))
    assert n_done < 2 * (8 + 3 * 3 + 2 * 3), "killed after the Monte Carlo: the test does not test"
    locked = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    assert locked.returncode != 0 and "unlock" in (locked.stdout + locked.stderr), "a killed run no longer leaves its lock: update README"
    snakemake(work, "--unlock")
    snakemake(work, "--cores", "2")
    tables = sorted(p.name for p in (test_config_run / "results" / "tables").glob("*.csv"))
    assert tables == sorted(p.name for p in (work / "results" / "tables").glob("*.csv")) and len(tables) >= 6
    for name in tables:
        a, b = (pd.read_csv(run / "results" / "tables" / name) for run in (test_config_run, work))
        pd.testing.assert_frame_equal(a, b, check_exact=True, obj=name)
    # the figures too, byte for byte, though drawn minutes apart (PDFs carry no creation date)
    figures = sorted(p.name for p in (test_config_run / "results" / "figures").iterdir())
    assert any(name.endswith(".pdf") for name in figures) and figures == sorted(p.name for p in (work / "results" / "figures").iterdir())
    for name in figures:
        assert (test_config_run / "results" / "figures" / name).read_bytes() == (work / "results" / "figures" / name).read_bytes(), name


def test_the_maps_target_analyses_a_healpix_map_end_to_end(test_config_run, tmp_path):
    # `snakemake --cores 2 maps` (README): a maps entry pointing at a HEALPix FITS map (here a
    # Gaussian nside-512 map, K_CMB, NESTED) writes the kept pixels, the map's optimal scales,
    # its rows per region and kept sky, the null, the tests, the cumulant fit and the figure; a
    # bad entry stops the dry run before any job, naming the key.
    import healpy as hp
    import numpy as np
    import yaml

    from psng.sky.spectra import camb_lensed_tt
    from psng.sphere.fitsio import write_map
    from psng.sphere.healpix import pixel_side_arcmin
    from psng.sphere.maps import MAP_SCHEMA
    from psng.sphere.synthetic import synthetic_map
    from psng.sphere.windows import pixel_window

    work = tmp_path / "maps"  # a copy: the test adds a map and configurations, and writes results/maps
    shutil.copytree(test_config_run, work, symlinks=True)
    (work / "data" / "maps").mkdir(exist_ok=True)
    cl = camb_lensed_tt(yaml.safe_load((work / "config" / "config.yaml").read_text())["cosmology"], 3 * 512 - 1)
    sky, _ = synthetic_map(cl, pixel_window(512), 14.0, 70.0, 512, 3.51e-5 * 3.0 / pixel_side_arcmin(512), 9)
    write_map(work / "data" / "maps" / "gauss512.fits", sky, nest=True)
    write_map(work / "data" / "maps" / "coarse.fits", np.zeros(hp.nside2npix(256)))
    entry = dict(
        path="data/maps/gauss512.fits", units="K_CMB", channel="70GHz", flux_limit_jy=1.0, null_realisations=4, realisations_per_job=2
    )
    (work / "config" / "maps.yaml").write_text(yaml.safe_dump({"maps": {"gauss": entry}}))
    cmd = [sys.executable, "-m", "snakemake", "maps", "--cores", "2", "--configfile", "config/test.yaml", "config/maps.yaml"]
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = work / "results" / "maps" / "gauss"
    rows = pd.read_parquet(out / "regions.parquet")
    assert set(MAP_SCHEMA.names) <= set(rows.columns) and rows.region.nunique() == 81  # 80 regions and the kept sky
    tests = pd.read_csv(out / "gaussianity.csv")
    assert {"filter", "statistic", "n_regions", "n_above", "p_value", "detected"} <= set(tests.columns)
    assert COMBINED in set(tests["filter"]) and (tests.n_regions == 80).all() and (tests.n_null.iloc[:6] == 4 * 80).all()
    fit = pd.read_csv(out / "cumulants.csv")
    assert list(fit.quantity) == ["k3", "k4", "alpha", "a"] and {"estimate", "gls_error", "null_scatter"} <= set(fit.columns)
    assert (out / "regions.png").stat().st_size > 10_000
    # a map coarser than nside 512: the configuration stops before any job, naming the entry and key
    bad = dict(entry, path="data/maps/coarse.fits")
    (work / "config" / "bad.yaml").write_text(yaml.safe_dump({"maps": {"coarse": bad}}))
    cmd = [sys.executable, "-m", "snakemake", "maps", "-n", "--cores", "2", "--configfile", "config/test.yaml", "config/bad.yaml"]
    proc = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
    assert (
        proc.returncode != 0 and "config key 'maps.coarse.path'" in proc.stdout + proc.stderr and "below 512" in proc.stdout + proc.stderr
    )
    assert not (work / "results" / "maps" / "coarse").exists()
