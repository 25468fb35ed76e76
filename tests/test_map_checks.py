"""The physical plausibility of a user's HEALPix map, checked with the configuration (psng.sphere.checks.map_values).

Every bad map here is refused by ``psng.config.schema.check``, before any job, with one line
naming ``maps.<name>.<key>``; the good ones pass.  The maps are nside 512 (the smallest the
analysis takes): the CMB of the paper's cosmology (CAMB, the ``cl`` fixture) through the 70 GHz
beam and the pixel window, plus the 70 GHz high-zone white noise, as the README's demo map.  The
thresholds are those of psng.sphere.healpix (MAP_RMS_RANGE_K, SIGNAL_RANGE_K, ORDERING_MARGIN,
...), where the numbers that justify them are given; each test says what it checks.
"""

from __future__ import annotations

import copy

import healpy as hp
import numpy as np
import pytest

from psng.config.schema import ConfigError, check
from psng.sphere.filters import map_window
from psng.sphere.fitsio import write_map
from psng.sphere.healpix import gaussian_alm, lmax_of, pixel_side_arcmin
from psng.sphere.null import observed_cl
from psng.sphere.windows import pixel_window
from psng.units import T_CMB_K

NSIDE, FWHM = 512, 14.0
#: The 70 GHz high-zone noise per HEALPix pixel of nside 512 (Delta T / T): 3.51e-5 per 3' pixel.
NOISE = 3.51e-5 * 3.0 / pixel_side_arcmin(NSIDE)


@pytest.fixture(scope="module")
def sky(cl):
    """The CMB (C_l b_l^2 w_l^2 at the pixel centres) and white noise, Delta T / T, RING; the noise rms; |b| per pixel."""
    lmax = lmax_of(NSIDE)
    window = map_window(FWHM, lmax, pixel_window(NSIDE, n_sample=1024))
    rng = np.random.default_rng(27)
    cmb = hp.alm2map(gaussian_alm(rng, observed_cl(cl[: lmax + 1], window), lmax), NSIDE, lmax=lmax)
    noise = NOISE * rng.standard_normal(cmb.size)
    b = np.abs(hp.pix2ang(NSIDE, np.arange(cmb.size), lonlat=True)[1])
    return dict(cmb=cmb, map=cmb + noise, noise=noise, b=b, rng=rng)


@pytest.fixture(scope="module")
def files(tmp_path_factory, sky):
    """Writes a map file once per name: ``files(name, values, units="K_CMB", nest=False, raw=False)``.

    ``values`` in Delta T / T, written in ``units`` (psng.sphere.fitsio.write_map), or as they
    are with ``raw`` (numbers of another unit, or RING values under a NESTED header)."""
    where = tmp_path_factory.mktemp("map_checks")
    written = {}

    def write(name, values, units="K_CMB", nest=False, raw=False):
        if name not in written:
            path = where / f"{name}.fits"
            if raw:
                hp.write_map(str(path), values, nest=nest, coord="G", overwrite=True, dtype=np.float64)
            else:
                write_map(path, values, units=units, nest=nest)
            written[name] = str(path)
        return written[name]

    write("good", sky["map"])
    write("rms", np.full(sky["map"].size, NOISE))
    return write


def config_with(paper_config, path, **keys):
    """The paper's configuration with one map entry ``maps.mine`` (defaults as the schema fills them)."""
    config = copy.deepcopy(paper_config)
    entry = dict(path=path, units="K_CMB", channel="70GHz", flux_limit_jy=1.0, mask=None, rms=None, b_min_deg=30.0, region_nside=4)
    entry.update(sampling="pixel_averaged", iterations=3, fit_offsets_arcmin=[-1.0, 0.0, 1.0], null_realisations=10, realisations_per_job=5)
    entry.update(keys)
    config["maps"] = {"mine": entry}
    return config


def refused(paper_config, path, key, says, **keys):
    """check() stops at the entry with one line naming maps.mine.<key> and saying ``says``."""
    with pytest.raises(ConfigError, match=rf"^config key 'maps\.mine\.{key}': .*{says}") as err:
        check(config_with(paper_config, path, **keys))
    assert "\n" not in str(err.value)
    return str(err.value)


def measured(paper_config, path, **keys):
    """What map_values measures of an entry that passes (check() passes too)."""
    from psng.sphere.checks import map_values  # not on main: there the good maps' tests fail here

    config = config_with(paper_config, path, **keys)
    check(config)
    return map_values(config, "mine")


# -- good maps pass, and what is measured is the map's ------------------------------------------


def test_a_cmb_map_passes_and_its_cmb_and_noise_are_measured(paper_config, files, sky):
    # The demo-like map with its rms map passes (RING K_CMB, NESTED K_CMB, Delta T / T), and the
    # sample's numbers are the map's.  The common part of neighbouring pixels is the CMB's
    # covariance at the neighbours' distance: within 5 % of the same robust estimate on the
    # noiseless CMB over the whole |b| >= 30 sky (the sample, 32 blocks of 4096 pixels, scatters
    # by a few %).  Half the variance of their differences is the injected white noise plus the
    # CMB's part (its variance less its covariance, 1/3 of the noise's here): within 5 %.
    # The rms map's median is its value.
    ring = measured(paper_config, files("good", None), rms=files("rms", None))
    lat = sky["b"] >= 30.0
    neighbours = hp.get_all_neighbours(NSIDE, np.flatnonzero(lat))
    x, y = sky["cmb"][lat], sky["cmb"][neighbours]
    mad2 = lambda v: (1.4826 * np.median(np.abs(v - np.median(v)))) ** 2  # noqa: E731
    plus, minus = mad2((x + y).ravel()), mad2((x - y).ravel())
    assert ring["signal_rms"] == pytest.approx(np.sqrt((plus - minus) / 4.0) * T_CMB_K, rel=0.05)
    assert ring["noise_rms"] ** 2 == pytest.approx((NOISE**2 + minus / 2.0) * T_CMB_K**2, rel=0.05)
    assert ring["rms_median"] == pytest.approx(NOISE * T_CMB_K, rel=1e-6)
    assert ring["ordering_correlation"]["RING"] > 0.5 > 0.2 > ring["ordering_correlation"]["NESTED"]
    nested = measured(paper_config, files("good_nested", sky["map"], nest=True), rms=files("rms", None))
    assert nested["ordering_correlation"]["NESTED"] > 0.5 > 0.2 > nested["ordering_correlation"]["RING"]
    dtt = measured(
        paper_config,
        files("good_dtt", sky["map"], units="dT_T"),
        units="dT_T",
        rms=files("rms_dtt", np.full(sky["map"].size, NOISE), units="dT_T"),
    )
    assert dtt["signal_rms"] * T_CMB_K == pytest.approx(ring["signal_rms"], rel=1e-6)


def test_a_pure_noise_map_passes_undecided(paper_config, files, sky):
    # White noise at the 70 GHz level (and the same under a NESTED header): no CMB in common
    # between neighbours (|correlation| < 0.02, so the unit test of the CMB is not made: it needs
    # MIN_SIGNAL_CORRELATION = 0.1) and no ordering to tell (both schemes' far pairs within 0.02
    # of 0, under ORDERING_MARGIN = 0.05): it passes; its rms 83 uK is within MAP_RMS_RANGE_K.
    for name, nest in (("noise", False), ("noise_nested", True)):
        got = measured(paper_config, files(name, sky["noise"], nest=nest))
        assert abs(got["correlation"]) < 0.02 and np.isnan(got["signal_rms"])
        assert all(abs(r) < 0.02 for r in got["ordering_correlation"].values())


def test_a_map_with_a_bright_unmasked_galactic_plane_passes(paper_config, files, sky):
    # The map plus a plane of 5 mK x exp(-|b| / 5 deg) and a csc|b| tail (30 uK / sin|b|, 60 uK
    # at |b| = 30 deg, brighter than a real 70 GHz sky's): with b_min 30 and with b_min 0 (the
    # plane kept) it passes, the level being measured at |b| >= 30 (LEVEL_B_MIN_DEG) and robustly:
    # its CMB within 10 % of the plane-free map's.
    plane = (5e-3 * np.exp(-sky["b"] / 5.0) + 30e-6 / np.maximum(np.sin(np.radians(sky["b"])), 0.05)) / T_CMB_K
    clean = measured(paper_config, files("good", None))["signal_rms"]
    for b_min in (30.0, 0.0):
        got = measured(paper_config, files("plane", sky["map"] + plane), b_min_deg=b_min)
        assert got["signal_rms"] == pytest.approx(clean, rel=0.10)
        nested = measured(paper_config, files("plane_nested", sky["map"] + plane, nest=True), b_min_deg=b_min)
        assert nested["ordering_correlation"]["NESTED"] - nested["ordering_correlation"]["RING"] > 0.2


# -- the map's units ------------------------------------------------------------------------------


def test_a_map_in_uk_or_mk_declared_k_cmb_is_refused_naming_its_unit(paper_config, files, sky):
    # A map (and its rms map) in uK_CMB has a robust rms ~1e2 and in mK ~0.1, 1e6 and 1e3 times
    # a CMB map's 1e-4 K_CMB: outside MAP_RMS_RANGE_K (3e-6 to 3e-3 K_CMB, ~30 times either
    # side), and those units put it back in the range.
    uk = files("uk", sky["map"] * T_CMB_K * 1e6, raw=True)
    message = refused(
        paper_config,
        uk,
        "units",
        "looks like uK_CMB, not K_CMB",
        rms=files("rms_uk", np.full(sky["map"].size, NOISE * T_CMB_K * 1e6), raw=True),
    )
    assert "'K_CMB'" in message
    refused(paper_config, files("mk", sky["map"] * T_CMB_K * 1e3, raw=True), "units", "looks like mK_CMB, not K_CMB")


def test_a_k_cmb_map_declared_dt_t_and_the_reverse_are_refused(paper_config, files, sky):
    # A factor T_CMB = 2.725 only (K3 x 20): the rms cannot tell, the CMB can.  The part common to
    # neighbouring pixels is the CMB's (white noise has none): 86-112 uK_CMB for every channel's
    # beam at nside 512-2048.  Read in the wrong one of the two units it is 2.725 times too large
    # (K_CMB declared dT_T) or too small (the reverse), outside SIGNAL_RANGE_K (a factor 1.8
    # either side of 100 uK), and the other unit puts it inside.
    refused(paper_config, files("good", None), "units", "looks like K_CMB, not dT_T", units="dT_T")
    refused(paper_config, files("good_dtt", sky["map"], units="dT_T"), "units", "looks like dT_T, not K_CMB")


# -- the rms map -------------------------------------------------------------------------------------


def test_an_rms_map_that_is_the_map_or_follows_it_is_refused(paper_config, files, sky):
    # ``rms:`` pointing at the map itself (its values at every sampled pixel), or at a map made
    # from it (2 x the map: correlation 1 > RMS_MAP_CORRELATION = 0.9; a noise rms map is
    # unrelated to the sky, |correlation| ~ 0).
    good = files("good", None)
    refused(paper_config, good, "rms", "the map itself", rms=good)
    refused(paper_config, good, "rms", r"follows the map \(correlation 1.000", rms=files("twice", 2 * sky["map"]))


@pytest.mark.parametrize(
    "name, make, says",
    [
        ("zeros", lambda s: np.zeros(s["map"].size), r"0 at \d+, below 0 at 0 of"),
        ("negative", lambda s: np.full(s["map"].size, -NOISE), r"0 at 0, below 0 at \d+ of"),
        ("nan_band", lambda s: np.where((s["b"] > 40) & (s["b"] < 50), np.nan, NOISE), r"NaN or UNSEEN at \d+ of"),
    ],
)
def test_an_rms_map_not_finite_and_positive_on_the_kept_sky_is_refused(paper_config, files, sky, name, make, says):
    # The null draws noise of the rms per pixel: 0, negative or NaN (read as 0) at kept pixels
    # is no noise there.  Any one such sampled pixel of the kept sky refuses it (a NaN band at
    # 40 < |b| < 50 deg is 10 % of the kept sky).
    refused(paper_config, files("good", None), "rms", says, rms=files(f"rms_{name}", make(sky)))


def test_an_rms_map_orders_of_magnitude_off_the_maps_noise_is_refused(paper_config, files, sky):
    # The noise between neighbouring pixels (their differences, less the CMB's part) is the white
    # noise of the map: an rms map in uK beside a map in K_CMB is 1e6 times above it, a variance
    # (Planck's II_COV, K_CMB^2) instead of its square root 1e4 times below; RMS_LEVEL_FACTOR = 10
    # leaves room for anisotropic and correlated noise.
    good = files("good", None)
    refused(
        paper_config,
        good,
        "rms",
        "times the noise between the map's neighbouring pixels",
        rms=files("rms_in_uk", np.full(sky["map"].size, NOISE * T_CMB_K * 1e6), raw=True),
    )
    refused(
        paper_config,
        good,
        "rms",
        r"a variance \(II_COV\)",
        rms=files("variance", np.full(sky["map"].size, (NOISE * T_CMB_K) ** 2), raw=True),
    )


# -- empty and constant maps -------------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, make, says",
    [
        ("all_nan", lambda s: np.full(s["map"].size, np.nan), "no observed pixel"),
        ("all_unseen", lambda s: np.full(s["map"].size, hp.UNSEEN), "no observed pixel"),
        ("all_zero", lambda s: np.zeros(s["map"].size), r"all \d+ sampled pixels of the kept sky are 0"),
        ("constant", lambda s: np.full(s["map"].size, 2.725), r"are 2.725 \(a constant map\)"),
        ("zero_where_kept", lambda s: np.where(s["b"] >= 30.0, 0.0, s["map"] * T_CMB_K), r"of the kept sky are 0"),
    ],
)
def test_an_empty_or_constant_map_is_refused(paper_config, files, sky, name, make, says):
    # No pixel observed (NaN or UNSEEN everywhere: the whole file is read to be sure), or over
    # half the sampled kept pixels equal (MAD 0: no CMB, no noise), also where the map is a sky
    # only in the part that the |b| cut removes.
    refused(paper_config, files(name, make(sky), raw=True), "path", says)


def test_a_mask_that_keeps_nothing_is_refused(paper_config, files, sky):
    # A mask of zeros, or the Galactic mask inverted (1 on |b| < 20 deg), keeps no pixel at
    # |b| >= 30: refused with the mask's key (every pixel read to be sure), not at the map job.
    good = files("good", None)
    refused(paper_config, good, "mask", "keeps no pixel", mask=files("mask_zero", np.zeros(sky["map"].size), units="dT_T"))
    refused(paper_config, good, "mask", "keeps no pixel", mask=files("mask_inverted", (sky["b"] < 20).astype(float), units="dT_T"))


# -- the ordering ----------------------------------------------------------------------------------------


def test_ring_pixels_under_a_nested_header_and_the_reverse_are_refused(paper_config, files, sky):
    # Pairs that are neighbours in one scheme and over 5 deg apart in the other correlate as
    # neighbours (0.8 here) in the pixels' true scheme and as far-apart pixels (< 0.2) in the
    # other: a difference far above ORDERING_MARGIN = 0.05 (white noise: within 0.02 of 0).
    # Also with as much noise as CMB (true scheme ~0.4).
    values = sky["map"] * T_CMB_K
    refused(
        paper_config, files("ring_as_nested", values, nest=True, raw=True), "path", "ORDERING = NESTED, but the pixels are in RING order"
    )
    refused(
        paper_config,
        files("nested_as_ring", hp.reorder(values, r2n=True), raw=True),
        "path",
        "ORDERING = RING, but the pixels are in NESTED order",
    )
    noisy = values + np.std(values) * sky["rng"].standard_normal(values.size)
    refused(
        paper_config,
        files("noisy_ring_as_nested", noisy, nest=True, raw=True),
        "path",
        "ORDERING = NESTED, but the pixels are in RING order",
    )


# -- keys the run would trip on, refused before anything runs ----------------------------------


def test_fit_offsets_without_zero_and_a_flux_limit_below_s_min_are_refused_up_front(paper_config, files, sky):
    # the tests run at R_opt (offset 0) and the training skies draw sources from s_min_jy to the flux
    # limit: without 0 the map_cumulants job fails late, below s_min the null jobs fail inside ducc0
    good = files("good", sky["map"])
    refused(paper_config, good, "fit_offsets_arcmin", r"\[-1\.0, 1\.0\]: must include 0", fit_offsets_arcmin=[-1.0, 1.0])
    s_min = paper_config["source_counts"]["s_min_jy"]
    says = refused(paper_config, good, "flux_limit_jy", "must be above source_counts.s_min_jy", flux_limit_jy=s_min / 2)
    assert f"{s_min / 2}" in says
    check(config_with(paper_config, good, flux_limit_jy=1.0, fit_offsets_arcmin=[0.0, 1.0]))  # the boundary cases pass
