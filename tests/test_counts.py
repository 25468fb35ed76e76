"""Source-count models and Poisson source maps (eqs 27 and 29)."""

import numpy as np
import pandas as pd
import pytest
from scipy import integrate

from psng.filters.statistics import cumulants, from_moments
from psng.flatsky import FlatPatch
from psng.seeds import stream
from psng.sky.counts import from_table, power_law
from psng.sky.sources import draw_point_sources
from psng.theory import source_pixel_cumulant
from psng.units import flux_to_temperature_factor

from .conftest import REPO, sem

TABLE70 = REPO / "data/source_counts/dezotti2005/radio_counts_70GHz.txt"


def test_table_reads_log_s25_dnds():
    # The De Zotti table's node at log S = 0 holds log10(S^2.5 dn/dS) = 1.511 (Total column).
    counts = from_table(TABLE70, 1e-3, 10.0)
    assert counts.dnds(1.0) == pytest.approx(10**1.511, rel=1e-12)
    assert counts.dnds(0.01) == pytest.approx(10**0.477 / 0.01**2.5, rel=1e-12)


@pytest.mark.parametrize("p", [0.0, 1.0, 3.0, 4.0])
def test_exact_moments_match_quadrature(p):
    # The piecewise power-law moments are exact; quadrature of dn/dS agrees to 1e-8.
    counts = from_table(TABLE70, 1e-3, 10.0)
    edges = np.append(counts.s_nodes_jy[counts.s_nodes_jy < 0.7], 0.7)
    pieces = [integrate.quad(lambda s: s**p * counts.dnds(s), a, b, epsrel=1e-12)[0] for a, b in zip(edges[:-1], edges[1:], strict=True)]
    assert counts.moment(p, 0.7) == pytest.approx(sum(pieces), rel=1e-8)


def test_sampled_fluxes_follow_the_counts():
    # The sampler inverts the exact CDF: the fraction of sources above S matches
    # N(>S)/N to the binomial error of 200k draws (4 sigma).
    counts = power_law(20.0, 2.3, 1e-3, 10.0)
    rng = np.random.default_rng(5)
    area = 2e5 / counts.moment(0.0)
    flux = counts.sample(rng, area)
    for s in (3e-3, 0.03, 0.3, 3.0):
        expect = counts.moment(0.0) - counts.moment(0.0, s)
        frac, p = np.mean(flux > s), expect / counts.moment(0.0)
        assert abs(frac - p) < 4 * np.sqrt(p * (1 - p) / flux.size)


def test_source_maps_number_and_pixel_cumulants_match_eqs_27_29():
    # Source-only pixel maps (De Zotti counts, 70 GHz, S_lim = 0.5 Jy): the mean number of
    # sources, K3 and K4 over 300 patches against the counts integrals (eqs 27, 29).
    # Tolerance: 4 standard errors of the Monte Carlo mean (K4 is heavy-tailed, set by
    # the few brightest sources per patch).
    patch = FlatPatch()
    counts = from_table(TABLE70, 1e-3, 10.0)
    g = flux_to_temperature_factor(70.0)
    n, k = [], []
    for i in range(300):
        src = draw_point_sources(stream(1, "test", "70GHz", "sources", "high", i), counts, patch).below(0.5)
        n.append(src.flux_jy.size)
        k.append(cumulants(src.pixel_map(patch, 70.0)))
    k = np.array(k)
    expected_n = counts.expected_number(patch.area_sr, 0.5)
    assert abs(np.mean(n) - expected_n) < 4 * np.sqrt(expected_n / len(n))
    for m, col in ((3, 1), (4, 2)):
        expected = source_pixel_cumulant(m, counts, 0.5, g, patch.pixel_area_sr)
        assert abs(k[:, col].mean() - expected) < 4 * sem(k[:, col]), (m, k[:, col].mean() / expected)


def test_bad_table_range_names_the_value():
    with pytest.raises(ValueError, match="s_max_jy=1000"):
        from_table(TABLE70, 1e-3, 1000.0)


# --- the source-only Monte Carlo of rules counts_check and table4 (psng.analysis.validation) ---

PAPER = REPO / "data" / "paper"


def _source_rows(models, channel, patch, half_skies=3, per_half=4, fluxes=(0.1, 1.0, 0.5)):
    from psng.analysis.validation import simulate_source_counts

    return pd.concat(
        [simulate_source_counts(c, name, channel, patch, 3, half_skies, per_half, fluxes) for name, c in models.items()],
        ignore_index=True,
    )


@pytest.fixture(scope="module")
def source_setup():
    from psng.sky.instrument import Channel

    channel = Channel("70GHz", 70.0, 14.0)
    patch = FlatPatch(64, 3.0)
    models = {"dezotti": from_table(TABLE70, 1e-3, 10.0), "steep": power_law(20.0, 2.3, 1e-3, 10.0)}
    return channel, patch, models, _source_rows(models, channel, patch)


def test_source_counts_rows_are_the_counts_check_streams(source_setup):
    # One row per patch and flux limit (ascending), half sky = patch // patches per half sky,
    # and each value the pixel K3, K4 of the patch drawn from stream (seed, "counts_check",
    # channel, "sources", model, patch): the patches counts_check and Table 4 always used.
    channel, patch, models, rows = source_setup
    one = rows[rows.model == "steep"]
    assert list(one.columns) == ["model", "channel", "patch", "half_sky", "flux_limit_jy", "k3", "k4"]
    assert len(one) == 12 * 3 and list(one.flux_limit_jy[:3]) == [0.1, 0.5, 1.0]
    assert (one.half_sky == one.patch // 4).all() and one.patch.max() == 11
    src = draw_point_sources(stream(3, "counts_check", "70GHz", "sources", "steep", 7), models["steep"], patch)
    expect = from_moments(src.below(0.5).pixel_moments(patch, 70.0))[[1, 2]]
    got = one[(one.patch == 7) & (one.flux_limit_jy == 0.5)][["k3", "k4"]].to_numpy()[0]
    assert np.array_equal(got, expect)  # bit for bit
    # and, to rounding, the cumulants of the dense pixel map
    np.testing.assert_allclose(got, cumulants(src.below(0.5).pixel_map(patch, 70.0))[[1, 2]], rtol=1e-12)


def test_counts_model_check_is_the_mean_over_patches_beside_eqs_27_29_and_the_paper(source_setup):
    # counts_check: mean and standard error of K3, K4 over every patch, in the patch order,
    # exactly as numpy gives them; the integrals of eqs 27 and 29; and the paper's K_ps at
    # 70 GHz, 1 Jy: 4.45e-13 / 0.97e-15 (Table 3, De Zotti counts) and 8.6e-13 / 1.8e-15
    # (Table 4, Toffolatti counts).
    from psng.analysis.validation import counts_model_check
    from psng.sky.counts_calibration import read_paper_cumulants

    channel, patch, models, rows = source_setup
    paper = {
        "paper_table3": read_paper_cumulants(PAPER / "table3_cumulant_fit.csv", 70.0),
        "paper_table4": read_paper_cumulants(PAPER / "table4_toffolatti_cumulants.csv", 70.0),
    }
    out = counts_model_check(rows, models, channel, patch, [1.0, 0.5], paper)
    assert list(out.model) == ["dezotti", "dezotti", "steep", "steep"] and list(out.flux_limit_jy) == [1.0, 0.5, 1.0, 0.5]
    row = out.iloc[2]  # steep, 1 Jy
    k3 = rows[(rows.model == "steep") & (rows.flux_limit_jy == 1.0)].sort_values("patch").k3.to_numpy()
    assert row.n_patches == 12 and row.k3_sim_mean == k3.mean() and row.k3_sim_sem == k3.std(ddof=1) / np.sqrt(12)
    g = flux_to_temperature_factor(70.0)
    assert row.k3_integral == source_pixel_cumulant(3, models["steep"], 1.0, g, patch.pixel_area_sr)
    assert (row.k3_paper_table3, row.k4_paper_table3) == (4.45e-13, 0.97e-15)
    assert (row.k3_paper_table4, row.k4_paper_table4) == (8.6e-13, 1.8e-15)
    # the Monte Carlo agrees with eq. 27 (4 standard errors; a steep power law, 12 small patches)
    assert abs(row.k3_sim_mean - row.k3_integral) < 4 * row.k3_sim_sem


def test_a_flux_limit_not_simulated_is_refused(source_setup):
    from psng.analysis.validation import counts_model_check

    channel, patch, models, rows = source_setup
    with pytest.raises(ValueError, match="flux limit 0.3 Jy"):
        counts_model_check(rows, models, channel, patch, [0.3], {})


def test_table4_is_mean_and_rms_over_half_skies_of_contiguous_patch_means(source_setup):
    # Table 4: each half sky's K_ps is the mean over its patches (patches h*n ... h*n + n-1),
    # then mean and rms (ddof=1) over the half skies; the paper columns are Table 3's and
    # Table 4's K_ps of the channel (70 GHz, 0.5 Jy: 1.12e-13 De Zotti, 2.60e-13 Toffolatti).
    from psng.analysis.validation import source_only_half_skies, table4_counts_models

    channel, patch, models, rows = source_setup
    half = source_only_half_skies(rows, list(models), [1.0, 0.5])
    assert len(half) == 2 * 3 * 2 and list(half.flux_limit_jy[:2]) == [0.5, 1.0]
    k3 = rows[(rows.model == "dezotti") & (rows.flux_limit_jy == 0.5)].sort_values("patch").k3.to_numpy()
    per_half = [k3[h * 4 : (h + 1) * 4].mean() for h in range(3)]
    got = half[(half.model == "dezotti") & (half.flux_limit_jy == 0.5)].k3_ps.to_list()
    assert got == per_half  # bit for bit
    paper3 = pd.read_csv(PAPER / "table3_cumulant_fit.csv", comment="#")
    paper4 = pd.read_csv(PAPER / "table4_toffolatti_cumulants.csv", comment="#")
    table = table4_counts_models(half, channel, paper3, paper4)
    row = table[(table.model == "dezotti") & (table.flux_limit_jy == 0.5)].iloc[0]
    assert row.channel == "70GHz"
    assert row.k3_ps_mean == pytest.approx(np.mean(per_half), rel=1e-14)
    assert row.k3_ps_rms == pytest.approx(np.std(per_half, ddof=1), rel=1e-12)
    assert (row.k3_paper_dezotti, row.k3_paper_toffolatti) == (1.12e-13, 2.60e-13)


def test_model_separation_is_the_difference_in_half_sky_rms():
    # |K_a - K_b| / sigma, sigma the rms over half skies of the MHWF estimate (Table 3's rows
    # of one estimator); NaN where the estimate lacks the flux limit.
    from psng.analysis.validation import model_separation

    table = pd.DataFrame(
        dict(
            model=["a", "a", "b", "b"],
            channel="70GHz",
            flux_limit_jy=[0.5, 1.0, 0.5, 1.0],
            k3_ps_mean=[1.0, 4.0, 2.0, 10.0],
            k4_ps_mean=[0.0, 1.0, 0.0, 3.0],
        )
    )
    estimates = pd.DataFrame(dict(flux_limit_jy=[1.0, 1.0, 1.0], k3=[1.0, 2.0, 3.0], k4=[0.0, 0.5, 1.0]))
    out = model_separation(table, estimates, ["a", "b"], [1.0, 0.5]).set_index("flux_limit_jy")
    assert list(out.index) == [0.5, 1.0] and (out.model_a == "a").all() and (out.model_b == "b").all()
    assert out.loc[1.0, "k3_sigma_half_sky"] == 1.0 and out.loc[1.0, "k3_separation"] == 6.0
    assert out.loc[1.0, "k4_separation"] == pytest.approx(4.0)
    assert np.isnan(out.loc[0.5, "k3_separation"])
