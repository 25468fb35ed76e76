"""The full-sky Monte Carlo (psng.sphere.regions, psng.sphere.montecarlo, psng.sphere.tables).

The sky maps here are small (nside 64-128) with a wide made-up beam (FWHM 60-90') so that the
beam is resolved well inside lmax = 3 nside - 1, as the real channels are at nside 1024: the
relations checked do not depend on the resolution.
"""

from __future__ import annotations

import numpy as np
import pytest

from psng.analysis.verify import within
from psng.filters.statistics import from_moments
from psng.sky.counts import power_law
from psng.sky.instrument import Channel
from psng.sphere.filters import SphereKernel, map_window, synthesis
from psng.sphere.healpix import gaussian_alm, lmax_of
from psng.sphere.montecarlo import SPHERE_SCHEMA, SourceProfiles, SphereSky, filter_columns, profile_radius, simulate_sky
from psng.sphere.regions import Regions, region_statistics
from psng.sphere.sources import point_source_alm, uniform_directions
from psng.units import flux_to_temperature_factor

NSIDE = 128
FWHM = 76.0  # arcmin: sigma lmax = 3.6 at nside 128, as the 100 GHz beam at nside 1024 (b_l at lmax 1.5e-3)


def test_regions_partition_the_kept_sky_into_equal_superpixels():
    """At b_min = 30 deg, 80 of the 192 nside-4 superpixels lie wholly at |b| >= 30 deg (a
    count of the HEALPix grid: 40 per hemisphere, the polar caps and the rings above 30 deg),
    each of (nside / 4)^2 pixels, all at |b| >= 30; the kept sky is the |b| >= 30 deg half of the
    pixels (to the pixels whose centres straddle the cut: 1 / nside)."""
    import healpy as hp

    regions = Regions.build(NSIDE, 30.0, 4)
    assert regions.n_regions == 80
    assert regions.region_pixels == (NSIDE // 4) ** 2
    side = regions.region_pixels
    inside = regions.order[: regions.n_regions * side]
    b = 90.0 - np.degrees(hp.pix2ang(NSIDE, regions.order)[0])
    assert np.all(np.abs(b) >= 30.0 - 1e-9)  # the ring at z = 1/2 exactly, to rounding
    assert np.unique(regions.order).size == regions.n_kept
    parents = hp.ring2nest(NSIDE, inside) >> (2 * int(np.log2(NSIDE // 4)))
    assert np.array_equal(parents.reshape(regions.n_regions, side), np.repeat(regions.superpixels, side).reshape(regions.n_regions, side))
    assert abs(regions.kept_fraction - 0.5) < 1.0 / NSIDE
    # a wrong cut is seen: at b_min = 10 deg more superpixels are whole, and a 40 deg cut keeps less sky
    assert Regions.build(NSIDE, 10.0, 4).n_regions > 80
    assert Regions.build(NSIDE, 40.0, 4).kept_fraction < 0.45


@pytest.mark.parametrize("b_min", [30.0, 0.0, 60.0])
def test_the_kept_rings_synthesis_is_the_full_synthesis_at_the_kept_pixels(b_min):
    # The Monte Carlo synthesises its filtered maps on the kept sky's rings alone
    # (Regions.kept_rings, synthesis(rings=)).  At every kept pixel that must be the full-sky
    # synthesis: the same sum per ring, so equal to rounding (1e-13 of the map's rms: ducc0
    # blocks the rings differently, 2e-16 measured).  The rings are exactly those holding kept
    # pixels, and a position map shifted by one pixel fails (the check has teeth).
    import healpy as hp

    regions = Regions.build(NSIDE, b_min, 4)
    rings, position = regions.kept_rings
    lmax = lmax_of(NSIDE)
    alm = gaussian_alm(np.random.default_rng(3), 1.0 / np.arange(1, lmax + 2) ** 2, lmax)
    full = regions.kept(synthesis(alm, NSIDE, lmax))
    part = synthesis(alm, NSIDE, lmax, rings=rings)
    rms = full.std()
    assert np.max(np.abs(part[position] - full)) < 1e-13 * rms
    assert np.max(np.abs(part[(position + 1) % part.size] - full)) > 1e-2 * rms
    assert np.array_equal(rings, np.unique(hp.pix2ring(NSIDE, regions.order.astype(np.int64))) - 1)  # healpy counts rings from 1
    z = hp.pix2vec(NSIDE, np.arange(12 * NSIDE**2))[2]
    assert part.size == np.count_nonzero(np.abs(z) >= np.sin(np.radians(b_min)))  # whole rings: |b| is constant on a ring
    assert position.size == regions.n_kept and np.unique(position).size == position.size


def test_region_statistics_are_the_moments_of_each_region():
    """Each region's k2, k3, k4, skewness, kurtosis equal numpy's central moments of its pixels
    (and the kept sky's of all of them), to rounding (1e-10 relative: the same float64 sums in
    another order)."""
    regions = Regions.build(64, 30.0, 4)
    rng = np.random.default_rng(3)
    sky = rng.gamma(2.0, size=12 * 64 * 64)  # skewed: k3, k4 far from 0
    kept = regions.kept(sky)
    stats = region_statistics(kept, regions)
    side = regions.region_pixels
    for i in (0, 17, regions.n_regions - 1):
        x = kept[i * side : (i + 1) * side]
        c = x - x.mean()
        expected = from_moments(np.array([np.mean(c**2), np.mean(c**3), np.mean(c**4)]))
        np.testing.assert_allclose(stats[i], expected, rtol=1e-10)
    c = kept - kept.mean()
    np.testing.assert_allclose(stats[-1], from_moments(np.array([np.mean(c**2), np.mean(c**3), np.mean(c**4)])), rtol=1e-10)
    # not the moments of a neighbouring region
    assert not np.allclose(stats[0], stats[1], rtol=1e-3)


def test_bright_sources_profiles_equal_the_harmonic_synthesis():
    """A source added where it is, g S K(theta) with K the profile of k_l = f_l W_l, is the
    band-limited field f_l W_l g S Y*_lm(n_0) synthesised at the pixel centres: the same sum,
    evaluated in real space within profile_radius (which leaves < 1e-7 of int K^2 out) and
    interpolated on the profile's grid; agreement to 1e-5 of the peak.  The profile of another
    kernel (the pixel window left out) does not agree."""
    import healpy as hp

    regions = Regions.build(NSIDE, 30.0, 4)
    lmax = lmax_of(NSIDE)
    from psng.sphere.windows import pixel_window

    window = map_window(FWHM, lmax, pixel_window(NSIDE, n_sample=512))
    kernel = SphereKernel.mhw(1, 27.0, window)  # R / gamma 0.83, as the 100 GHz MHW1
    rng = np.random.default_rng(5)
    theta, phi = uniform_directions(rng, 40)
    amp = rng.uniform(0.5, 2.0, size=40)
    profiles = SourceProfiles([kernel, SphereKernel.mhw(1, 27.0, map_window(FWHM, lmax))], regions, theta, phi)
    local = profiles.field(0, 0, 40, amp)
    harmonic = regions.kept(synthesis(hp.almxfl(point_source_alm(theta, phi, amp, lmax), kernel.k_l), NSIDE, lmax))
    scale = np.abs(harmonic).max()
    assert np.max(np.abs(local - harmonic)) < 1e-5 * scale
    wrong = profiles.field(1, 0, 40, amp)
    assert np.max(np.abs(wrong - harmonic)) > 1e-3 * scale
    # the blocked sum (memory): blocks of a few sources, and a block smaller than one source, give
    # the one-block map to rounding (1e-12 of the peak: float64 sums in another order), and out=
    # adds in place
    assert profiles.pairs < SourceProfiles.BLOCK_PAIRS  # the map above was one block
    for block in (profiles.pairs // 7, 1):
        profiles.BLOCK_PAIRS = block
        assert np.max(np.abs(profiles.field(0, 0, 40, amp) - local)) < 1e-12 * scale
    base = np.ones(regions.n_kept)
    assert profiles.field(0, 0, 40, amp, out=base) is base
    assert np.max(np.abs(base - 1.0 - local)) < 1e-12 * scale
    with pytest.raises(ValueError, match="amplitudes"):
        profiles.field(0, 0, 40, amp[:39])
    assert profile_radius(kernel) < np.pi / 4


def _job(counts, foregrounds=None, name="ch", noise_rms=2e-5, nside=NSIDE, fwhm=FWHM, offsets=(0.0,), cmb=1e-9):
    lmax = lmax_of(nside)
    cl = np.zeros(lmax + 1)
    ell = np.arange(2, lmax + 1)
    cl[2:] = cmb / (ell * (ell + 1.0))  # a flat-ish D_l: the CMB's role, not its shape, matters here
    window = map_window(fwhm, lmax)
    regions = Regions.build(nside, 30.0, 4)
    scales = {"mhw1": 25.0, "mhw2": 30.0, "mhw3": 35.0}
    return SphereSky(
        channel=Channel(name, 100.0, fwhm),
        nside=nside,
        cl=cl,
        pixel_window=None,
        rms=np.full(12 * nside * nside, noise_rms),
        regions=regions,
        columns=filter_columns(scales, offsets, window),
        counts=counts,
        flux_limits_jy=(0.5, 1.0),
        foregrounds=foregrounds,
        iterations=1,
    )


@pytest.fixture(scope="module")
def powerlaw_skies():
    """Six skies of an exact power law A = 20 Jy^1.3 sr^-1, alpha = 2.3 from 0.1 to 10 Jy
    (0.1 to 0.5 Jy in the harmonic path, 0.5 to 1 Jy as profiles).  The CMB and noise are
    scaled down (D_l ~ 1.6e-15, noise 1e-8 per 27' pixel) so that through the 76' beam of nside
    128 the sources still dominate the fit's errors, as they do through the real beams at
    nside 1024."""
    counts = power_law(20.0, 2.3, 0.1, 10.0)
    job = _job(counts, noise_rms=1e-8, cmb=1e-14)
    import pyarrow as pa

    return counts, job, pa.concat_tables([simulate_sky(job, 11, k) for k in range(6)]).to_pandas()


def test_sources_component_matches_eq14_on_the_sphere(powerlaw_skies):
    """The sources' filtered K3, K4 over the kept sky, averaged over skies, equal
    (int_0^S_lim S^m dn/dS) g^m int K^m dOmega (the sphere's eq. 14) within 3 errors of the
    mean (the rms over the 6 skies / sqrt(6): a 0.3 % false failure per cell, 12 cells), at
    both flux limits (one with the harmonic path alone, one with bright sources as profiles);
    the same check with the design 20 % off fails, and a NaN mean fails."""
    counts, job, rows = powerlaw_skies
    g = float(flux_to_temperature_factor(100.0))
    src = rows[(rows["component"] == "sources") & (rows["region"] == -1)]
    kernels = {c.filter: c.kernel for c in job.columns}
    for (s_lim, filt), cell in src.groupby(["flux_limit_jy", "filter"]):
        for m in (3, 4):
            x = cell[f"k{m}"].to_numpy()
            truth = counts.moment(float(m), s_lim) * g**m * kernels[filt].cumulant_factor(m)
            err = x.std(ddof=1) / np.sqrt(x.size)
            assert within(x.mean(), truth, err, 3.0), (s_lim, filt, m, x.mean() / truth, err / truth)
            assert not within(x.mean(), 1.2 * truth, err, 3.0), (s_lim, filt, m, "a 20 % design error passes")
    assert not within(float("nan"), 1.0, 0.1, 3.0)


def test_the_gaussian_case_is_gaussian_and_cases_share_the_sky(powerlaw_skies):
    """The gaussian case (CMB + noise) has the kurtosis 3 and skewness 0 of a Gaussian field over
    the kept sky to within 5 errors of the mean over regions (its regions' rms / sqrt(regions));
    its total is its cmb + noise (the same maps); the lowest flux limit's total less its sources
    is the nosources total (the cases share the sky: identical k2 where no foreground is)."""
    _, _, rows = powerlaw_skies
    reg = rows[(rows["region"] >= 0) & (rows["case"] == "gaussian") & (rows["component"] == "total")]
    for stat, expected in (("skewness", 0.0), ("kurtosis", 3.0)):
        x = reg[stat].to_numpy()
        assert abs(x.mean() - expected) < 5 * x.std(ddof=1) / np.sqrt(x.size), stat
    whole = rows[rows["region"] == -1]
    g = whole[(whole["case"] == "gaussian")].pivot_table(index=["sky", "filter"], columns="component", values="k2")
    # k2 of the sum = k2(cmb) + k2(noise) + 2 cov: the two are independent, so within a few 1e-3
    assert np.allclose(g["total"], g["cmb"] + g["noise"], rtol=2e-2, atol=0)  # atol=0: k2 here is ~3e-17, far below the default 1e-8
    nos = whole[(whole["case"] == "nosources") & (whole["component"] == "total")].set_index(["sky", "filter"])["k2"]
    assert np.allclose(nos.sort_index(), g["total"].sort_index(), rtol=0, atol=0)


def test_a_sky_is_reproducible_and_the_cmb_is_one_sky_for_every_channel():
    """The same seed and sky give bit-identical rows, on one thread or two; two channels of the
    same beam see the same CMB (identical cmb rows) and their own noise (different noise rows)."""
    counts = power_law(20.0, 2.3, 0.3, 10.0)
    a = simulate_sky(_job(counts, name="ch1", nside=64, fwhm=90.0), 7, 0)
    b = simulate_sky(_job(counts, name="ch1", nside=64, fwhm=90.0), 7, 0)
    assert a.equals(b)
    threaded = _job(counts, name="ch1", nside=64, fwhm=90.0)
    threaded.nthreads = 2
    assert simulate_sky(threaded, 7, 0).equals(a)  # the same bits on 2 threads (a Slurm job's cores)
    assert a.schema.remove_metadata() == SPHERE_SCHEMA
    c = simulate_sky(_job(counts, name="ch2", nside=64, fwhm=90.0), 7, 0).to_pandas()
    a = a.to_pandas()
    for component, same in (("cmb", True), ("noise", False)):
        x = a[a["component"] == component]["k2"].to_numpy()
        y = c[c["component"] == component]["k2"].to_numpy()
        assert np.array_equal(x, y) == same, component


def test_the_fit_on_the_sphere_recovers_the_power_law_cumulants(powerlaw_skies):
    """Table 3 on the sphere (psng.sphere.tables.cumulant_table): the GLS K3, K4 of eqs 24-25 over
    the kept sky, against the design A_p^(m-1) int K^m dOmega, averaged over the 6 skies, equal
    the truth A_p^(1-m) g^m int_0^S_lim S^m dn/dS within 3 errors of the mean (rms over skies /
    sqrt(6)) at both flux limits and with both estimators; a truth 20 % off is rejected at 1 Jy
    (where the error of the mean is smallest beside the signal)."""
    from psng.sphere.tables import cumulant_table, powerlaw_table

    counts, job, rows = powerlaw_skies
    kernels = {(c.filter, c.scale_arcmin): c.kernel for c in job.columns}
    per_sky = cumulant_table(rows, kernels, counts, 100.0, 3.0).assign(channel="ch")
    assert set(per_sky["estimator"]) == {"gaussian_total", "noise_only"}
    summary = powerlaw_table(per_sky)
    assert len(summary) == 4 and (summary["skies"] == 6).all()
    for _, row in summary.iterrows():
        for m in (3, 4):
            mean, err, truth = row[f"k{m}_mean"], row[f"k{m}_error_of_mean"], row[f"k{m}_true"]
            assert within(mean, truth, err, 3.0), (row["estimator"], row["flux_limit_jy"], m, mean / truth, err / truth)
    one = summary[(summary["flux_limit_jy"] == 1.0) & (summary["estimator"] == "gaussian_total")].iloc[0]
    assert not within(one["k3_mean"], 1.2 * one["k3_true"], one["k3_error_of_mean"], 3.0)


def test_the_spheres_table5_excludes_and_counts_the_skies_eqs_32_34_cannot_solve():
    """Table 5 on the sphere (psng.sphere.tables.powerlaw_table) as the flat one: a sky whose K3 <= 0
    (or K4 <= 0, or c >= 1) has NaN alpha and A (psng.theory.powerlaw_from_cumulants), is left out
    of their mean and counted (n_defined, n_excluded, excluded_half_skies "sky:reason", the columns
    of the flat Table 5).  Three skies of the exact power law A = 20, alpha = 2.3 at 100 GHz, 1 Jy,
    and a fourth with K3 = -1e-20 (eqs 32-34 evaluated there give a finite alpha just below 5,
    which a plain mean would take in): alpha's mean is the three skies' 2.3 (to rounding, 1e-12)."""
    import pandas as pd

    from psng.sphere.tables import powerlaw_table
    from psng.theory import powerlaw_from_cumulants, powerlaw_k3, powerlaw_k4

    g, area = float(flux_to_temperature_factor(100.0)), (3.0 / 60 * np.pi / 180) ** 2
    k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, g, area), powerlaw_k4(20.0, 2.3, 1.0, g, area)
    k3s = np.array([k3, k3, k3, -1e-20])
    law = powerlaw_from_cumulants(k3s, np.full(4, k4), 1.0, g, area)
    per_sky = pd.DataFrame(dict(channel="ch", estimator="gaussian_total", flux_limit_jy=1.0, sky=range(4), k3=k3s, k4=k4))
    per_sky = per_sky.assign(alpha=law.alpha, amplitude=law.amplitude, excluded=law.reason)
    per_sky = per_sky.assign(k3_true=k3, k4_true=k4, k3_error=1e-15, k4_error=1e-18)
    row = powerlaw_table(per_sky).iloc[0]
    assert row["skies"] == 4 and row["n_defined"] == 3 and row["n_excluded"] == 1 and row["excluded_half_skies"] == "3:k3<=0"
    assert row["alpha_mean"] == pytest.approx(2.3, rel=1e-12) and row["amplitude_mean"] == pytest.approx(20.0, rel=1e-10)
    assert row["alpha_rms"] == pytest.approx(0.0, abs=1e-9) and np.isfinite(row["k3_mean"])


def test_table1_on_the_sphere_has_the_null_size_and_detects_bright_sources(powerlaw_skies):
    """Table 1 on the sphere (psng.sphere.tables.power_table): without foregrounds the nosources
    case is the gaussian sky itself, so its power is the share of the null above its own 95 %
    quantile (at most 5 % + 1 / n); the 1 Jy sources (a kurtosis of the kept sky well above 3 in
    every sky) are detected far more often; every power is in [0, 1] with its interval around it."""
    from psng.sphere.tables import power_table

    _, _, rows = powerlaw_skies
    table = power_table(rows, 0.05, 0.68, "wilson", "nearest", 0.945)
    assert set(table["case"]) == {"nosources", "500mJy", "1000mJy"}
    nos = table[table["case"] == "nosources"]
    assert (nos["power"] <= 0.05 + 1.0 / nos["n_regions"]).all()
    kurt = table[(table["case"] == "1000mJy") & (table["statistic"] == "kurtosis")]
    assert (kurt["power"] > 0.3).all(), kurt[["filter", "power"]]
    assert ((table["power_lo"] <= table["power"]) & (table["power"] <= table["power_hi"])).all()
    assert (table["regions_per_sky"] == 80).all()
