"""The analysis of a user's HEALPix map on the sphere (psng.sphere.maps, null, tables, map_jobs; config ``maps``).

The known answers go through the whole chain at nside 1024 (the resolution of the Planck
70 GHz maps): maps made with the project (CMB, pixel-averaged point sources of an exact power
law, noise), analysed by the functions the rules call (psng.sphere.map_jobs), their K3, K4, alpha
and A against the power law's.  That run is psng.sphere.known_answer's (benchmarks/sphere_map_known_answer.py
runs it at full size; here it runs small).  The other tests use nside 64-512.
"""

from __future__ import annotations

import copy
import json

import healpy as hp
import numpy as np
import pandas as pd
import pytest

from psng.analysis.verify import within
from psng.config.schema import DEFAULT_CONFIG, ConfigError, check, load, validate
from psng.labels import COMBINED, MHW_FILTERS, TEST_STATISTICS
from psng.sky.counts import power_law, to_json_dict
from psng.sphere.filters import analysis, map_window, synthesis
from psng.sphere.fitsio import read_map, write_map
from psng.sphere.healpix import gaussian_alm, lmax_of, pixel_side_arcmin
from psng.sphere.map_jobs import _removed_dipole_line
from psng.sphere.maps import CASE_MAP, MAP_SCHEMA, MAP_SET, NULL_SET, MapAnalysis, MapEntry, map_regions, statistics_rows
from psng.sphere.montecarlo import filter_columns
from psng.sphere.null import observed_cl, read_null, simulate_null
from psng.sphere.regions import region_statistics
from psng.sphere.windows import pixel_window

RMS_3ARCMIN = 3.51e-5  # the 70 GHz high-zone rms per 3' pixel (Delta T / T)


def block_for(path, rms=None, **kw):
    """A ``maps.<name>`` block as the schema leaves it (defaults filled in)."""
    block = dict(
        path=str(path),
        units="K_CMB",
        channel="70GHz",
        flux_limit_jy=1.0,
        mask=None,
        rms=rms,
        b_min_deg=30.0,
        region_nside=4,
        sampling="pixel_averaged",
        iterations=3,
        fit_offsets_arcmin=[-1.0, 0.0, 1.0],
        null_realisations=10,
        realisations_per_job=5,
    )
    block.update(kw)
    return block


def entry_for(path, rms=None, **kw):
    return MapEntry.from_config("test", block_for(path, rms, **kw))


# -- the pixel window -------------------------------------------------------------------------


@pytest.mark.slow
def test_pixel_window_is_that_of_pixel_averaged_skies():
    # healpy.pixwin needs the network.  Known answer: a white sky (C_l = 1) drawn at 8 nside and
    # averaged into the pixels of nside (ud_grade) has, against the same sky sampled at the pixel
    # centres, the cross-spectrum ratio w_l (times the 8 x 8 sub-pixels' own window w_l(8 nside),
    # which the average misses: a < 2e-3 correction, taken from the same function).  Compared
    # in bins of 16 multipoles up to 1.5 nside (above it map2alm's quadrature at nside 64 is
    # itself off by ~1e-3); tolerance 4 errors of the mean of 8 skies.
    nside, lmax, fine = 64, 96, 512
    w, w_sub = pixel_window(nside)[: lmax + 1], pixel_window(fine, lmax=lmax)
    rng = np.random.default_rng(1)
    ratios = []
    for _ in range(8):
        alm = gaussian_alm(rng, np.ones(lmax + 1), lmax)
        averaged = hp.map2alm(hp.ud_grade(hp.alm2map(alm, fine, lmax=lmax), nside), lmax=lmax, iter=3)
        sampled = hp.map2alm(hp.alm2map(alm, nside, lmax=lmax), lmax=lmax, iter=3)
        ratios.append(hp.alm2cl(averaged, sampled) / hp.alm2cl(sampled, sampled) * w_sub)
    ratios = np.array(ratios)
    edges = np.arange(8, lmax + 2, 16)

    def deviations(window):
        out = []
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            band = ratios[:, lo:hi].mean(axis=1)
            out.append((band.mean() - window[lo:hi].mean()) / (band.std(ddof=1) / np.sqrt(band.size)))
        return np.array(out)

    assert np.all(np.abs(deviations(w)) < 4.0), deviations(w)
    assert w[0] == pytest.approx(1.0) and np.all(np.diff(w) < 0)
    # a deliberately wrong window (that of nside 128) is hundreds of errors away
    assert np.abs(deviations(pixel_window(2 * nside)[: lmax + 1])).max() > 50


# -- the kept sky, its regions, the filtering ---------------------------------------------------


def test_regions_of_a_masked_map_are_the_superpixels_wholly_kept():
    """A region is a superpixel of region_nside whose every pixel is kept (|b| >= b_min AND the
    mask): a hole of a few pixels removes exactly the regions it touches, their other pixels
    stay in the kept sky (region by region, then the rest: the Regions' order), and nothing
    masked is kept.  Without a mask the regions are Regions.build's (80 at b_min = 30 deg)."""
    nside = 64
    full = map_regions(nside, 30.0, 4)
    assert full.n_regions == 80
    keep = np.ones(12 * nside**2, dtype=bool)
    hole = hp.query_disc(nside, hp.ang2vec(40.0, 60.0, lonlat=True), np.radians(2.0))
    keep[hole] = False
    regions = map_regions(nside, 30.0, 4, keep)
    touched = np.unique(hp.ring2nest(nside, hole) >> (2 * int(np.log2(nside // 4))))
    assert set(regions.superpixels) == set(full.superpixels) - set(touched) and regions.n_regions == 80 - len(touched) >= 78
    assert regions.n_kept == full.n_kept - np.count_nonzero(~keep[full.order])
    assert keep[regions.order].all() and np.unique(regions.order).size == regions.n_kept
    side2 = regions.region_pixels
    parents = hp.ring2nest(nside, regions.order[: regions.n_regions * side2]) >> (2 * int(np.log2(nside // 4)))
    assert np.array_equal(parents.reshape(-1, side2)[:, 0], regions.superpixels)
    with pytest.raises(ValueError, match="pixels"):
        map_regions(nside, 30.0, 4, keep[:-1])


def _cl(lmax):
    ell = np.arange(lmax + 1)
    cl = np.zeros(lmax + 1)
    cl[2:] = 1e-9 / (ell[2:] * (ell[2:] + 1.0))
    return cl


def test_the_filtered_map_is_the_harmonic_filter_of_the_filled_map_on_kept_pixels_only():
    """MapAnalysis: the monopole and dipole fitted over the kept pixels removed, the masked pixels
    take the kept pixels' mean, then analysis, f_l, synthesis on the kept rings: equal (1e-12 of
    the rms) to the full-sky synthesis of a_lm f_l of the filled map at the kept pixels; changing
    the masked pixels' values (to 1e3 or NaN) changes no statistic (bit for bit), changing one
    kept pixel does."""
    nside, fwhm = 64, 90.0
    lmax = lmax_of(nside)
    window = map_window(fwhm, lmax)
    keep = np.ones(12 * nside**2, dtype=bool)
    keep[hp.query_disc(nside, hp.ang2vec(100.0, -50.0, lonlat=True), np.radians(5.0))] = False
    regions = map_regions(nside, 30.0, 4, keep)
    setup = MapAnalysis(regions, filter_columns({"mhw1": 60.0, "mhw2": 80.0, "mhw3": 100.0}, [0.0], window), iterations=2)
    rng = np.random.default_rng(2)
    sky = synthesis(hp.almxfl(gaussian_alm(rng, _cl(lmax), lmax), window), nside, lmax) + 1e-5 * rng.standard_normal(12 * nside**2)
    filled = setup.filled(sky)
    kept = np.flatnonzero(setup.keep)
    basis = np.vstack([np.ones(kept.size), *hp.pix2vec(nside, kept)]).T
    fit = np.linalg.lstsq(basis, sky[kept], rcond=None)[0]  # the l <= 1 least squares, by LAPACK
    assert np.allclose(setup.monopole_dipole(sky), fit, rtol=1e-10, atol=0)
    assert np.max(np.abs(filled[kept] - (sky[kept] - basis @ fit))) < 1e-12 * sky.std()
    assert np.all(filled[~setup.keep] == filled[setup.keep].mean()) and abs(filled[setup.keep].mean()) < 1e-12 * sky.std()
    alm = analysis(filled, lmax, 2)
    for column in setup.columns:
        direct = synthesis(hp.almxfl(alm, column.kernel.filter_l), nside, lmax)[regions.order]
        got = setup.filtered(setup.alm(sky), column)
        assert np.max(np.abs(got - direct)) < 1e-12 * direct.std()
    stats = setup.statistics(sky)
    assert stats.shape == (3, regions.n_regions + 1, 5)
    garbage = sky.copy()
    garbage[~setup.keep] = 1e3
    garbage[np.flatnonzero(~setup.keep)[:5]] = np.nan
    assert np.array_equal(setup.statistics(garbage), stats)
    changed = sky.copy()
    changed[regions.order[0]] += 1e-4
    moved = setup.statistics(changed)
    assert np.all(np.isfinite(moved)) and not np.allclose(moved, stats, rtol=1e-6, atol=0)  # (a NaN must not pass as "changed")


def test_a_kept_monopole_and_dipole_change_no_statistic():
    """A map that keeps the CMB monopole (1 in Delta T / T: T_CMB itself) and the solar dipole (3.36 mK toward
    (l, b) = (264, 48) deg) gives the statistics of the map without them: k2 to 1e-9 relative and
    the skewness and kurtosis to 1e-8 (the l <= 1 fit is linear, so it removes them exactly; what
    is left is the rounding of an offset of 1 on a map of 1e-5, 1e-11 of each pixel).
    Deliberately wrong: filling the mask without removing them (the old fill) steps the map by up
    to the dipole at the mask's edge, which the null has not, and the whole kept sky's kurtosis
    of every filter goes far from 3."""
    nside, fwhm = 64, 90.0
    lmax = lmax_of(nside)
    window = map_window(fwhm, lmax)
    setup = MapAnalysis(map_regions(nside, 30.0, 4), filter_columns({"mhw1": 60.0, "mhw2": 80.0, "mhw3": 100.0}, [0.0], window), 0)
    rng = np.random.default_rng(5)
    sky = synthesis(hp.almxfl(gaussian_alm(rng, _cl(lmax), lmax), window), nside, lmax) + 1e-5 * rng.standard_normal(12 * nside**2)
    pixels = np.arange(12 * nside**2)
    dipole = 3.36e-3 / 2.7255 * (hp.ang2vec(264.0, 48.0, lonlat=True) @ np.array(hp.pix2vec(nside, pixels)))
    with_dipole = sky + 1.0 + dipole
    clean = setup.statistics(sky)
    got = setup.statistics(with_dipole)
    np.testing.assert_allclose(got[..., 0], clean[..., 0], rtol=1e-9, atol=0)
    assert np.max(np.abs(got[..., 3:] - clean[..., 3:])) < 1e-8  # k3, k4 in units of k2 (a k3 near 0 has no scale of its own)
    assert np.all(np.abs(clean[:, -1, 4] - 3.0) < 0.5)

    line = _removed_dipole_line("demo", setup.monopole_dipole(with_dipole) - setup.monopole_dipole(sky))
    assert "monopole 2.725e+06 uK_CMB and dipole 3359 uK_CMB toward (l, b) = (264.0, 48.0) deg" in line, line  # T_CMB 2.725 K

    old_fill = with_dipole.copy()
    old_fill[~setup.keep] = with_dipole[setup.keep].mean()
    alm = analysis(old_fill, lmax, 0)
    wrong = np.stack([region_statistics(setup.filtered(alm, c), setup.regions) for c in setup.columns])
    assert np.all(np.isfinite(wrong[:, -1, 4])) and np.all(np.abs(wrong[:, -1, 4] - clean[:, -1, 4]) > 1.0)


def test_nested_and_delta_t_over_t_maps_give_the_same_statistics(tmp_path):
    """The ordering in the header and the units are read, not assumed: a NESTED file and a
    Delta T / T file of one map give its statistics to 1e-9; the NESTED pixels read as RING
    (a deliberately wrong read) scramble them."""
    nside, fwhm = 512, 14.0
    lmax = lmax_of(nside)
    window = map_window(fwhm, lmax, pixel_window(nside, n_sample=1024))
    rng = np.random.default_rng(4)
    sky = synthesis(gaussian_alm(rng, observed_cl(_cl(lmax), window), lmax), nside, lmax) + 3e-5 * rng.standard_normal(12 * nside**2)
    setup = MapAnalysis(map_regions(nside, 30.0, 4), filter_columns({"mhw1": 6.0, "mhw2": 8.7, "mhw3": 10.6}, [0.0], window), 0)
    ring = setup.statistics(read_map(write_map(tmp_path / "ring.fits", sky), "K_CMB"))
    nested = write_map(tmp_path / "nested.fits", sky, nest=True)
    dtt = write_map(tmp_path / "dtt.fits", sky, units="dT_T")
    for path, units in ((nested, "K_CMB"), (dtt, "dT_T")):
        np.testing.assert_allclose(setup.statistics(read_map(path, units)), ring, rtol=1e-9, atol=0)
    scrambled = write_map(tmp_path / "scrambled.fits", hp.reorder(sky, r2n=True))
    wrong = setup.statistics(read_map(scrambled, "K_CMB"))[:, :, 0]
    assert np.all(np.isfinite(wrong)) and not np.allclose(wrong, ring[:, :, 0], rtol=0.1, atol=0)


# -- the null and its training skies ------------------------------------------------------------


def test_the_null_is_reproducible_and_its_training_skies_are_its_skies_plus_sources():
    """simulate_null: the same seed and realisations give bit-identical rows whatever the chunk
    (realisation 2 alone equals realisation 2 of 0-2); a realisation's training rows are the
    statistics of its Gaussian sky (healpy.null_sky of its cmb and noise streams) plus the
    sources of source_sky (its sources stream, a_lm x W_l at the pixel centres), bit for bit;
    their count is near the counts model's mean number below the flux limit (within 5 Poisson
    sigma); the rows are MAP_SCHEMA's."""
    from psng.seeds import stream
    from psng.sphere.healpix import null_sky
    from psng.sphere.null import source_sky

    nside, fwhm = 64, 90.0
    lmax = lmax_of(nside)
    window = map_window(fwhm, lmax)
    setup = MapAnalysis(map_regions(nside, 30.0, 4), filter_columns({"mhw1": 60.0, "mhw2": 80.0, "mhw3": 100.0}, [0.0], window), 0)
    entry = entry_for("x.fits", channel="100GHz", null_realisations=3, realisations_per_job=3)
    counts = power_law(2000.0, 2.3, 0.05, 10.0)
    rms = np.full(12 * nside**2, 2e-5)
    args = (entry, setup, observed_cl(_cl(lmax), window), rms, 7)
    table = simulate_null(*args, range(3), counts=counts, frequency_ghz=100.0)
    assert table.schema.remove_metadata() == MAP_SCHEMA
    again = simulate_null(*args, [2], counts=counts, frequency_ghz=100.0).to_pandas()
    rows = table.to_pandas()
    np.testing.assert_array_equal(rows[rows["sky"] == 2][["k2", "k3", "k4"]].to_numpy(), again[["k2", "k3", "k4"]].to_numpy())
    key = dict(seed=7, purpose=NULL_SET, channel="100GHz", zone="test", patch=1)
    sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), observed_cl(_cl(lmax), window), nside, rms)
    sources, flux, _ = source_sky(stream(component="sources", **key), counts, 1.0, 100.0, nside, window_l=window)
    training = rows[(rows["sky"] == 1) & (rows["case"] == "1000mJy")]
    np.testing.assert_array_equal(training[["k2", "k3", "k4"]].to_numpy(), setup.statistics(sky + sources)[:, :, :3].reshape(-1, 3))
    assert (training["n_sources"] == flux.size).all() and flux.max() < 1.0
    expected = counts.expected_number(4 * np.pi, 1.0)
    assert abs(flux.size - expected) < 5 * np.sqrt(expected)
    assert set(rows["sim_set"]) == {NULL_SET} and set(rows["case"]) == {"gaussian", "1000mJy"}


def test_read_null_refuses_files_that_are_not_the_maps_chunks(tmp_path):
    """A null file that holds other realisations than a chunk, or another map's, is refused
    naming the file; a missing realisation is named."""
    import pyarrow as pa

    from psng.io import write_table

    nside = 64
    lmax = lmax_of(nside)
    setup = MapAnalysis(
        map_regions(nside, 30.0, 4), filter_columns({"mhw1": 60.0, "mhw2": 80.0, "mhw3": 100.0}, [0.0], map_window(90.0, lmax)), 0
    )
    stats = np.ones((3, setup.regions.n_regions + 1, 5))

    def chunk(path, skies, name="test"):
        tables = [statistics_rows(stats, setup, map_name=name, channel="70GHz", sim_set=NULL_SET, case="gaussian", sky=k) for k in skies]
        write_table(pa.concat_tables(tables), path, {}, schema=MAP_SCHEMA)
        return path

    entry = entry_for("x.fits", null_realisations=4, realisations_per_job=2)
    good = [chunk(tmp_path / "a.parquet", [0, 1]), chunk(tmp_path / "b.parquet", [2, 3])]
    assert sorted(read_null(good, entry)["sky"].unique()) == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="c.parquet: holds realisations \\[1, 2\\]"):
        read_null([good[0], chunk(tmp_path / "c.parquet", [1, 2])], entry)
    with pytest.raises(ValueError, match="d.parquet.*of map\\(s\\) \\['other'\\]"):
        read_null([good[0], chunk(tmp_path / "d.parquet", [2, 3], "other")], entry)
    with pytest.raises(ValueError, match="realisations \\[2, 3\\] missing"):
        read_null(good[:1], entry)


# -- the jobs of workflow/rules/maps.smk, file in, file out (nside 512) --------------------------


@pytest.fixture(scope="module")
def jobs_run(tmp_path_factory, cl, setup70):
    """The rules' functions on a Gaussian nside-512 map and a power-law one (A = 2000, alpha = 2.3
    below 1 Jy: far brighter than the sky's, so one map detects them), 4 null skies in 2 chunks,
    iterations 1 and the optimal scales only (so it runs in a minute)."""
    from psng.outputs.map_figure import map_figure
    from psng.sphere.map_jobs import cumulants_job, gaussianity_job, map_job, mask_job, null_job, scales_job
    from psng.sphere.synthetic import synthetic_map

    channel, _ = setup70
    where = tmp_path_factory.mktemp("jobs")
    nside = 512
    window_file = where / "window.txt"
    np.savetxt(window_file, pixel_window(nside, n_sample=2048))
    cl_file = where / "cl.txt"
    from psng.sky.spectra import write_cl

    write_cl(cl_file, cl[: 3 * nside], "test")
    rms = RMS_3ARCMIN * 3.0 / pixel_side_arcmin(nside)
    counts = power_law(2000.0, 2.3, 1e-2, 1.0)
    (where / "counts.json").write_text(json.dumps(to_json_dict(counts)))
    beam = {"frequency_ghz": channel.frequency_ghz, "fwhm_arcmin": channel.fwhm_arcmin}
    noise = {"noise_rms": channel.noise_rms, "pixel_arcmin": 3.0, "low_zone_fraction": None}
    out = {}
    for name, law in (("gauss", None), ("sources", counts)):
        sky, _ = synthetic_map(
            cl, pixel_window(nside, n_sample=2048), channel.fwhm_arcmin, channel.frequency_ghz, nside, rms, 3, law, 1.0, sub_level=1
        )
        d = where / name
        files = dict(
            map=write_map(d / "map.fits", sky),
            rms=write_map(d / "rms.fits", np.full(sky.size, rms)),
            window=window_file,
            cl=cl_file,
            counts=d.parent / "counts.json",
        )
        entry = MapEntry.from_config(
            name,
            block_for(
                files["map"], rms=str(files["rms"]), iterations=1, fit_offsets_arcmin=[0.0], null_realisations=4, realisations_per_job=2
            ),
        )
        mask_job(entry, files["map"], None, d / "keep.npy")
        scales_job(entry, files, beam, noise, d / "scales.json")
        files |= dict(keep=d / "keep.npy", scales=d / "scales.json")
        map_job(entry, files, beam, {"seed": 5}, d / "regions.parquet")
        nulls = [d / f"null{c}.parquet" for c in range(2)]
        for c, path in enumerate(nulls):
            null_job(entry, files, beam, noise, {"seed": 5}, entry.null_chunks[c], path)
        gaussianity_job(entry, d / "regions.parquet", nulls, 0.05, d / "gaussianity.csv")
        cumulants_job(entry, files | {"rows": d / "regions.parquet"}, nulls, beam, 3.0, d / "cumulants.csv")
        map_figure(name, d / "regions.parquet", d / "gaussianity.csv", d / "regions.png")
        out[name] = d
    return out


@pytest.mark.slow
def test_the_maps_jobs_write_what_their_rules_say(jobs_run):
    """mask_job, scales_job, map_job, null_job, gaussianity_job, cumulants_job and map_figure (the
    rules' work) write: the kept pixels (half the sky at b_min = 30 deg), the scales (R / gamma
    of MHW1-3 increasing, as eqs 6-7 give), the map's rows (sim_set map, 80 regions + the kept
    sky per column), the null's (both cases), the tests (MHW1-3 x 2 statistics + the combined
    row, 80 regions each, 4 x 80 null regions) and the fit (k3, k4, alpha, a); the Gaussian map is
    not detected by the combined row and the bright power law is, with K3 > 5 GLS errors."""
    for name, d in jobs_run.items():
        keep = np.load(d / "keep.npy")
        assert abs(keep.mean() - 0.5) < 1e-3
        scales = json.loads((d / "scales.json").read_text())
        assert scales["mhw1"]["r_over_gamma"] < scales["mhw2"]["r_over_gamma"] < scales["mhw3"]["r_over_gamma"]
        rows = pd.read_parquet(d / "regions.parquet")
        assert set(rows["sim_set"]) == {MAP_SET} and set(rows["case"]) == {CASE_MAP} and len(rows) == 3 * 81
        tests = pd.read_csv(d / "gaussianity.csv")
        assert list(tests["filter"]) == [f for f in MHW_FILTERS for _ in TEST_STATISTICS] + [COMBINED]
        assert (tests["n_regions"] == 80).all() and (tests["n_null"].iloc[:6] == 320).all() and tests["n_null"].iloc[6] == 160
        fit = pd.read_csv(d / "cumulants.csv").set_index("quantity")
        assert list(fit.index) == ["k3", "k4", "alpha", "a"] and (fit["null_skies"] == 4).all() and (fit["model_skies"].iloc[:2] == 4).all()
        assert (d / "regions.png").stat().st_size > 10_000
        detected = bool(tests.set_index("filter").loc[COMBINED, "detected"])
        if name == "gauss":
            assert not detected, tests
        else:
            assert detected and fit.loc["k3", "estimate"] > 5 * fit.loc["k3", "gls_error"], fit


def test_an_entry_of_the_keys_a_job_reads_holds_those_alone():
    """MapEntry.from_config of the slice of ``maps.<name>`` that a map rule passes (its params,
    workflow/rules/maps.smk): the slice's values, and reading another key, or a property that
    needs one, raises AttributeError naming the map and the key; a job cannot use a key whose
    change would not rerun it."""
    block = block_for("x.fits")
    entry = MapEntry.from_config("test", {k: block[k] for k in ("b_min_deg", "region_nside")})
    assert (entry.name, entry.b_min_deg, entry.region_nside) == ("test", 30.0, 4)
    for key in ("sampling", "pixel_averaged", "null_chunks"):
        with pytest.raises(AttributeError, match=f"map 'test': no '{key}'"):
            getattr(entry, key)
    assert entry_for("x.fits").pixel_averaged and len(entry_for("x.fits").null_chunks) == 2


def test_a_maps_jobs_refuse_a_mask_without_regions_and_read_the_noise_as_their_rules_say(tmp_path, patch):
    """MapEntry.null_chunks are psng.config.plan.chunks of the realisations; mask_job (rule
    map_mask) refuses a mask that leaves fewer than two regions, naming the key; null_rms reads
    the entry's rms map with its unobserved pixels at 0, or gives the channel's zones
    (zone_rms_map); map_provenance is the job's params with the map, its nside and the
    realisations."""
    from psng.config.plan import chunks
    from psng.sphere.healpix import zone_rms_map
    from psng.sphere.map_jobs import map_provenance, mask_job
    from psng.sphere.null import null_rms

    null_chunks = entry_for("x.fits", null_realisations=7, realisations_per_job=3).null_chunks
    assert null_chunks == chunks(7, 3) == [range(3), range(3, 6), range(6, 7)]
    nside = 64
    npix = hp.nside2npix(nside)
    sky = write_map(tmp_path / "sky.fits", np.zeros(npix))
    mask = np.zeros(npix)
    mask[hp.query_disc(nside, hp.ang2vec(0.0, 60.0, lonlat=True), np.radians(3.0))] = 1.0
    mask_file = write_map(tmp_path / "mask.fits", mask, units="dT_T")
    with pytest.raises(ConfigError, match=r"config key 'maps\.test\.mask': only 0 superpixels of nside 4 are wholly kept"):
        mask_job(entry_for(sky, mask="mask.fits"), sky, mask_file, tmp_path / "keep.npy")
    regions = mask_job(entry_for(sky), sky, None, tmp_path / "keep.npy")
    assert regions.n_regions == 80 and np.load(tmp_path / "keep.npy").sum() == regions.n_kept
    rms = np.full(npix, 2e-5)
    rms[:10] = np.nan
    noise_rms = {"high": 3.51e-5, "low": 2.19e-5}
    rms_file = write_map(tmp_path / "rms.fits", rms, units="dT_T")
    given = null_rms(entry_for(sky, rms="rms.fits", units="dT_T"), noise_rms, nside, 3.0, rms_file=rms_file)
    assert (given[:10] == 0).all() and np.allclose(given[10:], 2e-5, rtol=1e-12, atol=0)
    hits = np.random.default_rng(1).uniform(1, 2, hp.nside2npix(16))
    np.save(tmp_path / "hits.npy", hits)
    zones = null_rms(entry_for(sky), noise_rms, nside, 3.0, hits_file=tmp_path / "hits.npy", low_zone_fraction=1 / 3)
    assert (zones == zone_rms_map(hits, 1 / 3, noise_rms, nside, patch.pixel_arcmin)).all()
    record = {"seed": 5, "map": "test", "nside": nside}
    assert map_provenance({"seed": 5}, entry_for(sky), nside, range(3, 6)) == dict(record, realisations=[3, 4, 5])
    assert map_provenance({"seed": 5}, entry_for(sky), nside) == record


# -- known answers through the whole chain at nside 1024 ----------------------------------------

#: Skies per law (and Gaussian skies: each map's null is the other Gaussian skies).
KNOWN_ANSWER_SKIES = 4
#: The tolerance in errors of the mean (rms over skies / sqrt(skies)) for so few skies: a
#: Student t of 3 degrees of freedom exceeds 3 with probability 5.8 % (a Gaussian 2: 18 %).
KNOWN_ANSWER_ERRORS = 3.0


@pytest.fixture(scope="module")
def known_answers(cl):
    """psng.sphere.known_answer's run (benchmarks/sphere_map_known_answer.py's) at nside 1024, small: 4 Gaussian skies and 4
    maps per power law (A = 20, alpha = 2.3 from 1 mJy and A = 30, alpha = 2.5 from 10 mJy, to
    1 Jy; sources pixel-averaged by psng.sphere.sources), each map's null the other Gaussian
    skies; the optimal scales only and no Jacobi iteration (the pixel-averaged source maps'
    filtered K3, K4 with 0 and 3 iterations agree to 1e-5 at nside 1024, and the null is
    processed the same way); sub-pixel level 1 (0.1 % from level 2).  About 4-5 minutes of one
    core."""
    from psng.sphere import known_answer

    config = validate(load(DEFAULT_CONFIG))
    result = known_answer.run(
        config, 1024, KNOWN_ANSWER_SKIES, cl=cl, sub_level=1, iterations=0, offsets=(0.0,), seed=25, log=lambda line: None
    )
    return known_answer, result, known_answer.summary(result, KNOWN_ANSWER_ERRORS)


@pytest.mark.slow
def test_a_power_law_map_gives_its_k3_k4_alpha_and_a(known_answers):
    """eqs 30-31 (K3, K4 of dn/dS = A S^-alpha below S_lim, per (3')^2 pixel) and eqs 32-34
    (alpha, A from them), through the map chain: for both power laws the mean over the maps of
    K3, K4, alpha and A within 3 errors of the mean (KNOWN_ANSWER_ERRORS) of the truth; and the
    design check (each map's K3, K4 less its own Gaussian sky's, against its sources' realised
    sum of S^m: the CMB, the noise and the Poisson noise cancel but for the sample cumulants'
    cross terms, so the error of the mean is 1-4 % for 4 maps) within 3 of its errors, those
    errors below 5 % (so that a 20 % design error is seen: the next test).  A NaN anywhere fails
    (within())."""
    _, _, table = known_answers
    right = table[table["input"] == "right"].set_index(["law", "quantity"])
    print(right.to_string())
    for (law, q), row in right.iterrows():
        assert within(row["mean"], row["truth"], row["error_of_mean"], KNOWN_ANSWER_ERRORS), (law, q, row.to_dict())
        if q in ("k3", "k4"):
            assert row["design_within"] and row["design_error"] < 0.05, (law, q, row.to_dict())
    assert not within(float("nan"), 1.0, 0.1, 3.0) and not within(1.0, 1.0, float("nan"), 3.0)


@pytest.mark.slow
def test_the_same_checks_fail_on_a_wrong_design_or_flux_limit(known_answers):
    """The checks of the test above, given deliberately wrong inputs, fail: the eq. 14 design
    20 % high fails the design check of K3 and K4 of both laws (1/1.2 - 1 = -17 % against errors
    below 5 %); the flux limit taken as 2 Jy for 1 Jy in eqs 32-34 fails the check of alpha
    and A of both laws (alpha of the first law 3.5 for 2.3).  NaN counts as failing (the
    estimates of a wrong input may be NaN: alpha >= 4)."""
    _, _, table = known_answers
    design = table[(table["input"] == "design_20pc") & table["quantity"].isin(["k3", "k4"])]
    assert len(design) == 4 and not design["design_within"].any(), design.to_string()
    flux = table[(table["input"] == "flux_limit_2jy") & table["quantity"].isin(["alpha", "a"])]
    assert len(flux) == 4 and not flux["within"].any(), flux.to_string()


@pytest.mark.slow
def test_the_combined_statistic_does_not_detect_gaussian_skies_and_detects_the_power_law(known_answers):
    """Table 1's combined statistic on the sphere (trained on half the null's regions against
    the first law's other maps, threshold from the other half): a Gaussian sky, against the
    other Gaussian skies as its null, is not detected in >= 90 % of skies (here all 4: the
    test's size is 5 %); the same statistic detects every map of A = 20, alpha = 2.3 (so the
    non-detection is not a statistic that detects nothing)."""
    bench, result, _ = known_answers
    comb = result["combined"]
    first = next(iter(bench.LAWS))
    assert np.mean(~comb["gaussian_detected"]) >= 0.9, comb
    assert comb[f"{first}_detected"].all(), comb


# -- bad inputs ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    from astropy.io import fits

    where = tmp_path_factory.mktemp("bad")
    (where / "text.fits").write_text("not a FITS file\n")
    fits.PrimaryHDU(np.zeros((4, 4))).writeto(where / "image.fits")
    write_map(where / "coarse.fits", np.zeros(hp.nside2npix(256)))
    # a plausible map (checked with the configuration, psng.sphere.checks.map_values): CMB-like
    # power through the 70 GHz beam (rms ~90 uK_CMB) and white noise
    lmax, rng = 3 * 512 - 1, np.random.default_rng(8)
    cmb = hp.alm2map(hp.almxfl(gaussian_alm(rng, _cl(lmax), lmax), map_window(14.0, lmax)), 512, lmax=lmax)
    write_map(where / "good.fits", cmb + 3e-5 * rng.standard_normal(cmb.size))
    write_map(where / "mask1024.fits", np.ones(hp.nside2npix(1024)))
    return where


@pytest.mark.parametrize(
    "change, key, says",
    [
        (dict(path="missing.fits"), "path", "file not found"),
        (dict(path="text.fits"), "path", "not a FITS file"),
        (dict(path="image.fits"), "path", "no HEALPix extension"),
        (dict(path="coarse.fits"), "path", "nside 256 is below 512"),
        (dict(channel="45GHz"), "channel", "not defined in 'instrument'"),
        (dict(mask="mask1024.fits"), "mask", "nside 1024, the map's is 512"),
    ],
)
def test_bad_map_inputs_stop_the_configuration_naming_the_entry_and_key(paper_config, bad_files, change, key, says):
    config = copy.deepcopy(paper_config)
    good = block_for(bad_files / "good.fits")
    config["maps"] = {"mine": dict(good, **{k: str(bad_files / v) if k in ("path", "mask") else v for k, v in change.items()})}
    with pytest.raises(ConfigError, match=rf"config key 'maps\.mine\.{key}'.*{says}"):
        check(config)
    config["maps"] = {"mine": good}
    check(config)  # the same entry with good values passes
