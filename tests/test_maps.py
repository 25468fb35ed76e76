"""The analysis of a user's HEALPix map (psng.sphere.healpix, psng.sphere.maps; config ``maps``).

The maps are made here with healpy at nside 512: CMB from the CAMB spectrum through the beam
and the pixel window, point sources of a power law injected at pixel centres before the beam,
and white noise per HEALPix pixel (psng.sphere.healpix.synthetic_sky).  Each map has 122 patches of
12.8 x 12.8 deg at |b| >= 30 deg; its null is 10 Gaussian full skies (1220 patches).
"""

from __future__ import annotations

import copy

import healpy as hp
import numpy as np
import pandas as pd
import pytest

from psng.config.schema import ConfigError, check
from psng.sphere.healpix import (
    gaussian_alm,
    keep_mask,
    pixel_side_arcmin,
    pixel_window,
    read_map,
    synthetic_sky,
    tile_pixels,
    tiling_centres,
    write_map,
)
from psng.sphere.maps import (
    MapEntry,
    effective_channel,
    fit_cumulants,
    gaussianity,
    map_rows,
    null_observed_cl,
    simulate_null,
    tile_map,
    train_combined,
)

from .conftest import simulate

NSIDE = 512
RMS_3ARCMIN = 3.51e-5  # the 70 GHz high-zone rms per 3' pixel (Delta T / T)
POWERLAW = dict(amplitude=20.0, alpha=2.3, s_lim=1.0)  # Jy^(alpha-1) sr^-1; close to the paper's Table 5
S_MIN = 1e-2  # sources below 10 mJy add under 1e-3 of K3 for alpha = 2.3


def block_for(path, rms=None, **kw):
    """A ``maps.<name>`` block as the schema leaves it (defaults filled in)."""
    block = dict(
        path=str(path),
        units="K_CMB",
        channel="70GHz",
        flux_limit_jy=POWERLAW["s_lim"],
        mask=None,
        rms=rms,
        b_min_deg=30.0,
        max_masked_fraction=0.03,
        null_realisations=10,
        realisations_per_job=5,
        border_pixels=16,
    )
    block.update(kw)
    return block


def entry_for(path, rms=None, **kw):
    return MapEntry.from_config("test", block_for(path, rms, **kw))


@pytest.fixture(scope="module")
def window():
    return pixel_window(NSIDE)


@pytest.fixture(scope="module")
def maps(tmp_path_factory, cl, window, setup70):
    """The Gaussian map (a), the power-law map (b), their uniform rms map, as FITS files."""
    channel, _ = setup70
    where = tmp_path_factory.mktemp("maps")
    gauss, _ = synthetic_sky(cl, window, channel.fwhm_arcmin, channel.frequency_ghz, NSIDE, 101, rms_per_3arcmin=RMS_3ARCMIN)
    law = (POWERLAW["amplitude"], POWERLAW["alpha"], S_MIN, POWERLAW["s_lim"])
    sources, n = synthetic_sky(
        cl, window, channel.fwhm_arcmin, channel.frequency_ghz, NSIDE, 102, rms_per_3arcmin=RMS_3ARCMIN, powerlaw=law
    )
    assert n > 10_000
    rms = np.full(hp.nside2npix(NSIDE), RMS_3ARCMIN * 3.0 / pixel_side_arcmin(NSIDE))
    return dict(
        gauss=write_map(where / "gauss.fits", gauss),
        sources=write_map(where / "sources.fits", sources),
        rms=write_map(where / "rms.fits", rms),
        sky_gauss=gauss,
        where=where,
    )


@pytest.fixture(scope="module")
def null(maps, cl, window, setup70, patch):
    """The map null: 10 Gaussian full skies through the maps' tiling (the same for both maps)."""
    channel, sky = setup70
    entry = entry_for(maps["gauss"], rms=str(maps["rms"]))
    tiling, keep = tile_map(entry, read_map(maps["gauss"]), None, patch)
    rms = read_map(maps["rms"], entry.units)
    cl_obs = null_observed_cl(cl, channel.fwhm_arcmin, window, NSIDE)
    rows = simulate_null(entry, channel, patch, sky.scales, ["db2"], tiling, keep, cl_obs, rms, 5, range(entry.null_realisations))
    return dict(rows=rows.to_pandas(), tiling=tiling, keep=keep, entry=entry)


@pytest.fixture(scope="module")
def flat(setup70, patch):
    """Small flat gaussian and fit sets of 70 GHz (the fit set at 1 Jy)."""
    return dict(
        null=simulate(setup70, patch, "gaussian", "gaussian", range(200), seed=3),
        fit=simulate(setup70, patch, "fit", "1000mJy", range(60), seed=3, half_sky_size=60),
    )


@pytest.fixture(scope="module")
def combined(flat):
    """Table 1's combined statistic of 70 GHz at 1 Jy, trained on the flat sets."""
    return train_combined(flat["null"], flat["fit"], POWERLAW["s_lim"])


def analyse(path, null, setup70, patch, units="K_CMB"):
    _, sky = setup70
    return map_rows(null["entry"], read_map(path, units), patch, sky.scales, ["db2"], null["tiling"], null["keep"]).to_pandas()


def pixel_k(m, amplitude, alpha, s_lim, frequency_ghz, pixel_area_sr):
    """K_m of the pixel map of dn/dS = A S^-alpha below s_lim (eq. 28 per 3' pixel)."""
    from psng.units import flux_to_temperature_factor

    g = flux_to_temperature_factor(frequency_ghz)
    return (g / pixel_area_sr) ** m * pixel_area_sr * amplitude * s_lim ** (m + 1 - alpha) / (m + 1 - alpha)


# -- the pixel window -------------------------------------------------------------------------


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


# -- tiling and projection --------------------------------------------------------------------


def test_tiling_covers_the_kept_sky_and_projects_where_it_says(patch):
    lon, lat = tiling_centres(30.0, patch)
    assert lon.size == 122 and np.all(np.abs(lat) >= 30.0)  # 61 per hemisphere: ~ the paper's 126-patch half sky
    nside = 256
    keep = keep_mask(nside, 30.0)
    pixels = tile_pixels(lon, lat, patch, nside)
    # the corners dip 0.2 deg below |b| = 30 (the cut at the centres of 13.7' pixels: ~1 % of the ring-1 patches)
    assert keep[pixels].reshape(lon.size, -1).mean(axis=1).min() > 0.985
    # a map of Galactic latitude: each patch's centre pixel lies at the tile's latitude (within
    # one HEALPix pixel, 13.7'), and its rows run south to north (y of the gnomonic plane)
    _, b = hp.pix2ang(nside, np.arange(hp.nside2npix(nside)), lonlat=True)
    centre = b[pixels[:, patch.npix // 2, patch.npix // 2]]
    assert np.abs(centre - lat).max() < 0.25
    north = (lat > 0) & (lat < 90)  # (the polar patch runs across the pole)
    assert np.all(b[pixels[north, -1, 128]] > b[pixels[north, 0, 128]])
    # a mask of the southern hemisphere drops its 61 tiles, each counted with nothing kept
    entry = entry_for("unused", b_min_deg=30.0)
    tiling, _ = tile_map(entry, np.zeros(hp.nside2npix(nside)), (b > 0).astype(float), patch)
    assert tiling.used.sum() == 61 and np.all(tiling.kept_fraction[tiling.lat_deg < 0] == 0)


def test_nested_and_delta_t_over_t_maps_give_the_same_statistics(maps, null, setup70, patch):
    # (c) the ordering in the header and the units are read, not assumed
    sky = maps["sky_gauss"]
    nested = write_map(maps["where"] / "nested.fits", sky, nest=True)
    dtt = write_map(maps["where"] / "dtt.fits", sky, units="dT_T")
    stats = ["k2", "k3", "k4", "skewness", "kurtosis"]
    ring = analyse(maps["gauss"], null, setup70, patch)
    for other in (analyse(nested, null, setup70, patch), analyse(dtt, null, setup70, patch, units="dT_T")):
        np.testing.assert_allclose(other[stats].to_numpy(), ring[stats].to_numpy(), rtol=1e-9, atol=0)
    # a deliberately wrong read: the NESTED pixels taken as RING scramble every patch
    scrambled = write_map(maps["where"] / "scrambled.fits", hp.reorder(sky, r2n=True))
    wrong = analyse(scrambled, null, setup70, patch)
    assert not np.allclose(wrong["k2"].to_numpy(), ring["k2"].to_numpy(), rtol=0.1)


# -- (a) a Gaussian map, (b) a power-law map -------------------------------------------------


def test_a_gaussian_map_is_not_detected_and_its_cumulants_are_zero(maps, null, setup70, patch, combined):
    channel, sky = setup70
    rows = analyse(maps["gauss"], null, setup70, patch)
    tests = gaussianity(rows, null["rows"], 0.05, combined)
    assert len(tests) == 6 + 2 * 3 * 6 + 1  # MHW1-3, db2 6 levels x 3 bands, combined; x skewness, kurtosis
    assert not tests[tests["filter"] == "combined"].detected.iloc[0]
    mhw = tests[tests["filter"].str.startswith("mhw")]
    # under the null each test fires with probability 0.05 (6 correlated tests: at most one here)
    assert mhw.detected.sum() <= 1, mhw
    fit = fit_cumulants(rows, null["rows"], sky.scales, effective_channel(channel, NSIDE), patch, POWERLAW["s_lim"]).set_index("quantity")
    # known answer 0 for K3 and K4; tolerance 3 errors (patch jackknife and the null's mean)
    for m in ("k3", "k4"):
        assert abs(fit.loc[m, "estimate"]) < 3 * fit.loc[m, "error"], fit


def test_a_power_law_map_is_detected_and_its_slope_recovered(maps, null, setup70, patch, combined):
    channel, sky = setup70
    rows = analyse(maps["sources"], null, setup70, patch)
    tests = gaussianity(rows, null["rows"], 0.05, combined)
    assert tests[tests["filter"] == "combined"].detected.iloc[0]
    assert tests[tests["filter"].str.startswith("mhw") & (tests.statistic == "kurtosis")].detected.all()
    eff = effective_channel(channel, NSIDE)

    def fit(flux_limit):
        return fit_cumulants(rows, null["rows"], sky.scales, eff, patch, flux_limit).set_index("quantity")

    got = fit(POWERLAW["s_lim"])
    # known answers: the power law's alpha, and its pixel K3 (eq. 28 integrated below S_lim);
    # tolerance 2 errors (jackknife over the 122 patches, plus the null's mean for K3)
    assert abs(got.loc["alpha", "estimate"] - POWERLAW["alpha"]) < 2 * got.loc["alpha", "error"], got
    k3 = pixel_k(3, POWERLAW["amplitude"], POWERLAW["alpha"], POWERLAW["s_lim"], channel.frequency_ghz, patch.pixel_area_sr)
    assert abs(got.loc["k3", "estimate"] - k3) < 2 * got.loc["k3", "error"], (got, k3)
    # a deliberately wrong input: the flux limit taken as 0.5 Jy instead of 1 Jy
    wrong = fit(0.5)
    assert not abs(wrong.loc["alpha", "estimate"] - POWERLAW["alpha"]) < 2 * got.loc["alpha", "error"], wrong


# -- (d) bad inputs ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    from astropy.io import fits

    where = tmp_path_factory.mktemp("bad")
    (where / "text.fits").write_text("not a FITS file\n")
    fits.PrimaryHDU(np.zeros((4, 4))).writeto(where / "image.fits")
    write_map(where / "coarse.fits", np.zeros(hp.nside2npix(256)))
    write_map(where / "good.fits", np.zeros(hp.nside2npix(512)))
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


def test_a_flat_null_would_detect_a_gaussian_map(maps, null, setup70, patch, flat):
    # Why the null is simulated on the sphere: thresholds of the flat gaussian set (no pixel
    # window, noise white per 3' pixel, periodic patches) against those of the map's null.
    rows = analyse(maps["gauss"], null, setup70, patch)
    on_flat = gaussianity(rows, flat["null"], 0.05).set_index(["filter", "statistic"])
    on_null = gaussianity(rows, null["rows"], 0.05).set_index(["filter", "statistic"])
    mhw = [(f, s) for f in ("mhw1", "mhw2", "mhw3") for s in ("skewness", "kurtosis")]
    table = pd.concat(
        {"flat": on_flat.loc[mhw, ["threshold", "n_above", "p_value"]], "map_null": on_null.loc[mhw, ["threshold", "n_above", "p_value"]]},
        axis=1,
    )
    print(table.to_string())
    # the flat thresholds of the MHW kurtosis are lower: that null calls the Gaussian map non-Gaussian
    kurtosis = [(f, "kurtosis") for f in ("mhw1", "mhw2", "mhw3")]
    assert (on_flat.loc[kurtosis, "threshold"] < on_null.loc[kurtosis, "threshold"]).all()
    assert on_flat.loc[kurtosis, "detected"].all()


# -- the jobs of rules map_tiling, map_null and map_patches --------------------------------------


def test_a_maps_jobs_chunk_tile_and_record_as_their_rules_say(tmp_path, patch):
    """MapEntry.null_chunks are psng.config.plan.chunks of the realisations; tile_map_files (rule
    map_tiling) refuses a mask that leaves fewer than two patches, naming the key; null_rms (rule
    map_null) reads the entry's rms map with its unobserved pixels at 0, or gives the channel's
    zones (zone_rms_map); map_provenance is the job's params with the map, its nside and the
    realisations."""
    from psng.config.plan import chunks  # the workflow's own, for the patches of a set
    from psng.sky.instrument import Channel
    from psng.sphere.healpix import zone_rms_map
    from psng.sphere.maps import map_provenance, null_rms, tile_map_files

    null_chunks = entry_for("x.fits", null_realisations=7, realisations_per_job=3).null_chunks
    assert null_chunks == chunks(7, 3) == [range(3), range(3, 6), range(6, 7)]
    npix = hp.nside2npix(NSIDE)
    sky = write_map(tmp_path / "sky.fits", np.zeros(npix))
    mask = np.zeros(npix)
    mask[hp.query_disc(NSIDE, hp.ang2vec(0.0, 60.0, lonlat=True), np.radians(3.0))] = 1.0
    with pytest.raises(ConfigError, match=r"config key 'maps\.test\.max_masked_fraction': 0\.03: only 0 of 122 patches"):
        tile_map_files(entry_for(sky, mask="mask.fits"), sky, write_map(tmp_path / "mask.fits", mask, units="dT_T"), patch)
    rms = np.full(npix, 2e-5)
    rms[:10] = np.nan
    channel = Channel.from_config("70GHz", {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0, "noise_rms": {"high": 3.51e-5, "low": 2.19e-5}})
    rms_file = write_map(tmp_path / "rms.fits", rms, units="dT_T")
    given = null_rms(entry_for(sky, rms="rms.fits", units="dT_T"), channel, NSIDE, patch, rms_file=rms_file)
    assert (given[:10] == 0).all() and np.allclose(given[10:], 2e-5, rtol=1e-12)
    hits = np.random.default_rng(1).uniform(1, 2, hp.nside2npix(16))
    np.save(tmp_path / "hits.npy", hits)
    zones = null_rms(entry_for(sky), channel, NSIDE, patch, hits_file=tmp_path / "hits.npy", low_zone_fraction=1 / 3)
    assert (zones == zone_rms_map(hits, 1 / 3, channel.noise_rms, NSIDE, patch.pixel_arcmin)).all()
    record = {"seed": 5, "map": "test", "nside": NSIDE}
    assert map_provenance({"seed": 5}, entry_for(sky), NSIDE, range(3, 6)) == dict(record, realisations=[3, 4, 5])
    assert map_provenance({"seed": 5}, entry_for(sky), NSIDE) == record
