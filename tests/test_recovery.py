"""The known-answer check as the workflow runs it (psng.analysis.recovery): rule simulate_powerlaw's
jobs, written and read back as Parquet, then rule powerlaw_check's fit and judgement."""

import numpy as np
import pandas as pd
import pytest

from psng.analysis.cumulant_fit import fit_inputs
from psng.analysis.recovery import judge_powerlaw, powerlaw_counts, powerlaw_job, powerlaw_recovery, simulate_powerlaw
from psng.io import read_metadata, read_patches, write_table
from psng.simulation.inputs import SimJob
from psng.theory import source_pixel_cumulant
from psng.units import flux_to_temperature_factor

from .conftest import simulate

CHECK = {"amplitude": 20.0, "alpha": 2.3}
PER_ZONE = {"high": 6, "low": 3}


@pytest.fixture(scope="module")
def null_inputs(setup100, patch):
    """C, D and the means of a gaussian set of 24 + 12 patches at 100 GHz."""
    channel, sky = setup100
    rows = pd.concat([simulate(setup100, patch, "gaussian", "gaussian", range(n), zone=z, seed=31) for z, n in (("high", 24), ("low", 12))])
    return fit_inputs(rows, sky.scales, channel, patch.pixel_rad)


def test_a_job_is_the_fit_sets_layout_on_streams_of_its_own():
    # patches 0 .. half_skies x n - 1 of one zone, half sky = patch // n (n: the fit set's
    # patches of that zone per half sky), case named by the flux limit in mJy
    assert powerlaw_job(0.7, "low", 4, 42) == SimJob("fit", "700mJy", "low", range(168), 42, "powerlaw_check")


def test_the_workflow_steps_give_the_in_memory_check(tmp_path, setup100, patch, null_inputs):
    # Rule simulate_powerlaw writes one Parquet file per flux limit and zone (psng.io.write_table);
    # rule powerlaw_check reads them (flux limits descending, zones high then low) and judges:
    # the result is that of powerlaw_recovery, which does both in memory, to the last bit.
    channel, sky = setup100
    counts = powerlaw_counts(CHECK, 1e-3, 10.0)
    files = []
    for flux in (1.0, 0.7):
        for zone, n in PER_ZONE.items():
            job = powerlaw_job(flux, zone, 2, n)
            path = tmp_path / job.case / f"{zone}.parquet"
            record = dict(sim_set=job.sim_set, channel=channel.name, case=job.case, zone=zone, patches=[0, len(job.patches)])
            write_table(simulate_powerlaw(job, channel, patch, sky, counts, 41), path, record)
            files.append(path)
    assert read_metadata(files[0])["psng.params"]["case"] == "1000mJy"
    rows = read_patches(files)
    assert list(rows.drop_duplicates(["case", "zone"]).zone) == ["high", "low", "high", "low"]
    judged = judge_powerlaw(rows, null_inputs, channel, patch, tolerance=3.0, **CHECK)
    in_memory = powerlaw_recovery(
        **CHECK, flux_limits_jy=[0.7, 1.0], half_skies=2, patches_per_zone=PER_ZONE, fit_inputs=null_inputs, channel=channel,
        patch=patch, sky=sky, seed=41, s_min_jy=1e-3, s_max_jy=10.0, tolerance=3.0,
    )  # fmt: skip
    pd.testing.assert_frame_equal(judged, in_memory, check_exact=True)
    assert set(judged.flux_limit_jy) == {0.7, 1.0} and set(judged.n_half_skies) == {2}
    # the truth of K3, K4 (eqs 30, 31: counts from 0) is the counts integral of eqs 27, 29 of
    # the simulated counts (from s_min = 1 mJy) to (s_min / S_lim)^(4 - alpha) < 2e-5
    g = flux_to_temperature_factor(channel.frequency_ghz)
    truth = judged[(judged.estimator == "gaussian_total") & (judged.source == "mhwf")].set_index(["flux_limit_jy", "quantity"]).truth
    for flux in (0.7, 1.0):
        for m in (3, 4):
            integral = source_pixel_cumulant(m, counts, flux, g, patch.pixel_area_sr)
            assert truth[flux, f"k{m}"] == pytest.approx(integral, rel=2e-5)
        assert (truth[flux, "alpha"], truth[flux, "a"]) == (2.3, 20.0)
    assert np.isfinite(judged.offset_in_errors).all()


def test_alpha_of_the_mean_cumulants_is_unbiased_where_the_mean_alpha_is_not():
    """judge_pooled_powerlaw: eqs 32-34 applied to the mean K3, K4 over half skies.  400 synthetic
    runs of 50 half skies, each half sky's K3, K4 the power law's (eqs 30-31, A = 20, alpha = 2.3,
    1 Jy, 70 GHz) times 1 + Gaussian errors of 9 % and 12 % with correlation 0.8 (the 70 GHz MHWF
    scatter).  Alpha of the means is biased at second order only: measured -0.007 (+- 0.0024 over
    the runs), 0.15 of its own error 0.047, required under 0.25 of it (a shift that barely moves
    the check's false-failure rate); its jackknife error agrees with its scatter over the runs to
    15 % (an rms from 400 runs scatters by 3.5 %).  The mean of the half skies' alphas, which it
    replaces in `snakemake verify`, is off by -0.047 (+- 0.0025), 0.93 of its own scatter over runs,
    required above 0.6 of it: a correct chain would fail a 4-error check far more often than
    Student's t says.  With the flux limit taken as 2 Jy (a wrong input), alpha of the means fails
    by more than 10 errors in every run."""
    from psng.analysis.recovery import judge_pooled_powerlaw
    from psng.theory import powerlaw_from_cumulants, powerlaw_k3, powerlaw_k4

    g, area = flux_to_temperature_factor(70.0), (3.0 / 60 * np.pi / 180) ** 2
    k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, g, area), powerlaw_k4(20.0, 2.3, 1.0, g, area)
    rng = np.random.default_rng(8)
    cov = np.array([[0.09**2, 0.8 * 0.09 * 0.12], [0.8 * 0.09 * 0.12, 0.12**2]])
    pooled, errors, mean_alpha, wrong = [], [], [], []
    for _ in range(400):
        e = rng.multivariate_normal([0.0, 0.0], cov, size=50)
        per_half = pd.DataFrame(
            {"estimator": "noise_only", "flux_limit_jy": 1.0, "k3": k3 * (1 + e[:, 0]), "k4": k4 * (1 + e[:, 1])}
        ).assign(k3_ps=k3, k4_ps=k4)
        out = judge_pooled_powerlaw(per_half, {1.0: {"alpha": 2.3, "a": 20.0}}, 4.0, g, area).set_index(["quantity", "source"])
        pooled.append(out.loc[("alpha", "mhwf_of_means"), "mean"])
        errors.append(out.loc[("alpha", "mhwf_of_means"), "error_of_mean"])
        mean_alpha.append(np.mean(powerlaw_from_cumulants(per_half["k3"], per_half["k4"], 1.0, g, area)[0]))
        told_2jy = per_half.assign(flux_limit_jy=2.0)  # sources cut at 1 Jy, the equations told 2 Jy
        bad = judge_pooled_powerlaw(told_2jy, {2.0: {"alpha": 2.3, "a": 20.0}}, 4.0, g, area).set_index(["quantity", "source"])
        wrong.append(bad.loc[("alpha", "mhwf_of_means"), "offset_in_errors"])
    pooled, mean_alpha = np.array(pooled), np.array(mean_alpha)
    assert abs(pooled.mean() - 2.3) < 0.25 * np.mean(errors), (pooled.mean(), np.mean(errors))
    assert np.mean(errors) == pytest.approx(pooled.std(ddof=1), rel=0.15)
    assert abs(mean_alpha.mean() - 2.3) > 0.6 * mean_alpha.std(ddof=1), (mean_alpha.mean(), mean_alpha.std(ddof=1))
    assert np.all(np.abs(wrong) > 10), np.min(np.abs(wrong))


def test_the_common_offsets_enter_the_error_of_the_mean_of_the_half_skies_alphas():
    """judge_recovery with with_law_offset_errors: the subtracted gaussian-set mean is one draw common
    to every half sky, so its error does not average down over half skies and belongs in the error
    of the mean of the half skies' alphas and As (eqs 32-34 at the mean K3, K4,
    law_offset_errors).  400 synthetic runs of 50 half skies (the power law of A = 20, alpha = 2.3
    at 70 GHz, 1 Jy; each half sky's K3, K4 with 2 % independent Gaussian errors; in each run
    every K3 moved by one common draw of 3 %, the stated k3_offset_error): the pulls
    (mean - truth) / error_of_mean of alpha and A then scatter with an rms of 1, required within
    15 % (an rms from 400 runs scatters by 3.5 %, and the 2 % errors keep eqs 32-34's
    nonlinearity far below that).  Without the offset errors (the rows before this check existed,
    a deliberately wrong error), the same pulls scatter by 8 (alpha) and 6 (A), required above 5."""
    from psng.analysis.recovery import judge_recovery, with_law_offset_errors
    from psng.theory import powerlaw_from_cumulants, powerlaw_k3, powerlaw_k4

    g, area = flux_to_temperature_factor(70.0), (3.0 / 60 * np.pi / 180) ** 2
    k3, k4 = powerlaw_k3(20.0, 2.3, 1.0, g, area), powerlaw_k4(20.0, 2.3, 1.0, g, area)
    truth = {1.0: {"alpha": 2.3, "a": 20.0}}
    rng = np.random.default_rng(11)
    pulls, naive = {"alpha": [], "a": []}, {"alpha": [], "a": []}
    for _ in range(400):
        common = 0.03 * rng.standard_normal()
        e = 0.02 * rng.standard_normal((50, 2))
        k3s, k4s = k3 * (1 + common + e[:, 0]), k4 * (1 + e[:, 1])
        alpha, a, _ = powerlaw_from_cumulants(k3s, k4s, 1.0, g, area)
        per_half = pd.DataFrame(
            dict(
                estimator="noise_only", flux_limit_jy=1.0, k3=k3s, k4=k4s, alpha=alpha, a=a, k3_offset_error=0.03 * k3, k4_offset_error=0.0
            )
        ).assign(k3_ps=k3, k4_ps=k4, alpha_ps=2.3, a_ps=20.0)
        judged = judge_recovery(with_law_offset_errors(per_half, g, area), truth, 4.0).set_index(["quantity", "source"])
        plain = judge_recovery(per_half.drop(columns=["k3_offset_error", "k4_offset_error"]), truth, 4.0).set_index(["quantity", "source"])
        for q in pulls:
            pulls[q].append(judged.loc[(q, "mhwf"), "offset_in_errors"])
            naive[q].append(plain.loc[(q, "mhwf"), "offset_in_errors"])
    for q in pulls:
        assert np.all(np.isfinite(pulls[q])), q
        assert np.std(pulls[q], ddof=1) == pytest.approx(1.0, rel=0.15), (q, np.std(pulls[q], ddof=1))
        assert np.std(naive[q], ddof=1) > 5, (q, np.std(naive[q], ddof=1))
