"""The scanning strategy, its hit maps and the anisotropic noise it implies (section 3)."""

from pathlib import Path

import healpy as hp
import numpy as np
import pytest

from psng.filters.statistics import cumulants
from psng.flatsky import FlatPatch
from psng.seeds import stream
from psng.sky.noise import noise_map
from psng.sky.rms_pool import RmsMapPool, half_sky_k4, histogram_k4, hit_histogram, hit_pool, pool_k4, rms_from_hits
from psng.sky.scanning import (
    FocalPlane,
    Horn,
    ScanRings,
    ScanStrategy,
    grid_directions,
    hit_map,
    patch_hits,
    patch_hits_healpix,
    patch_projection,
    pixel_index,
    zone_masks,
)

from .conftest import sem

FAST = dict(step_hours=6.0, samples_per_ring=2048)
LFI70 = FocalPlane(78.8, tuple(Horn(r, s * p, 2) for r, p in [(87.20, 2.46), (87.77, 1.55), (88.10, 0.63)] for s in (1, -1)))


@pytest.fixture(scope="module")
def hits():
    return hit_map(ScanStrategy(**FAST), 64)


def test_hits_count_every_sample_and_cover_the_sky(hits):
    # One hit per sample (426 days / 6 h steps x 2048 points), and no pixel unobserved.
    strategy = ScanStrategy(**FAST)
    assert hits.sum() == len(strategy.spin_axes()) * strategy.samples_per_ring
    assert hits.min() > 0


def test_fourteen_months_reobserve_about_a_third_of_the_sky(hits):
    # Section 3: the 2 months beyond one year observe ~1/3 of the sky once more, so about a
    # third of the sky has >= 1.3 times the median hits (0.25-0.45: the band's edges are
    # smeared by the 7 deg cycloid).
    frac = np.mean(hits > 1.3 * np.median(hits))
    assert 0.25 < frac < 0.45


def test_hit_map_converges_with_time_sampling():
    # Halving the sampling along the ring and in time changes the normalised coarse hit map
    # by less than 10 % rms per nside-32 pixel: the coarse map (Figure 1, zone masks) has
    # converged on the scales of a 12.8 deg patch.
    coarse = hit_map(ScanStrategy(step_hours=12.0, samples_per_ring=1024), 32)
    fine = hit_map(ScanStrategy(step_hours=6.0, samples_per_ring=2048), 32)
    diff = coarse / coarse.mean() - fine / fine.mean()
    assert np.sqrt(np.mean(diff**2)) < 0.10


def test_pixel_index_follows_the_patch_grid():
    # The binning uses the patch's own gnomonic projection: the direction of the centre of
    # pixel [row, col] (x = (col + 1/2) l - L/2, y = (row + 1/2) l - L/2, the grid the
    # rest of the code uses) falls in pixel [row, col], exactly, for every pixel.
    patch = FlatPatch(32, 3.0)
    proj = patch_projection(123.0, -40.0, patch)
    coords = np.radians(((np.arange(patch.npix) + 0.5) * patch.pixel_arcmin - patch.npix * patch.pixel_arcmin / 2) / 60.0)
    x, y = np.meshgrid(coords, coords)
    vec = np.array(proj.xy2vec(x.ravel(), y.ravel())).T
    assert (pixel_index(proj, vec, patch) == np.arange(patch.n_pixels)).all()
    assert pixel_index(proj, -vec[:1], patch)[0] == -1  # the antipode is outside


def test_a_single_ring_through_the_patch_lands_on_its_column():
    # Known geometry: spin axis on the ecliptic at longitude 90 deg, scan circle of radius
    # 90 deg - 1.5'.  Through a patch centred at (0, 0) it runs north-south 1.5' from the
    # centre, i.e. along the centre of one of the two middle columns.  With 0.6' between
    # samples (600 Hz) every row of that column gets 3' / 0.6' = 5 samples (4 or 5 where
    # the row edges cut the sample grid: the patch is gnomonic, rows are not exactly 3'
    # of arc on the ring), each with weight 60 spins x 1 detector; no other pixel is hit.
    patch = FlatPatch(32, 3.0)
    strategy = ScanStrategy()
    focal = FocalPlane(600.0, (Horn(90.0 - 1.5 / 60.0, 0.0, 1),))
    rings = ScanRings.from_axes(strategy, focal, [[0.0, 1.0, 0.0]], [0.3])
    h = patch_hits(rings, 0.0, 0.0, patch)
    cols = np.flatnonzero(h.sum(axis=0))
    assert len(cols) == 1 and cols[0] in (patch.npix // 2 - 1, patch.npix // 2)
    column = h[:, cols[0]] // strategy.spins_per_pointing
    assert set(column) <= {4, 5} and column.mean() == pytest.approx(5.0, abs=0.2)
    # the hit column is the one whose pixel centres lie 1.5' from longitude 0, on the ring
    proj = patch_projection(0.0, 0.0, patch)
    x = np.radians(((cols[0] + 0.5) * patch.pixel_arcmin - patch.npix * patch.pixel_arcmin / 2) / 60.0)
    lon, lat = proj.xy2ang(x, 0.0, lonlat=True)
    ring_distance = np.degrees(np.arccos(np.dot(hp.ang2vec(lon, lat, lonlat=True), [0.0, 1.0, 0.0])))
    assert ring_distance == pytest.approx(90.0 - 1.5 / 60.0, abs=1e-3 / 60.0)


def whole_ring_samples(rings, horn):
    """Every sample of the horn's whole circles, shape (rings, samples per spin, 3): the brute force."""
    n_spin = rings.focal_plane.samples_per_spin(rings.strategy)
    rho = np.radians(horn.ring_radius_deg)
    k = np.arange(int(np.ceil(n_spin)))
    psi = (k[None, :] + rings.sample_phase[:, None]) * 2 * np.pi / n_spin + np.radians(horn.phase_deg)
    return np.cos(rho) * rings.axes[:, None, :] + np.sin(rho) * (
        np.cos(psi)[..., None] * rings.u[:, None, :] + np.sin(psi)[..., None] * rings.v[:, None, :]
    )


def test_patch_hits_equal_a_brute_force_count_of_whole_rings():
    # The analytic arc selection loses and duplicates nothing: for 3 days of pointing
    # periods (72 rings) of the six 70 GHz horns, binning only the arcs near the patch
    # gives exactly the weighted count of all samples of the whole circles that fall in
    # the patch's pixels (integer equality).
    patch = FlatPatch(64, 3.0)
    strategy = ScanStrategy(duration_days=3.0)
    axes = strategy.pointing_axes()
    rings = ScanRings.from_axes(strategy, LFI70, axes, np.random.default_rng(5).random(len(axes)))
    lon, lat = 275.0, 10.0  # ~87.5 deg from the spin axes (longitude 187-190 deg): crossed by these rings
    h = patch_hits(rings, lon, lat, patch)
    proj = patch_projection(lon, lat, patch)
    expect = np.zeros(patch.n_pixels, dtype=np.int64)
    for horn in LFI70.horns:
        vec = whole_ring_samples(rings, horn)
        pix = pixel_index(proj, vec.reshape(-1, 3), patch)
        expect += np.bincount(pix[pix >= 0], minlength=patch.n_pixels) * strategy.spins_per_pointing * horn.detectors
    assert h.sum() > 0
    assert (h.ravel() == expect).all()


def test_hits_are_whole_samples_never_interpolated(hits):
    # No interpolation: every pixel holds a whole number of binned samples, i.e. a multiple
    # of the weight of one sample (60 spins x 2 radiometers), and the pool is reproducible.
    patch = FlatPatch(64, 3.0)
    strategy = ScanStrategy()
    rings = ScanRings.build(strategy, LFI70, np.random.default_rng(3))
    zones = zone_masks(hits, 1 / 3)
    h1, c1 = hit_pool(rings, hits, zones["high"], 2, patch, np.random.default_rng(4))
    h2, c2 = hit_pool(rings, hits, zones["high"], 2, patch, np.random.default_rng(4))
    assert np.issubdtype(h1.dtype, np.integer)
    assert (h1 % (strategy.spins_per_pointing * 2) == 0).all()
    assert (h1 == h2).all() and (c1 == c2).all()
    # a 3' pixel outside the deep band sees a handful of distinct samples (several horns,
    # ~2 passes), not the ~100 of a 13.7' HEALPix pixel
    looks = h1 / (strategy.spins_per_pointing * 2)
    assert 2 <= np.median(looks) <= 30


def test_pixels_without_hits_are_an_error():
    # A pixel never observed has no noise rms: the pool refuses it rather than hiding it.
    h = np.full((1, 8, 8), 120)
    h[0, 3, 4] = 0
    with pytest.raises(ValueError, match="1 pixels"):
        rms_from_hits(h, 1e-5)


def test_pointing_period_is_whole_spins():
    assert ScanStrategy(repointing_hours=1.0, spin_rpm=1.0).spins_per_pointing == 60
    with pytest.raises(ValueError, match="whole number of spins"):
        ScanStrategy(repointing_hours=1.01)
    with pytest.raises(ValueError, match="ring_phase"):
        ScanStrategy(ring_phase="drifting")


def test_rms_pool_mean_and_noise_kurtosis(hits):
    # Each zone's pool has the paper's mean rms (exact by construction), and the unfiltered
    # noise K4 of maps drawn with a pool map equals 3 Var(sigma^2) over its pixels (a
    # Gaussian field of varying rms; psng.sky.rms_pool.pool_k4, the noise rows of Table 2) to the
    # Monte Carlo error (4 sigma, 60 maps).
    patch = FlatPatch(128, 3.0)
    zones = zone_masks(hits, 1 / 3)
    assert hits[zones["low"]].min() >= hits[zones["high"]].max()
    rings = ScanRings.build(ScanStrategy(), LFI70, np.random.default_rng(1))
    h, _ = hit_pool(rings, hits, zones["high"], 2, patch, np.random.default_rng(2))
    pool = rms_from_hits(h, 3.51e-5)
    assert pool.mean() == pytest.approx(3.51e-5, rel=1e-12)
    model = RmsMapPool({"high": pool})
    rng = stream(1, "test", "70GHz", "noise", "high", 0)
    sigma = model.rms_map("high", rng)
    k4 = [cumulants(noise_map(stream(1, "test", "70GHz", "noise", "high", i), sigma))[2] for i in range(60)]
    expected, _ = pool_k4(sigma)
    assert expected > 0
    assert abs(np.mean(k4) - expected) < 4 * sem(k4)


def test_an_rms_pool_file_is_read_zone_by_zone(tmp_path):
    """RmsMapPool.load (noise.model scanning): a zone's maps are read, as float64, when a patch
    first draws from them, so a job reads only its zone; the draws are those of the pool held
    in memory (same stream, same map); a file without one of the zones, or another channel's, is
    refused, naming it (psng.integrity)."""
    from psng.integrity import save_npz

    rng = np.random.default_rng(4)
    high, low = (rng.uniform(1e-5, 4e-5, (3, 8, 8)).astype(np.float32) for _ in range(2))
    save_npz(tmp_path / "pool.npz", {"channel": "70GHz"}, high=high, low=low)
    lazy = RmsMapPool.load(tmp_path / "pool.npz", ("high", "low"), channel="70GHz")
    assert lazy.pools._read == {}
    drawn = lazy.rms_map("high", np.random.default_rng(8))
    assert set(lazy.pools._read) == {"high"} and drawn.dtype == np.float64
    held = RmsMapPool({"high": high.astype(np.float64), "low": low.astype(np.float64)})
    assert (drawn == held.rms_map("high", np.random.default_rng(8))).all()
    assert lazy.mean_rms("low") == held.mean_rms("low")
    save_npz(tmp_path / "half.npz", {"channel": "70GHz"}, high=high)
    with pytest.raises(ValueError, match=r"half.npz: no rms maps for zone\(s\) \['low'\].*: rm .*half.npz and rerun"):
        RmsMapPool.load(tmp_path / "half.npz", ("high", "low"))
    with pytest.raises(ValueError, match=r"pool.npz: channel is '70GHz', this job needs '100GHz'.*: rm .*pool.npz and rerun"):
        RmsMapPool.load(tmp_path / "pool.npz", ("high", "low"), channel="100GHz")


def test_pool_k4_is_three_times_the_variance_of_sigma_squared():
    """K4 of white noise sigma(x) g over a map is 3 Var(sigma^2) (psng.sky.rms_pool.pool_k4): zero
    for a uniform rms; for a map half at sigma_1 = 1, half at sigma_2 = 2 (sigma^2 = 1 and 4,
    mean 5/2, variance 9/4) K4 = 27/4 and K4 / sigma^4 = (27/4) / (25/4) = 27/25.  Exact
    values, so to rounding (1e-12); float32 pools (as saved) are computed in float64."""
    uniform = np.full((3, 8, 8), 2.5e-5, dtype=np.float32)
    k4, ratio = pool_k4(uniform)
    assert k4.shape == (3,) and np.all(k4 == 0) and np.all(ratio == 0)
    two = np.ones((8, 8))
    two[:, 4:] = 2.0
    k4, ratio = pool_k4(np.stack([two, 1e-5 * two]))
    assert k4[0] == pytest.approx(27 / 4, rel=1e-12) and ratio[0] == pytest.approx(27 / 25, rel=1e-12)
    assert k4[1] == pytest.approx(27 / 4 * 1e-20, rel=1e-12) and ratio[1] == pytest.approx(27 / 25, rel=1e-12)


def test_histogram_k4_is_exact_for_the_hits_not_a_large_n_approximation():
    """psng.sky.rms_pool.histogram_k4: K4 / sigma^4 = 3 Var(1/N) / E(1/N)^2 over the pixels.
    (1) Half the pixels with N = 1, half with N = 4: 1/N = 1, 1/4, mean 5/8, variance 9/64,
    K4 / sigma^4 = 27/25 (pool_k4's two-rms map); mean rms 0.75 makes c = 1, v = 1, 1/4 and
    K4 = 27/64.  Exact, so to rounding (1e-12).  (2) Issue #26's numbers: Poisson hits given
    N >= 1 (counts 1e15 p(N), N = 1 ... 80: rounding 1e-12 of the sums E(1/N), E(1/N^2)
    written out here) give 1.385 at lambda = 4.8 (the issue's "1.39"), more than twice the
    large-lambda 3 / lambda = 0.625, and 0.63 (two figures, tolerance 0.005) at lambda = 9.7."""
    from math import exp, factorial

    two = np.ones((1, 8, 8), dtype=np.int64)
    two[..., 4:] = 4
    histogram = hit_histogram(two)
    assert histogram.tolist() == [[0, 0], [1, 4], [32, 32]]
    exact = histogram_k4(histogram, 0.75)
    assert exact["k4_over_sigma4"][0] == pytest.approx(27 / 25, rel=1e-12) and exact["k4"][0] == pytest.approx(27 / 64, rel=1e-12)
    n = np.arange(1, 81)
    ratios = {}
    for lam, quoted in ((4.8, 1.385), (9.7, 0.63)):
        p = np.array([exp(-lam) * lam**k / factorial(k) for k in n])
        poisson = np.stack([np.zeros_like(n), n, np.round(1e15 * p).astype(np.int64)])
        ratios[lam] = histogram_k4(poisson, 1.0)["k4_over_sigma4"][0]
        e1, e2 = (p / n).sum() / p.sum(), (p / n**2).sum() / p.sum()
        assert ratios[lam] == pytest.approx(3 * (e2 - e1**2) / e1**2, rel=1e-9)
        assert ratios[lam] == pytest.approx(quoted, abs=0.005)
    assert ratios[4.8] > 2 * 3 / 4.8
    with pytest.raises(ValueError, match="no hit"):
        histogram_k4(np.array([[0, 0], [0, 3], [5, 5]]), 1.0)


def test_histogram_k4_gives_the_mean_and_scatter_of_a_patch_sample_k4():
    """The k4 of a patch is the sample cumulant m4 - 3 m2^2 of its pixels (psng.filters.statistics):
    over 2000 noise maps of a 128^2 hit map (Poisson(3) + 1 hits, K4 / sigma^4 about 0.6) its
    mean is histogram_k4's K4 (4 standard errors; the O(1/n) bias, about 6 sigma^4 / n, is 0.4 of
    one) and its rms the delta-method sqrt(Var(k4)) (to 8 %: the rms of 2000 draws is good to
    about 2 %, so 4 sigma; abs=0: pytest.approx's default 1e-12 would pass any (Delta T / T)^4).
    The uniform-rms 24 sigma^8 / n is 3.7 times too small here."""
    hits = 1 + np.random.default_rng(26).poisson(3.0, size=(1, 128, 128))
    rms = rms_from_hits(hits, 2e-5)[0]
    exact = histogram_k4(hit_histogram(hits), 2e-5)
    assert exact["k4_over_sigma4"][0] > 0.4
    k4 = cumulants(np.stack([noise_map(stream(26, "test", "70GHz", "noise", "high", i), rms) for i in range(2000)]))[:, 2]
    assert abs(k4.mean() - exact["k4"][0]) < 4 * sem(k4)
    assert k4.std(ddof=1) == pytest.approx(np.sqrt(exact["k4_variance"][0]), rel=0.08, abs=0)
    assert np.sqrt(24 * exact["sigma2"][0] ** 4 / hits.size) < 0.8 * k4.std(ddof=1)


def test_half_sky_k4_adds_the_pool_spread_to_the_sampling_noise():
    """psng.sky.rms_pool.half_sky_k4: a patch's k4 varies by Var_j(k4_j) + E_j(Var(k4 | j)), the
    mean of n patches by that over n.  Two maps, k4 = 1 and 3, sampling variances 0.5 and 1.5, n = 4:
    mean 2, rms sqrt((1 + 1) / 4), exact (1e-12); a one-map pool keeps only sqrt(0.5 / 4).  A
    Monte Carlo of 40000 such half skies (Gaussian k4 about each map's mean) agrees to 3 % (its
    rms is good to 0.4 %)."""
    mean, rms = half_sky_k4(np.array([1.0, 3.0]), np.array([0.5, 1.5]), 4)
    assert mean == 2.0 and rms == pytest.approx(np.sqrt(0.5), rel=1e-12)
    assert half_sky_k4(np.array([1.0]), np.array([0.5]), 4)[1] == pytest.approx(np.sqrt(0.125), rel=1e-12)
    rng = np.random.default_rng(4)
    j = rng.integers(2, size=(40000, 4))
    draws = np.array([1.0, 3.0])[j] + np.sqrt(np.array([0.5, 1.5])[j]) * rng.standard_normal(j.shape)
    assert draws.mean(axis=1).std() == pytest.approx(rms, rel=0.03)


def test_healpix_hits_count_every_sample_of_the_pixels_under_the_patch():
    """psng.sky.scanning.patch_hits_healpix: each patch pixel holds the hits of the HEALPix pixel
    under its centre, counted from the same samples as patch_hits: integer equality with
    binning every sample of the whole circles of 72 pointing periods (the brute force of
    test_patch_hits_equal_a_brute_force_count_of_whole_rings) by healpy vec2pix.  At nside 1024
    (3.4' pixels) the patch holds fewer distinct values than pixels; the hits of a patch pixel
    are those of its 3' grid's pixel summed over a HEALPix cell, so the totals differ."""
    patch = FlatPatch(32, 3.0)
    strategy = ScanStrategy(duration_days=3.0)
    axes = strategy.pointing_axes()
    rings = ScanRings.from_axes(strategy, LFI70, axes, np.random.default_rng(5).random(len(axes)))
    lon, lat, nside = 275.0, 10.0, 1024
    h = patch_hits_healpix(rings, lon, lat, patch, nside)
    proj = patch_projection(lon, lat, patch)
    under = hp.vec2pix(nside, *grid_directions(proj, patch).T, nest=True)
    counts = {}
    for horn in LFI70.horns:
        vec = whole_ring_samples(rings, horn)
        pix = hp.vec2pix(nside, *vec.reshape(-1, 3).T, nest=True)
        keep = np.isin(pix, under)
        for p_, c in zip(*np.unique(pix[keep], return_counts=True), strict=True):
            counts[p_] = counts.get(p_, 0) + int(c) * strategy.spins_per_pointing * horn.detectors
    expect = np.array([counts.get(p_, 0) for p_ in under]).reshape(patch.npix, patch.npix)
    assert h.sum() > 0 and (h == expect).all()
    assert np.unique(under).size < patch.n_pixels and h.sum() != patch_hits(rings, lon, lat, patch).sum()


def test_the_strategy_comes_from_its_slice_of_the_config():
    """ScanStrategy.from_config takes the strategy's keys of noise.scanning (STRATEGY_KEYS, the
    dataclass's fields; rule rms_pool) and refuses any other, naming it; the coarse hit map of
    rule hit_map (coarse_hit_map, HIT_MAP_KEYS: nside and the coarse sampling) is hit_map of
    that strategy, exactly."""
    from psng.sky.scanning import HIT_MAP_KEYS, STRATEGY_KEYS, coarse_hit_map

    block = dict(FAST, repointing_hours=2.0, spin_rpm=1.0, ring_phase="synchronous")
    assert ScanStrategy.from_config(block) == ScanStrategy(**block)
    assert set(HIT_MAP_KEYS) - {"nside"} <= set(STRATEGY_KEYS)
    with pytest.raises(ValueError, match=r"not keys of the scanning strategy: \['pool_size'\]"):
        ScanStrategy.from_config(dict(FAST, pool_size=4))
    coarse = dict(FAST, samples_per_ring=256, nside=16)
    assert (coarse_hit_map(coarse) == hit_map(ScanStrategy(**dict(FAST, samples_per_ring=256)), 16)).all()


def test_rms_pools_of_a_channel_hold_its_zones_from_named_streams(hits):
    """psng.sky.rms_pool.rms_pools (rule rms_pool) on small 16 x 3' patches: per zone, the pool's
    rms maps (float32, the zone's mean rms to float32 rounding, 1e-6), centres drawn from the
    zone's pixels by the zone's own stream (purpose noise_pool; the choice redone here), the hit
    quantiles at HIT_QUANTILES and no pixel without a hit; the same arrays from a second call;
    a channel without its scan block is refused, naming the key."""
    from psng.sky.rms_pool import HIT_QUANTILES, rms_pools
    from psng.sky.scanning import STRATEGY_KEYS

    patch, rms = FlatPatch(16, 3.0), {"high": 3.51e-5, "low": 2.19e-5}
    scanning = {k: v for k, v in dict(FAST, ring_phase="random").items() if k in STRATEGY_KEYS}
    horns = [dict(name="", ring_radius_deg=h.ring_radius_deg, phase_deg=h.phase_deg, detectors=h.detectors) for h in LFI70.horns]
    scan = {"sample_rate_hz": LFI70.sample_rate_hz, "horns": horns}
    pools = rms_pools(hits, "70GHz", patch, 5, scanning, scan, rms, 1 / 3, 2)
    zones = zone_masks(hits, 1 / 3)
    for zone in ("high", "low"):
        assert pools[zone].dtype == np.float32 and pools[zone].shape == (2, 16, 16)
        assert pools[zone].astype(np.float64).mean() == pytest.approx(rms[zone], rel=1e-6)
        pix = stream(5, "noise_pool", "70GHz", "noise", zone, 0).choice(np.flatnonzero(zones[zone]), size=2, replace=False)
        assert np.allclose(pools[f"centres_{zone}"], np.stack(hp.pix2ang(64, pix, lonlat=True), axis=1))
        assert (pools[f"hit_quantiles_{zone}"][0] == np.asarray(HIT_QUANTILES)).all() and pools[f"zero_hits_{zone}"] == 0
    again = rms_pools(hits, "70GHz", patch, 5, scanning, scan, rms, 1 / 3, 2)
    assert all((again[k] == pools[k]).all() for k in pools)
    with pytest.raises(ValueError, match=r"config key 'instrument\.70GHz\.scan'"):
        rms_pools(hits, "70GHz", patch, 5, scanning, None, rms, 1 / 3, 2)


def test_the_noise_check_sets_the_pool_k4_beside_the_simulations_and_the_paper(tmp_path):
    """psng.analysis.validation.noise_check (rule noise_check) on a made-up pool: each map half
    at sigma_1, half at 2 sigma_1, so K4 = 3 Var(sigma^2) = 27/4 sigma_1^4 (see
    pool_k4's test; to rounding, 1e-12), the rms of the rms maps sqrt(5/2) sigma_1; the
    simulated rows' mean K4, its standard error and their ratio to the paper's noise row; NaN
    where the paper has no row (the low zone here)."""
    import pandas as pd

    from psng.analysis.validation import noise_check
    from psng.integrity import save_npz

    sigma = np.ones((2, 8, 8))
    sigma[..., 4:] = 2.0
    quantiles = np.stack([np.asarray((0.05, 0.5, 0.95)), np.asarray((10.0, 20.0, 30.0))])
    arrays = {"high": sigma * 1e-5, "low": 2 * sigma * 1e-5}
    hits = np.where(sigma == 1.0, 4, 1)  # rms proportional to 1 / sqrt(hits)
    for zone in ("high", "low"):
        arrays |= {f"hit_quantiles_{zone}": quantiles, f"zero_hits_{zone}": np.int64(0), f"hit_histogram_{zone}": hit_histogram(hits)}
    save_npz(tmp_path / "pool.npz", {"channel": "70GHz"}, **arrays)
    k4 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    rows = pd.DataFrame({"channel": "70GHz", "zone": ["high"] * 3 + ["low"] * 3, "k2": 1.0, "k3": 0.0, "k4": k4})
    paper = pd.DataFrame({"channel_ghz": [70.0, 100.0], "component": ["noise_high", "noise_low"], "k3_mean": 0.0, "k4_mean": [4.0, 1.0]})
    table = noise_check(["70GHz"], {"70GHz": {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0}}, [tmp_path / "pool.npz"], rows, paper)
    high, low = table.set_index("zone").loc["high"], table.set_index("zone").loc["low"]
    assert high.k4_pool == pytest.approx(27 / 4 * 1e-20, rel=1e-12, abs=0)  # abs=0: approx would pass any value below 1e-12
    assert low.k4_pool == pytest.approx(16 * 27 / 4 * 1e-20, rel=1e-12, abs=0)
    assert high.mean_rms == pytest.approx(np.sqrt(5 / 2) * 1e-5, rel=1e-12, abs=0) and high.hits_q50 == 20.0
    assert high.k4_sim_mean == 2.0 and high.k4_sim_sem == pytest.approx(1 / np.sqrt(3)) and high.ratio_to_paper == 0.5
    # the hit histogram (N = 4 where sigma = 1, N = 1 where 2) gives the pool's K4 exactly, its
    # ratio 27/25, and a patch's k4 rms from the sampling of 64 pixels alone (the maps are equal)
    assert high.k4_hits == pytest.approx(high.k4_pool, rel=1e-6, abs=0) and high.k4_over_sigma4_hits == pytest.approx(27 / 25, rel=1e-12)
    v = np.array([1.0, 4.0]) * 1e-10
    e = [(v**k).mean() for k in (1, 2, 3, 4)]
    assert high.k4_rms_hits == pytest.approx(np.sqrt((96 * e[3] + 72 * e[0] ** 2 * e[1] - 144 * e[0] * e[2]) / 64), rel=1e-9, abs=0)
    assert high.k4_sim_rms == 1.0 and high.k4_over_sigma4_sim == 2.0
    assert np.isnan(low.k4_paper) and np.isnan(low.ratio_to_paper) and low.k4_sim_mean == 5.0


def test_the_noise_check_names_a_pool_made_before_the_hit_histograms(tmp_path):
    """A pool file of POOL_FORMAT 1 (no hit_histogram_<zone>, as every pool of an existing results/
    made before it): the noise check refuses it naming the file, the missing arrays and the rule
    to rerun, not with a KeyError; rule rms_pool takes POOL_FORMAT as a param, so Snakemake remakes
    such pools by itself (its params changed)."""
    import pandas as pd

    from psng.analysis.validation import noise_check
    from psng.integrity import save_npz
    from psng.sky.scanning import POOL_FORMAT

    repo = Path(__file__).resolve().parents[1]
    assert POOL_FORMAT >= 2 and "pool_format=scanning.POOL_FORMAT" in (repo / "workflow" / "rules" / "noise.smk").read_text()
    quantiles = np.stack([np.asarray((0.05, 0.5, 0.95)), np.asarray((10.0, 20.0, 30.0))])
    arrays = {"high": np.ones((2, 8, 8)) * 1e-5, "low": np.ones((2, 8, 8)) * 1e-5}
    for zone in ("high", "low"):
        arrays |= {f"hit_quantiles_{zone}": quantiles, f"zero_hits_{zone}": np.int64(0)}
    save_npz(tmp_path / "pool.npz", {"channel": "70GHz"}, **arrays)
    rows = pd.DataFrame({"channel": "70GHz", "zone": ["high"], "k2": 1.0, "k3": 0.0, "k4": [1.0]})
    paper = pd.DataFrame({"channel_ghz": [70.0], "component": ["noise_high"], "k3_mean": 0.0, "k4_mean": [4.0]})
    with pytest.raises(ValueError, match=r"pool\.npz: no hit_histogram_high, hit_histogram_low .*--forcerun rms_pool"):
        noise_check(["70GHz"], {"70GHz": {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0}}, [tmp_path / "pool.npz"], rows, paper)
