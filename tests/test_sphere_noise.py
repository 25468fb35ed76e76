"""Anisotropic noise per HEALPix pixel from the scan (psng.sphere.noise): the full-sky hits
against a brute-force count of every sample and against the patches' own samples, the totals,
the rule for unobserved pixels, the rms normalisation, the zones and their Galactic rotation,
and the noise file's identity and digest; each known-answer check is also run on a wrong input
that it must reject."""

import healpy as hp
import numpy as np
import pytest

from psng.flatsky import FlatPatch
from psng.sky.scanning import (
    FocalPlane,
    ScanRings,
    ScanStrategy,
    channel_rings,
    hit_map,
    patch_hits,
    patch_projection,
    pixel_index,
    zone_masks,
)
from psng.sphere.healpix import low_zone_map, pixel_side_arcmin, zone_rms_map
from psng.sphere.noise import (
    channel_noise,
    degrade_hits,
    load_noise,
    noise_k4,
    observed_hits,
    ring_sample_counts,
    ring_samples,
    rms_map,
    save_noise,
    scan_hits,
)

SEED = 20060913
#: The paper config's scan blocks (config/config.yaml, instrument.<channel>.scan): 4728 samples
#: per spin at 70 GHz (a whole number), 10822.42 at 100 GHz (not).
SCANS = {
    "70GHz": {
        "sample_rate_hz": 78.8,
        "horns": [
            {"name": n, "ring_radius_deg": r, "phase_deg": s * p, "detectors": 2}
            for n, r, p, s in [
                ("LFI-18", 87.20, 2.46, 1),
                ("LFI-23", 87.20, 2.46, -1),
                ("LFI-19", 87.77, 1.55, 1),
                ("LFI-22", 87.77, 1.55, -1),
                ("LFI-20", 88.10, 0.63, 1),
                ("LFI-21", 88.10, 0.63, -1),
            ]
        ],
    },
    "100GHz": {
        "sample_rate_hz": 180.3737,
        "horns": [
            {"name": n, "ring_radius_deg": r, "phase_deg": p, "detectors": 2}
            for n, r, p in [("100-1", 86.30, 0.60), ("100-4", 86.30, -0.60), ("100-2", 85.90, 0.90), ("100-3", 85.90, -0.90)]
        ],
    },
}
#: Two days of the paper's scan (48 pointing periods of 60 spins).
SHORT = {"duration_days": 2.0, "repointing_hours": 1.0, "spin_rpm": 1.0, "ring_phase": "random"}
#: A full mission seen by one slow horn (5 Hz: 300 samples per spin, 3 million samples): every
#: pixel of nside <= 32 is observed, and the deep zone has formed.
SLOW = {"sample_rate_hz": 5.0, "horns": [{"name": "slow", "ring_radius_deg": 85.0, "phase_deg": 0.0, "detectors": 1}]}
NOISE_RMS = {"high": 3.51e-5, "low": 2.19e-5}
NEP_GALACTIC = (96.38, 29.81)  # the north ecliptic pole, (l, b) in deg
SEP_GALACTIC = (276.38, -29.81)


def brute_force_hits(channel, nside, coord="G", phase_shift=0.0, window_start=-np.pi, flip_v=False):
    """The hits of every sample of the short scan, counted independently of psng.sphere.noise:
    each ring's basis by explicit trigonometry from its axis's (lon, lat) (u = (sin l, -cos l, 0),
    v = (sin b cos l, sin b sin l, -cos b)), every integer k with window_start <= psi_k <
    window_start + 2 pi for psi_k = 2 pi (k + delta) / samples_per_spin + phi (k found by a scan
    of a wide range), each sample rotated to ``coord`` by healpy's Rotator and binned by
    hp.vec2pix.  Returns (hits, samples per ring and horn)."""
    scan = SCANS[channel]
    rings = channel_rings(channel, SEED, SHORT, scan)  # the inputs: the axes and sub-sample phases
    lon = np.arctan2(rings.axes[:, 1], rings.axes[:, 0])[:, None]
    lat = np.arcsin(rings.axes[:, 2])[:, None]
    s = [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)]
    u = [np.sin(lon), -np.cos(lon), np.zeros_like(lon)]
    v = [np.sin(lat) * np.cos(lon), np.sin(lat) * np.sin(lon), -np.cos(lat)]
    if flip_v:
        v = [-c for c in v]
    n_spin = scan["sample_rate_hz"] * 60.0
    k = np.arange(-2 * int(n_spin), 2 * int(n_spin))[None, :]
    delta = rings.sample_phase[:, None] + phase_shift
    hits = np.zeros(hp.nside2npix(nside), dtype=np.int64)
    counts = []
    for horn in scan["horns"]:
        psi = 2 * np.pi * (k + delta) / n_spin + np.radians(horn["phase_deg"])
        keep = (psi >= window_start) & (psi < window_start + 2 * np.pi)
        counts.append(keep.sum(axis=1))
        rho = np.radians(horn["ring_radius_deg"])
        vec = np.array([(np.cos(rho) * s[c] + np.sin(rho) * (np.cos(psi) * u[c] + np.sin(psi) * v[c]))[keep] for c in range(3)])
        if coord == "G":
            vec = hp.Rotator(coord=["E", "G"])(vec)
        hits += np.bincount(hp.vec2pix(nside, *vec), minlength=hits.size) * 60 * horn["detectors"]
    return hits, np.array(counts)


@pytest.mark.slow
@pytest.mark.parametrize("channel", ["70GHz", "100GHz"])
def test_spherical_hits_equal_a_brute_force_count_of_every_sample(channel):
    """The full-sky hits (scan_hits, Galactic, nside 128) of two days of the channel's scan
    equal, pixel for pixel and as integers, an independent count of every sample (the sample
    grid 2 pi (k + delta) / samples_per_spin + phi, one spin per pointing period, -pi <= psi <
    pi, weight 60 x 2).  The two compute the same directions by different operations (explicit
    trigonometry and a rotation of each sample, against cross products and a rotated basis):
    a sample within ~1e-15 rad of a pixel edge could fall either way, ~1e-6 expected among the
    1.4-2.1 million samples, so equality is exact.  The same count with the sub-sample phase
    shifted by half a sample, with the spin phase measured the other way (v -> -v), or left in
    ecliptic coordinates does not match; nor, for the fractional samples per spin of 100 GHz,
    does one spin taken as 0 <= psi < 2 pi (the grid restarts at the seam)."""
    nside = 128
    hits = scan_hits(SCANS[channel], SHORT, nside, channel=channel, seed=SEED)
    expect, _ = brute_force_hits(channel, nside)
    assert hits.dtype == np.int64 and hits.sum() > 0
    assert (hits == expect).all()
    for wrong in (dict(phase_shift=0.5), dict(flip_v=True), dict(coord="E")):
        assert (hits != brute_force_hits(channel, nside, **wrong)[0]).sum() > 100, wrong
    seam = brute_force_hits(channel, nside, window_start=0.0)[0]
    if channel == "70GHz":  # 4728 samples per spin: the grid is 2 pi periodic, any spin is the same
        assert (seam == hits).all()
    else:
        assert (seam != hits).sum() > 100


@pytest.mark.parametrize("channel", ["70GHz", "100GHz"])
def test_total_hits_are_the_samples_times_their_weights(channel):
    """Every sample is binned once: the map's total is exactly the number of samples x 60 spins
    x 2 detectors, the samples per ring and horn (ring_sample_counts) are the brute-force
    count's, and their mean is the rate: exactly 4728 per spin at 70 GHz; at 100 GHz 10822 or
    10823 (floor or ceil of 10822.42), whose mean over the 192 rings of two days is within
    4 sigma of the binomial sd sqrt(0.42 x 0.58 / 192) = 0.036 of 10822.42."""
    hits = scan_hits(SCANS[channel], SHORT, 64, channel=channel, seed=SEED)
    rings = channel_rings(channel, SEED, SHORT, SCANS[channel])
    counts = ring_sample_counts(rings)
    _, brute = brute_force_hits(channel, 64)
    assert (counts == brute).all()
    assert hits.sum() == counts.sum() * 60 * 2
    n_spin = rings.focal_plane.samples_per_spin(rings.strategy)
    if channel == "70GHz":
        assert (counts == 4728).all() and hits.sum() == 48 * 6 * 4728 * 120
    else:
        assert set(np.unique(counts)) == {10822, 10823}
        assert abs(counts.mean() - n_spin) < 4 * np.sqrt(0.42 * 0.58 / counts.size)


@pytest.mark.parametrize(("channel", "lon", "lat"), [("70GHz", 275.0, 10.0), ("100GHz", 101.0, -10.0)])
def test_the_sphere_bins_the_patches_own_samples(channel, lon, lat):
    """The same model as the flat patches: the full-circle samples (ring_samples, ecliptic) that
    fall in a 64 x 64 patch of 3' pixels, binned with the patch's projection, give exactly its
    patch_hits (integer equality; the same sample vectors, made with the same operations).  At
    100 GHz the patch is away from the seam psi = +-pi (its arc does not cross it); the same
    rings with other sub-sample phases do not match."""
    patch = FlatPatch(64, 3.0)
    strategy = ScanStrategy(duration_days=3.0)
    focal = FocalPlane.from_config(SCANS[channel])
    axes = strategy.pointing_axes()
    rings = ScanRings.from_axes(strategy, focal, axes, np.random.default_rng(5).random(len(axes)))
    proj = patch_projection(lon, lat, patch)

    def binned(r):
        out = np.zeros(patch.n_pixels, dtype=np.int64)
        for vec, weight in ring_samples(r):
            pix = pixel_index(proj, vec.T, patch)
            out += np.bincount(pix[pix >= 0], minlength=patch.n_pixels) * weight
        return out.reshape(patch.npix, patch.npix)

    flat = patch_hits(rings, lon, lat, patch)
    assert flat.sum() > 0 and (binned(rings) == flat).all()
    other = ScanRings.from_axes(strategy, focal, axes, np.random.default_rng(6).random(len(axes)))
    assert (binned(other) != flat).any()


def test_coarser_hits_are_the_sums_of_their_children():
    """The premise of the rule for unobserved pixels: binning the samples at nside 64 gives
    exactly the sums of the four nside-128 children of each pixel (degrade_hits; integer
    equality, the HEALPix hierarchy is nested); the sums of four RING-consecutive pixels (the
    wrong children) do not."""
    fine = scan_hits(SCANS["70GHz"], SHORT, 128, channel="70GHz", seed=SEED)
    coarse = scan_hits(SCANS["70GHz"], SHORT, 64, channel="70GHz", seed=SEED)
    assert (degrade_hits(fine, 64) == coarse).all()
    assert (fine.reshape(-1, 4).sum(axis=1) != coarse).any()


def test_unobserved_pixels_take_the_hits_of_the_largest_nside_that_sees_every_pixel():
    """observed_hits: a map with every pixel observed is returned as it is; a map with holes
    takes the hits of the largest coarser nside with none, each pixel its parent's hits / 4^L
    (the children of a parent equal, the total conserved to rounding, 1e-12), nothing filled
    from neighbours; a map unobserved down to nside 1 is an error naming it."""
    rng = np.random.default_rng(2)
    hits = rng.integers(1, 100, hp.nside2npix(16))
    same, nside = observed_hits(hits)
    assert nside == 16 and (same == hits).all()
    holes = hits.copy()
    holes[hp.nest2ring(16, np.arange(4))] = 0  # an nside-8 pixel unobserved ...
    holes[hp.nest2ring(16, 5 * 256 + np.arange(16))] = 0  # ... and an nside-4 one: nside 2 sees every pixel
    used, nside = observed_hits(holes)
    assert nside == 2
    parents = hp.reorder(used, r2n=True).reshape(-1, 64)
    assert (parents == parents[:, :1]).all()
    assert np.allclose(parents[:, 0] * 64, hp.reorder(holes, r2n=True).reshape(-1, 64).sum(axis=1), rtol=1e-12, atol=0)
    assert used.sum() == pytest.approx(holes.sum(), rel=1e-12)
    with pytest.raises(ValueError, match="70GHz nside 16: the scan leaves pixels unobserved at every nside down to 1"):
        observed_hits(np.where(hp.ring2nest(16, np.arange(hits.size)) < 256, 0, hits), "70GHz nside 16")  # base pixel 0 unseen


def inverse_sqrt_within(rms, hits, mask):
    """Whether rms^2 x hits is one constant over ``mask`` (rms proportional to hits^-1/2), to 1e-12."""
    c = rms[mask] ** 2 * hits[mask]
    return bool(np.allclose(c, c[0], rtol=1e-12, atol=0))


def test_rms_map_is_inverse_sqrt_hits_with_each_zone_mean_the_papers():
    """rms_map: within each zone rms^2 x hits is one constant (rms proportional to 1/sqrt(hits),
    rounding only: 1e-12), and each zone's mean rms per HEALPix pixel is its 3' rms x 3' / side
    (white noise; relative 1e-12, the rounding of a mean of 10^5 numbers).  The checks reject an
    rms proportional to 1/hits and a mean without the pixel-size scaling; a pixel without a
    hit, a non-bool zone and a size that is not the nside's are errors."""
    nside = 128
    rng = np.random.default_rng(3)
    hits = rng.integers(1, 1000, hp.nside2npix(nside)).astype(float)
    low = rng.random(hits.size) < 1 / 3
    rms = rms_map(hits, low, NOISE_RMS, nside)
    scale = 3.0 / pixel_side_arcmin(nside)
    for zone, mask in (("low", low), ("high", ~low)):
        assert inverse_sqrt_within(rms, hits, mask)
        assert rms[mask].mean() == pytest.approx(NOISE_RMS[zone] * scale, rel=1e-12)
        assert rms[mask].mean() != pytest.approx(NOISE_RMS[zone], rel=1e-3)  # unscaled: wrong
    assert not inverse_sqrt_within(1.0 / hits, hits, low)
    with pytest.raises(ValueError, match=r"1 of 196608 pixels \(5.09e-06\) have no hit at nside 128"):
        rms_map(np.where(np.arange(hits.size) == 7, 0.0, hits), low, NOISE_RMS, nside)
    with pytest.raises(ValueError, match="bool"):
        rms_map(hits, low.astype(int), NOISE_RMS, nside)
    with pytest.raises(ValueError, match="12 nside"):
        rms_map(hits, low, NOISE_RMS, 64)


@pytest.fixture(scope="module")
def coarse():
    """A coarse hit map of the whole mission (nside 32, 6 h steps, 2048 points per circle)."""
    return hit_map(ScanStrategy(step_hours=6.0, samples_per_ring=2048), 32)


@pytest.mark.parametrize("nside", [16, 64, 256])
def test_low_zone_map_covers_the_low_zone_fraction_of_the_sky(coarse, nside):
    """The Galactic low zone covers low_zone_fraction of the sky to within the pixelisation:
    the coarse map's zone holds the fraction plus its ties at the quantile (|coarse - f| <=
    ties / N_coarse), and a pixel of the Galactic map takes the zone of the coarse pixel under
    its centre, so only the N_b pixels on the zone's boundary (a neighbour in the other zone)
    contribute an error, each its share of the zone's area minus 0 or 1: roughly uniform in
    [-1/2, 1/2] (variance 1/12) and independent, so |fine - coarse| <= 5 sqrt(N_b / 12) / N
    (5 sd; 0.4-0.8 sd measured at nside 16-256).  A mask of low_zone_fraction 0.5 is outside
    that tolerance.  zone_rms_map is the two rms on it."""
    f = 1 / 3
    low_coarse = zone_masks(coarse, f)["low"]
    threshold = np.quantile(coarse, 1 - f)
    assert abs(low_coarse.mean() - f) <= ((coarse == threshold).sum() + 1) / coarse.size
    low = low_zone_map(coarse, f, nside)
    assert low.dtype == bool and low.size == hp.nside2npix(nside)
    n_boundary = (low[hp.get_all_neighbours(nside, np.arange(low.size))] != low).any(axis=0).sum()
    tolerance = 5 * np.sqrt(n_boundary / 12) / low.size
    assert abs(low.mean() - low_coarse.mean()) <= tolerance
    assert abs(low_zone_map(coarse, 0.5, nside).mean() - low_coarse.mean()) > tolerance
    scale = 3.0 / pixel_side_arcmin(nside)
    assert (zone_rms_map(coarse, f, NOISE_RMS, nside, 3.0) == np.where(low, NOISE_RMS["low"], NOISE_RMS["high"]) * scale).all()


def test_the_deep_zone_sits_at_the_ecliptic_poles_in_galactic_coordinates(coarse):
    """The rotation to Galactic: healpy's Rotator puts the north ecliptic pole at (l, b) =
    (96.38, 29.81) deg (to 0.006 deg, the rounding of the two decimals and healpy's obliquity),
    the pixels of both ecliptic poles (96.38, 29.81) and (276.38, -29.81) are in the low zone of
    low_zone_map, and the full mission's Galactic hits (scan_hits, one slow horn, nside 32) have
    a 10 deg disc around each of them at > 3 x the median (5.7-7 measured: the deep regions where
    the scan circles cross).  In the ecliptic map (coord "E") the same (lon, lat) are ordinary
    sky (< 1.5 x the median): the check sees a missing rotation."""
    lon, lat = hp.vec2ang(hp.Rotator(coord=["E", "G"])([0.0, 0.0, 1.0]), lonlat=True)
    assert abs(lon[0] - NEP_GALACTIC[0]) < 0.006 and abs(lat[0] - NEP_GALACTIC[1]) < 0.006
    low = low_zone_map(coarse, 1 / 3, 64)
    for pole in (NEP_GALACTIC, SEP_GALACTIC):
        assert low[hp.ang2pix(64, *pole, lonlat=True)]
    nside = 32
    strategy = {"repointing_hours": 1.0, "spin_rpm": 1.0, "ring_phase": "random"}
    galactic = scan_hits(SLOW, strategy, nside, channel="slow", seed=SEED)
    ecliptic = scan_hits(SLOW, strategy, nside, "E", channel="slow", seed=SEED)
    for pole in (NEP_GALACTIC, SEP_GALACTIC):
        disc = hp.query_disc(nside, hp.ang2vec(*pole, lonlat=True), np.radians(10.0))
        assert galactic[disc].mean() > 3 * np.median(galactic)
        assert ecliptic[disc].mean() < 1.5 * np.median(ecliptic)


def test_channel_noise_summarises_the_map(coarse):
    """channel_noise on the full mission of one slow horn at nside 32 (every pixel observed):
    float64 rms and bool zones of the map's size, each zone's mean rms the target (1e-12), the
    hits at the map's own nside, the total the samples x weight (exact), K4 / sigma^4 the
    pool_k4 of the rms (zero for uniform noise), and a scan block missing is an error naming
    the config key."""
    nside = 32
    strategy = {"repointing_hours": 1.0, "spin_rpm": 1.0, "ring_phase": "random"}
    out = channel_noise(SLOW, strategy, coarse, NOISE_RMS, nside, channel="slow", seed=SEED, low_zone_fraction=1 / 3)
    rms, low, summary = out["rms"], out["low_zone"], out["summary"]
    assert rms.dtype == np.float64 and low.dtype == bool and rms.size == low.size == hp.nside2npix(nside)
    scale = 3.0 / pixel_side_arcmin(nside)
    for zone, mask in (("low", low), ("high", ~low)):
        assert summary["mean_rms"][zone] == rms[mask].mean()
        assert summary["mean_rms"][zone] == pytest.approx(NOISE_RMS[zone] * scale, rel=1e-12)
    assert summary["hits_nside"] == nside and summary["unobserved_pixels"] == 0
    assert summary["total_hits"] == summary["binned_samples"] * 60 == 10224 * 300 * 60
    assert summary["k4_over_sigma4"]["all"] == noise_k4(rms)[1] > 0
    assert noise_k4(np.full(100, 2e-5)) == (0.0, 0.0)
    with pytest.raises(ValueError, match=r"config key 'instrument\.slow\.scan'"):
        channel_noise(None, strategy, coarse, NOISE_RMS, nside, channel="slow", seed=SEED, low_zone_fraction=1 / 3)


def test_noise_files_refuse_another_identity_a_modified_array_and_a_truncated_file(tmp_path):
    """save_noise / load_noise: the round trip returns the same arrays, identity and summary;
    load refuses a file made for another identity, a file whose array was changed after its
    SHA-256 was taken, a truncated file and a missing one, each with the file's name and the
    ``rm`` to run in the message."""
    nside = 8
    rng = np.random.default_rng(4)
    npix = hp.nside2npix(nside)
    result = {"rms": rng.uniform(1e-5, 2e-5, npix), "low_zone": rng.random(npix) < 0.3, "summary": {"seconds": 1.0}}
    identity = {"channel": "70GHz", "nside": nside, "config_digest": "abc123"}
    path = tmp_path / "noise" / "70GHz" / "nside8.npz"
    save_noise(path, result, identity)
    back = load_noise(path, identity)
    assert (back["rms"] == result["rms"]).all() and (back["low_zone"] == result["low_zone"]).all()
    assert back["identity"] == identity and back["summary"] == {"seconds": 1.0}

    def refused(file, expected=identity):
        with pytest.raises(ValueError) as err:
            load_noise(file, expected)
        assert str(file) in str(err.value) and f"rm {file}" in str(err.value)
        return str(err.value)

    assert "expected" in refused(path, dict(identity, config_digest="other"))
    assert "expected" in refused(path, dict(identity, channel="100GHz"))
    with np.load(path) as data:
        fields = {k: data[k] for k in data.files}
    fields["rms"] = fields["rms"].copy()
    fields["rms"][3] = np.nextafter(fields["rms"][3], 1.0)  # one ulp
    modified = tmp_path / "modified.npz"
    np.savez(modified, **fields)
    assert "SHA-256" in refused(modified)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert "not a readable noise file" in refused(truncated)
    assert "not a readable noise file" in refused(tmp_path / "missing.npz")
    with pytest.raises(ValueError, match="config_digest"):
        save_noise(path, result, {"channel": "70GHz", "nside": nside})
    with pytest.raises(ValueError, match="nside 16"):
        save_noise(path, result, dict(identity, nside=16))
