"""The Monte Carlo engine: reproducibility, sharing of components, eq. 14 on simulations."""

import re
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from psng.io import PATCH_SCHEMA
from psng.labels import case_label, mhw_order
from psng.simulation.inputs import SimJob
from psng.simulation.simulate import example_maps, simulate_chunk
from psng.theory import mhw_cumulant_factor, source_pixel_cumulant
from psng.units import arcmin_to_rad, flux_to_temperature_factor

from .conftest import sem, simulate

CONTRACT = [
    "channel",
    "case",
    "flux_limit_jy",
    "zone",
    "patch",
    "component",
    "filter",
    "scale_arcmin",
    "k2",
    "k3",
    "k4",
    "skewness",
    "kurtosis",
]


def run(setup, patch, cl, sim_set, flux, indices, zone="high", seed=11, half_sky_size=None):
    case = "gaussian" if flux is None else case_label(flux)
    return simulate(setup, patch, sim_set, case, indices, zone=zone, seed=seed, half_sky_size=half_sky_size)


def test_two_chunkings_give_identical_rows(setup70, patch, cl):
    # A patch depends only on (seed, set, channel, component, zone, patch): chunks of 2+3
    # patches and one chunk of 5 give the same rows, bit for bit.
    whole = run(setup70, patch, cl, "fit", 0.5, range(5), half_sky_size=4)
    parts = [run(setup70, patch, cl, "fit", 0.5, r, half_sky_size=4) for r in (range(0, 2), range(2, 5))]
    joined = pd.concat(parts, ignore_index=True)
    pd.testing.assert_frame_equal(whole, joined, check_exact=True)


def test_table_carries_the_contract_columns(setup100, patch, cl):
    channel, sky = setup100
    table = simulate_chunk(SimJob("power", "400mJy", "low", range(2)), channel, patch, sky, seed=1)
    assert isinstance(table, pa.Table)
    for name in CONTRACT:
        assert name in table.column_names
    assert table.cast(PATCH_SCHEMA).schema.field("patch").type == pa.int32()
    df = table.to_pandas()
    assert set(df.component) == {"total", "cmb", "noise", "sources"}
    assert set(df[df.component == "total"]["filter"]) == {"pixel", "beam", "mhw1", "mhw2", "mhw3"}
    assert df.loc[df["filter"].isin(["pixel", "beam"]), "scale_arcmin"].isna().all()
    assert (df.flux_limit_jy == 0.4).all() and (df.channel == "100GHz").all()


def test_components_are_shared_across_flux_limits_and_sets_are_independent(setup70, patch, cl):
    # Within a set the CMB and noise of a patch are the same in every case and the sources
    # are cut, not redrawn; another set (another purpose) draws another sky.
    a = run(setup70, patch, cl, "fit", 0.5, range(3))
    b = run(setup70, patch, cl, "fit", 1.0, range(3))
    other = run(setup70, patch, cl, "power", 1.0, range(3))

    def sel(d, comp):
        return d[d.component == comp].sort_values(["patch", "filter"])[["k2", "k3", "k4"]].to_numpy()

    for comp in ("cmb", "noise"):
        assert np.array_equal(sel(a, comp), sel(b, comp))
        assert not np.allclose(sel(b, comp)[:2], sel(other, comp)[:2], rtol=1e-3, atol=0)
    na = a[(a.component == "sources") & (a["filter"] == "pixel")].n_sources.to_numpy()
    nb = b[(b.component == "sources") & (b["filter"] == "pixel")].n_sources.to_numpy()
    assert np.all(na <= nb) and np.all(nb - na < 10)


def test_noise_beam_row_is_the_noise_as_drawn(setup70, patch, cl):
    # Noise enters the observed map after the beam, so its beam and pixel rows coincide.
    df = run(setup70, patch, cl, "gaussian", None, range(2))
    noise = df[df.component == "noise"].set_index(["patch", "filter"])
    assert np.array_equal(
        noise.xs("beam", level="filter")[["k2", "k4"]].to_numpy(), noise.xs("pixel", level="filter")[["k2", "k4"]].to_numpy()
    )
    assert "sources" not in set(df.component)


@pytest.mark.parametrize("setup_name, flux", [("setup70", 0.5), ("setup100", 0.3)])
def test_eq14_on_simulated_source_maps(setup_name, flux, request, patch, cl):
    # eq. 14: the mean K3, K4 of beam + MHWn filtered source-only maps over 150 patches
    # against the eq. 14 factor times the counts integrals (eqs 27, 29).  Tolerance: 4
    # standard errors of the Monte Carlo mean (K4 is set by the brightest few sources of
    # each patch and is heavy-tailed), and the eq. 14 factor times the *measured* pixel
    # cumulant within 3 % (sampling cancels; what is left is pixelisation of the kernel).
    setup = request.getfixturevalue(setup_name)
    channel, sky = setup
    counts = sky.counts
    df = run(setup, patch, cl, "fit", flux, range(150), seed=5)
    src = df[df.component == "sources"]
    pixel = src[src["filter"] == "pixel"]
    g = flux_to_temperature_factor(channel.frequency_ghz)
    gamma = float(arcmin_to_rad(channel.gamma_arcmin))
    for (filt, scale), grp in src[src["filter"].str.startswith("mhw")].groupby(["filter", "scale_arcmin"]):
        for m in (3, 4):
            col = f"k{m}"
            factor = mhw_cumulant_factor(m, mhw_order(filt), float(arcmin_to_rad(scale)), patch.pixel_rad, gamma)
            predicted = factor * source_pixel_cumulant(m, counts, flux, g, patch.pixel_area_sr)
            assert abs(grp[col].mean() - predicted) < 4 * sem(grp[col]), (filt, scale, m, grp[col].mean() / predicted)
            assert grp[col].mean() == pytest.approx(factor * pixel[col].mean(), rel=0.03), (filt, scale, m)


def _small_pool(patch, frequency_ghz):
    from psng.sky.foregrounds import ForegroundComponent, ForegroundPool, high_latitude_regions, region_maps

    dust = ForegroundComponent.from_config(
        "dust",
        dict(frequency_ghz=100.0, alpha=2.9, latitude_exponent=1.0,
             amplitude={"units": "K_CMB", "f_sky": 0.66, "d_ell_uk2": 7.0, "ell_pivot": 200},
             sed={"kind": "modified_blackbody", "beta": 1.9, "t_dust_k": 18.0}, contrast=0.5),
    )  # fmt: skip
    regions = high_latitude_regions(30.0, 30.0)
    maps = region_maps([dust], regions, frequency_ghz, patch, seed=2, realisations=1, box_factor=1)
    return ForegroundPool(maps, np.array([r.weight for r in regions]))


def test_foregrounds_enter_the_total_and_leave_the_rest_unchanged(setup100, patch, cl):
    """With a foreground pool the observed total is CMB + foregrounds + sources (beam) + noise
    exactly (the maps of example_maps add up to rounding), the CMB, noise and source rows
    are those of the run without foregrounds bit for bit (their streams do not change), and
    the gaussian (CMB + noise) set refuses foregrounds."""
    channel, sky = setup100
    pool = _small_pool(patch, channel.frequency_ghz)
    maps = example_maps(SimJob("power", "500mJy", "high", range(3, 4)), channel, patch, replace(sky, foregrounds=pool), seed=4)
    summed = maps["cmb"] + maps["noise"] + maps["foregrounds"] + maps["sources"]
    # to rounding: each map is an inverse FFT in psng.simulation.simulate.MAP_DTYPE, whose rounding error
    # is a few units of that precision times the map's largest value (float32: 1.2e-7 each)
    ulp = np.finfo(maps["total"].dtype).eps * np.abs(maps["total"]).max()
    np.testing.assert_allclose(maps["total"], summed, rtol=0, atol=16 * ulp)
    with_fg = simulate(setup100, patch, "power", "500mJy", range(3), zone="low", seed=4, foregrounds=pool)
    without = simulate(setup100, patch, "power", "500mJy", range(3), zone="low", seed=4)
    assert "foregrounds" in set(with_fg.component) and "foregrounds" not in set(without.component)
    for comp in ("cmb", "noise", "sources"):
        a = with_fg[with_fg.component == comp].reset_index(drop=True)
        b = without[without.component == comp].reset_index(drop=True)
        pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert not np.allclose(with_fg[with_fg.component == "total"].k2, without[without.component == "total"].k2, rtol=1e-6, atol=0)
    with pytest.raises(ValueError, match="gaussian set"):
        simulate(setup100, patch, "gaussian", "gaussian", range(3), zone="low", seed=4, foregrounds=pool)


def test_daubechies_rows(setup70, patch, cl):
    """The DWT rows: 3 bands per level, db2 (4 taps) 6 levels and db4 (8 taps) 5 on a 256-pixel
    map (PyWavelets' dwt_max_level); only in the gaussian and power sets.  The finest diagonal
    band is checked against pywt.wavedec2 of the observed total map recomputed from example_maps
    (same stream; statistics to rounding)."""
    import pywt

    from psng.filters.statistics import cumulants

    channel, sky = setup70
    common = dict(case="500mJy", patches=range(2), zone="high", seed=9, daubechies=["db2", "db4"])
    df = simulate(setup70, patch, "power", **common)
    dwt = df[df["filter"].isin(["db2", "db4"])]
    assert dwt.groupby("filter").dwt_level.max().to_dict() == {"db2": 6, "db4": 5}
    assert len(dwt) == 2 * 3 * (6 + 5) and set(dwt.dwt_band) == {"h", "v", "d"}
    assert df.loc[~df["filter"].isin(["db2", "db4"]), "dwt_level"].isna().all()
    fit = simulate(setup70, patch, "fit", **common)
    assert not fit["filter"].isin(["db2", "db4"]).any()
    maps = example_maps(SimJob("power", "500mJy", "high", range(1, 2)), channel, patch, sky, seed=9)
    c_d1 = pywt.wavedec2(maps["total"], "db4", mode="periodization", level=5)[-1][2]
    expected = cumulants(c_d1)
    row = dwt[(dwt.patch == 1) & (dwt["filter"] == "db4") & (dwt.dwt_level == 1) & (dwt.dwt_band == "d")]
    np.testing.assert_allclose(row[["k2", "k3", "k4", "skewness", "kurtosis"]].to_numpy()[0], expected, rtol=1e-9)


def test_patches_draw_foreground_regions_by_weight(setup70, patch, cl):
    """Each patch takes one region map with probability equal to its weight (the paper's "according
    to its representativeness"): over 400 patches the foreground pixel rows are exactly the
    region maps' variances, and the frequency of each region is within 4 binomial sigma of its
    weight."""
    from psng.filters.statistics import cumulants
    from psng.sky.foregrounds import ForegroundPool

    rng = np.random.default_rng(5)
    maps = rng.standard_normal((3, patch.npix, patch.npix)) * np.array([1.0, 2.0, 3.0])[:, None, None] * 1e-6
    pool = ForegroundPool(maps, np.array([0.6, 0.3, 0.1]))
    df = simulate(setup70, patch, "power", "nosources", range(400), seed=6, counts=None, foregrounds=pool)
    k2 = df[(df.component == "foregrounds") & (df["filter"] == "pixel")].k2.to_numpy()
    region_k2 = cumulants(maps)[:, 0]
    drawn = np.array([np.argmin(np.abs(region_k2 - v)) for v in k2])
    np.testing.assert_allclose(k2, region_k2[drawn], rtol=1e-12)
    for i, w in enumerate(pool.weights):
        assert abs(np.mean(drawn == i) - w) < 4 * np.sqrt(w * (1 - w) / drawn.size)


@pytest.mark.parametrize("sim_set, flux", [("gaussian", None), ("fit", 1.0)])
def test_float32_maps_keep_the_statistics_to_far_below_the_monte_carlo_scatter(setup70, patch, monkeypatch, sim_set, flux):
    """The maps and their transforms are float32 (psng.simulation.simulate.MAP_DTYPE; float64 an option)
    while the draws, the pixel-level sums and the moments stay float64.  On the same 30 patches
    (gaussian set: every row, pixel, beam, MHW1-3 at the fit scales, the Daubechies bands; fit
    set at 1 Jy, the brightest sources and so the largest dynamic range: every component and
    the sources at the fit scales) k2, k3, k4, skewness and kurtosis differ from a float64 run
    by less than 1e-3 of their scatter over the patches (measured: 2.7e-5 at most in the
    gaussian set, 1.2e-5 in the fit set): float32 rounding (1.2e-7 relative per value) cannot move a Monte Carlo mean by
    a visible fraction of its error.  The same measure between two independent sets of
    patches is of order 1, so it sees a real difference."""
    import psng.simulation.simulate

    case = "gaussian" if flux is None else case_label(flux)
    daubechies = ["db2", "db4"] if sim_set == "gaussian" else []

    def run(dtype, seed=13):
        monkeypatch.setattr(psng.simulation.simulate, "MAP_DTYPE", dtype)
        return simulate(setup70, patch, sim_set, case, range(30), seed=seed, daubechies=daubechies)

    def largest_difference_in_scatter(a, b):
        key = ["component", "filter", "scale_arcmin", "dwt_level", "dwt_band"]
        out = 0.0
        for stat in ("k2", "k3", "k4", "skewness", "kurtosis"):
            scatter = a.groupby(key, dropna=False)[stat].transform("std")
            out = max(out, float(((b[stat] - a[stat]).abs() / scatter).max()))
        return out

    f64, f32 = run(np.float64), run(np.float32)
    assert len(f64) == len(f32) and (f64[["filter", "patch"]] == f32[["filter", "patch"]]).all().all()
    assert largest_difference_in_scatter(f64, f32) < 1e-3
    assert largest_difference_in_scatter(f64, run(np.float64, seed=14)) > 0.5


def _long_double_moments(x):
    """mu2, mu3, mu4 of x by the two-pass sum in long double: the reference of test_statistics."""
    y = np.asarray(x, dtype=np.longdouble).ravel()
    d = y - y.mean()
    return np.array([(d**2).mean(), (d**3).mean(), (d**4).mean()], dtype=np.float64)


@pytest.mark.parametrize("border", [0, 7])
def test_total_pixel_moments_from_the_background_and_the_sparse_sources(border):
    """total_pixel_moments (the total "pixel" row): mu2..4 of b + s from b's mean and central
    moments and b, s at the sources' pixels alone, against the two-pass long-double sum of the
    dense map.  b is a CMB-like field (rms 1e-4 about a mean of 3e-5), s 1500 sources of up to
    2e-3 (a 1 Jy source at 70 GHz in a 3' pixel) on distinct pixels, some cut (s = 0), some
    in the border.  Tolerance 1e-11 of sigma^p, that of the moments kernel's tests: the
    formula is exact, so only float64 rounding is left; dropping the mean shift d (the binomial
    terms) is shown to fail it.  Without sources the background's moments come back unchanged."""
    from psng.filters.statistics import crop_border, moments
    from psng.simulation.simulate import total_pixel_moments

    rng = np.random.default_rng(3)
    npix = 128
    b = 3e-5 + 1e-4 * rng.standard_normal((npix, npix))
    pixels = np.sort(rng.choice(npix * npix, 1500, replace=False))
    s_values = 2e-3 * rng.random(pixels.size) ** 3
    s_values[::7] = 0.0  # pixels whose sources are all above the flux limit
    total = b.copy().reshape(-1)
    total[pixels] += s_values
    total = total.reshape(npix, npix)
    r, c = np.divmod(pixels, npix)
    inside = (r >= border) & (r < npix - border) & (c >= border) & (c < npix - border)
    n = crop_border(b, border).size
    summary = np.concatenate([[crop_border(b, border).mean()], moments(b, border)])
    got = total_pixel_moments(summary, b.reshape(-1)[pixels], s_values, inside, n)
    expected = _long_double_moments(crop_border(total, border))
    sigma = np.sqrt(expected[0])
    tolerance = 1e-11 * sigma ** np.array([2, 3, 4])
    assert np.all(np.abs(got - expected) < tolerance), (got - expected) / tolerance
    assert got[2] > 10 * moments(b, border)[2]  # the sources dominate mu4: the corrections are tested
    # a deliberately wrong version, the same sums without the mean shift d (about the
    # background's mean instead of the total's), fails the same tolerance
    s, y = s_values[inside], b.reshape(-1)[pixels][inside] - summary[0]
    wrong = (
        summary[1:]
        + np.array([s @ (2 * y + s), s @ (3 * y * y + 3 * y * s + s * s), s @ (4 * y**3 + 6 * y * y * s + 4 * y * s * s + s**3)]) / n
    )
    off = np.abs(wrong - expected)  # finite and outside the tolerance somewhere (a NaN must not pass as "wrong")
    assert np.all(np.isfinite(off)) and np.any(off >= tolerance), off / tolerance
    none = total_pixel_moments(summary, np.empty(0), np.empty(0), np.empty(0, dtype=bool), n)
    assert (none == summary[1:]).all()


@pytest.mark.parametrize(
    "sim_set, case, border, foregrounds", [("power", "500mJy", 0, True), ("fit", "1000mJy", 5, True), ("power", "500mJy", 0, False)]
)
def test_a_case_from_the_background_files_is_the_case_drawn_whole(setup100, patch, tmp_path, sim_set, case, border, foregrounds):
    """A flux limit's job that reads its patches' CMB, noise and foregrounds from the files of
    simulate_background (rule simulate_background; config share_background) gives the rows of
    the job that draws them itself, bit for bit: the same streams, the same arithmetic in the
    same order (power set: with foregrounds and Daubechies rows, and without foregrounds; fit
    set: with a border)."""
    from psng.simulation.background import BackgroundFiles
    from psng.simulation.simulate import simulate_background

    channel, sky = setup100
    sky = replace(sky, foregrounds=_small_pool(patch, channel.frequency_ghz) if foregrounds else None)
    patches = range(2, 5)
    spectra, rows = tmp_path / "bg.spectra.npy", tmp_path / "bg.rows.npz"
    simulate_background(SimJob(sim_set, None, "low", patches), channel, patch, sky, 8, spectra, rows, border=border)
    kw = dict(daubechies=["db4"], border=border)
    job = SimJob(sim_set, case, "low", patches, 2 if sim_set == "fit" else None)
    drawn = simulate_chunk(job, channel, patch, sky, 8, **kw).to_pandas()
    read = simulate_chunk(job, channel, patch, sky, 8, background=BackgroundFiles(spectra, rows), **kw).to_pandas()
    pd.testing.assert_frame_equal(drawn, read, check_exact=True)
    assert {"total", "cmb", "noise", "sources"} | ({"foregrounds"} if foregrounds else set()) == set(read.component)
    # standard NumPy files: the spectra one array (patches, *spectrum shape), the rest a .npz
    stored = np.load(spectra, mmap_mode="r")
    assert stored.shape == (len(patches), *patch.spectrum_shape) and stored.dtype == np.complex64
    with np.load(rows) as data:
        assert {"meta", "summary", "rows", "region", "at_sources", "offsets"} <= set(data.files)
    # the files are of the background, not of a case: another seed's job is refused, naming both
    with pytest.raises(ValueError, match=r"seed is 8, this job needs 9 .*: rm .*bg.spectra.npy .*bg.rows.npz and rerun"):
        simulate_chunk(job, channel, patch, sky, 9, background=BackgroundFiles(spectra, rows), **kw)
    other = SimJob(sim_set, case, "low", range(2, 4), job.half_sky_size)
    with pytest.raises(ValueError, match="patches is"):
        simulate_chunk(other, channel, patch, sky, 8, background=BackgroundFiles(spectra, rows), **kw)
    # the files hold the sources as drawn from the set's counts model: a job of another model is refused
    steeper = replace(sky.counts, dnds_nodes=sky.counts.dnds_nodes * 1.01)
    with pytest.raises(ValueError, match=r"counts is '.*', this job needs '.*' .*: rm "):
        simulate_chunk(job, channel, patch, replace(sky, counts=steeper), 8, background=BackgroundFiles(spectra, rows), **kw)
    with open(spectra, "r+b") as f:  # a truncated spectra file (a full disk)
        f.truncate(spectra.stat().st_size - 100)
    with pytest.raises(ValueError, match=r"bg.spectra.npy: truncated .*: rm .*bg.spectra.npy .*bg.rows.npz and rerun"):
        BackgroundFiles(spectra, rows)
    with pytest.raises(ValueError, match="gaussian set has one case"):
        simulate_background(SimJob("gaussian", None, "low", patches), channel, patch, sky, 8, spectra, rows)


def test_a_simulation_job_as_the_workflow_runs_it(setup100, patch, tmp_path, capsys):
    """chunk_job and background_job, the two jobs' calls (rules simulate_chunk, simulate_background):
    the rows of simulate_chunk, with the background read from the job's list of files or, where
    it is empty, drawn; a line of wall time per patch each; job_record, the file's provenance."""
    from psng.simulation.jobs import background_job, chunk_job, job_record

    channel, sky = setup100
    files = [tmp_path / "bg.spectra.npy", tmp_path / "bg.rows.npz"]
    background_job(SimJob("power", None, "high", range(2)), channel, patch, sky, 3, *files)
    assert re.fullmatch(r"2 patches in \d+\.\d\d s \(\d+\.\d\d ms per patch\)\n", capsys.readouterr().out)
    job = SimJob("power", "500mJy", "high", range(2))
    read = chunk_job(job, channel, patch, sky, 3, background_files=files)
    assert "background read" in capsys.readouterr().out
    drawn = chunk_job(job, channel, patch, sky, 3, background_files=[])
    assert "2 patches, " in capsys.readouterr().out
    assert read.equals(drawn)
    params = {"seed": 3, "patch": {"npix": patch.npix}}
    record = job_record(params, sky, sim_set="power", case="500mJy")
    assert record["seed"] == 3 and record["case"] == "500mJy" and set(record["scales"]) == {"mhw1", "mhw2", "mhw3"}
    assert "scales" not in job_record(params, channel="100GHz")
