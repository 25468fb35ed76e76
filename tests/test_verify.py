"""Checks that can fail the run (psng.analysis.verify, `snakemake verify`): pulls against their
tolerance, NaN as failure, the false-failure rates, and the verify script failing on a biased input."""

import runpy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from psng.analysis.verify import cell_false_failure, check_rates, failures, verify_maps, verify_sphere, verify_table, within

REPO = Path(__file__).resolve().parents[1]


def _recovery(alpha_mean=2.3, error=0.03, n=50):
    """A known-answer CSV (rule powerlaw_check's columns) with one channel, flux limit 1 Jy: K3, K4
    (mean over half skies), alpha, A of the means, and the mean of the half skies' alphas (not a
    cell of verify: biased by eqs 32-34's nonlinearity), here 30 % off."""
    rows = []
    cells = [("k3", "mhwf", 7e-14), ("k4", "mhwf", 9e-17), ("alpha", "mhwf_of_means", 2.3), ("a", "mhwf_of_means", 20.0)]
    for q, source, truth in [*cells, ("alpha", "mhwf", 2.3)]:
        mean = alpha_mean if (q, source) == ("alpha", "mhwf_of_means") else 1.3 * truth if source == "mhwf" and q == "alpha" else truth
        err = error if q == "alpha" else 0.02 * truth
        rows.append(
            dict(channel="100GHz", estimator="gaussian_total", flux_limit_jy=1.0, quantity=q, source=source, truth=truth, mean=mean)
            | dict(n_half_skies=n, n_excluded=0, error_of_mean=err, offset_in_errors=(mean - truth) / err)
        )
    return pd.DataFrame(rows)


def _others():
    counts = pd.DataFrame(
        [dict(model="paper_fit", channel="100GHz", flux_limit_jy=1.0, n_patches=1260)
         | dict(k3_integral=7.0e-14, k3_sim_mean=7.1e-14, k3_sim_sem=1e-15, k4_integral=9e-17, k4_sim_mean=9.1e-17, k4_sim_sem=2e-18)]
    )  # fmt: skip
    eq14 = pd.DataFrame(
        [dict(channel="100GHz", flux_limit_jy=1.0, filter="mhw2", scale_arcmin=5.04, statistic="K3", n_patches=1260, pull_counts=-1.2)]
    )
    noise = pd.DataFrame([dict(channel="100GHz", zone="high", k4_sim_mean=3.6e-21, k4_pool=3.62e-21, k4_sim_sem=1.5e-22)])
    fg = pd.DataFrame(
        [dict(model="paper_table2", channel="100GHz", statistic="k4", sim_half_sky_mean=1.4e-21, pool_expectation=1.4e-21)
         | dict(sim_half_sky_rms=3e-22, n_half_skies=10)]
    )  # fmt: skip
    return dict(counts=counts, eq14=eq14, noise=noise, foregrounds=fg)


def _table(recovery):
    return verify_table(recovery=recovery, **_others(), known_answer_tolerance=4.0, tolerance=4.0)


def test_false_failure_rate_is_students_t():
    """P(|t_(n-1)| > k): the normal law's 2 (1 - Phi(4)) = 6.3e-5 without n, Student's t with n - 1
    degrees of freedom otherwise (3 dof: 0.028), approaching the normal as n grows."""
    assert cell_false_failure(4.0, None) == pytest.approx(6.334e-5, rel=1e-3)
    assert cell_false_failure(4.0, 4) == pytest.approx(2 * sps.t.sf(4.0, 3), rel=1e-12) and cell_false_failure(4.0, 4) > 0.02
    assert cell_false_failure(4.0, 10**6) == pytest.approx(cell_false_failure(4.0, None), rel=1e-3)
    assert np.isnan(cell_false_failure(4.0, 1))


def test_a_correct_run_passes_and_a_biased_alpha_fails():
    """The known answer with alpha on its truth passes every check (the mean of the half skies'
    alphas, 30 % off, is not a cell); alpha 10 % high with an error of the mean of 0.03 (a pull of
    7.7) fails its cell, one line naming it; the rates add over cells."""
    good = _table(_recovery())
    assert good["passed"].all() and failures(good) == []
    bad = _table(_recovery(alpha_mean=2.53))
    lines = failures(bad)
    assert len(lines) == 1 and "known_answer: 100GHz gaussian_total 1 Jy alpha (mhwf_of_means)" in lines[0] and "+7.67" in lines[0]
    rates = check_rates(bad).set_index("check")
    assert rates.loc["known_answer", "failed"] == 1 and rates.loc["counts", "cells"] == 2
    assert rates.loc["known_answer", "false_failure_rate"] == pytest.approx(4 * 2 * sps.t.sf(4.0, 49), rel=1e-9)


def test_nan_fails():
    """A NaN pull (alpha undefined, or a zero error) is a failure, never a pass."""
    rec = _recovery()
    rec.loc[rec["source"] == "mhwf_of_means", "offset_in_errors"] = np.nan
    assert failures(_table(rec)) and not _table(rec)["passed"].all()


def test_the_detectable_bias_is_tolerance_plus_z_errors():
    """detectable_bias_pct of alpha: (4 + z_0.9) x 0.03 / 2.3 = 7.89 %."""
    t = _table(_recovery()).set_index("cell")
    want = 100 * (4 + sps.norm.ppf(0.9)) * 0.03 / 2.3
    assert t.loc["100GHz gaussian_total 1 Jy alpha (mhwf_of_means)", "detectable_bias_pct"] == pytest.approx(want)


def test_the_verify_script_fails_on_a_biased_input_and_passes_otherwise(tmp_path):
    """workflow/scripts/verify.py, as Snakemake runs it: exits non-zero (SystemExit with a message)
    on the biased known answer, and returns on the correct one; its log holds the failed cell."""
    for name, recovery, fails in (("good", _recovery(), False), ("biased", _recovery(alpha_mean=2.53), True)):
        csv = tmp_path / f"{name}.csv"
        _table(recovery).to_csv(csv, index=False)
        log = tmp_path / f"{name}.log"
        fake = SimpleNamespace(input=[str(csv)], log=[str(log)])
        namespace = runpy.run_path(str(REPO / "workflow" / "scripts" / "verify.py"), run_name="verify_script")
        if fails:
            with pytest.raises(SystemExit, match="outside their tolerance"):
                namespace["main"](fake)
            assert "FAILED known_answer: 100GHz gaussian_total 1 Jy alpha (mhwf_of_means)" in log.read_text()
        else:
            namespace["main"](fake)
            assert "every check passes" in log.read_text()


def test_the_judge_passes_at_exactly_k_errors_and_fails_beyond_or_on_nan():
    """psng.analysis.verify.within, the one known-answer judge: |mean - truth| <= k errors of the
    mean.  Built on exactly representable numbers (truth 0, error 0.5, k 2: the boundary is 1.0),
    a mean at the boundary passes and the next float above it fails, on both sides; a NaN in the
    mean, the truth or the error fails (a judge written as ``not |x| > k e`` would pass it), and
    so does an infinite error.  Vectorised: one verdict per element."""
    assert within(1.0, 0.0, 0.5, 2.0) and within(-1.0, 0.0, 0.5, 2.0)
    assert not within(np.nextafter(1.0, 2.0), 0.0, 0.5, 2.0) and not within(np.nextafter(-1.0, -2.0), 0.0, 0.5, 2.0)
    for args in ((np.nan, 0.0, 0.5), (0.0, np.nan, 0.5), (0.0, 0.0, np.nan), (0.0, 0.0, np.inf)):
        assert within(*args, 2.0) is False, args
    assert within(np.array([1.0, 1.5, np.nan]), 0.0, 0.5, 2.0).tolist() == [True, False, False]


def _sphere_table3(bias=0.0):
    """Two rows of the sphere's Tables 3/5 (psng.sphere.tables.powerlaw_table's columns): K3 on
    its truth plus ``bias`` errors of the mean, K4 on its truth; 10 skies."""
    rows = []
    for estimator in ("gaussian_total", "noise_only"):
        row = dict(channel="70GHz", estimator=estimator, flux_limit_jy=1.0, skies=10)
        row |= dict(
            k3_true=7e-14, k3_error_of_mean=1e-15, k3_mean=7e-14 + bias * 1e-15, k4_true=9e-17, k4_error_of_mean=4e-18, k4_mean=9e-17
        )
        rows.append(row)
    return pd.DataFrame(rows)


def _map_cumulants(model_mean_k3=7e-14):
    """A map's cumulants.csv (CumulantFit.table's columns): K3, K4, alpha, A of 9 training skies
    with the counts' truth; alpha and A 30 % off (not cells: eqs 32-34 bias the mean of alphas)."""
    rows = []
    for q, truth, scatter in (("k3", 7e-14, 3e-15), ("k4", 9e-17, 9e-18), ("alpha", 2.3, 0.1), ("a", 20.0, 1.0)):
        mean = model_mean_k3 if q == "k3" else 1.3 * truth if q in ("alpha", "a") else truth
        rows.append(
            dict(map="small70", quantity=q, model_mean=mean, model_scatter=scatter, model_truth=truth, model_skies=9, flux_limit_jy=1.0)
        )
    return pd.DataFrame(rows)


def test_the_spheres_and_the_maps_known_answers_are_cells_of_the_same_judge():
    """verify_sphere: per channel, estimator, flux limit, K3 and K4 (the mean over skies against the
    counts model's, in errors of the mean; n = skies); verify_maps: a map's training skies' K3, K4
    against the counts (errors of the mean: scatter / sqrt(skies)); alpha and A are no cells.  A
    sphere K3 4.5 errors off fails at k = 4, a map's K3 5 errors off (5 x 3e-15 / 3) fails, NaN fails."""
    sphere = verify_sphere(_sphere_table3(), 4.0)
    assert len(sphere) == 4 and sphere["passed"].all() and set(sphere["n"]) == {10}
    bad = verify_sphere(_sphere_table3(bias=4.5), 4.0)
    assert sorted(bad.loc[~bad["passed"], "cell"]) == ["70GHz gaussian_total 1 Jy k3", "70GHz noise_only 1 Jy k3"]
    nan = _sphere_table3()
    nan.loc[0, "k4_error_of_mean"] = np.nan
    assert (~verify_sphere(nan, 4.0)["passed"]).sum() == 1
    maps = verify_maps(_map_cumulants(), 4.0)
    assert maps["cell"].tolist() == ["small70 k3 (training skies, 1 Jy)", "small70 k4 (training skies, 1 Jy)"] and maps["passed"].all()
    off = verify_maps(_map_cumulants(7e-14 + 5 * 1e-15), 4.0)
    assert off["pull"].iloc[0] == pytest.approx(5.0) and not off["passed"].iloc[0]
    assert verify_maps(_map_cumulants().assign(model_truth=np.nan), 4.0).empty  # no truth declared: no cell


def test_the_verify_script_judges_every_report_it_is_given(tmp_path):
    """workflow/scripts/verify.py with the flat report and the sphere's: a failed sphere cell fails the run."""
    flat, sphere = tmp_path / "verify.csv", tmp_path / "verify_sphere.csv"
    _table(_recovery()).to_csv(flat, index=False)
    verify_sphere(_sphere_table3(bias=4.5), 4.0).to_csv(sphere, index=False)
    namespace = runpy.run_path(str(REPO / "workflow" / "scripts" / "verify.py"), run_name="verify_script")
    with pytest.raises(SystemExit, match="outside their tolerance"):
        namespace["main"](SimpleNamespace(input=[str(flat), str(sphere)], log=[str(tmp_path / "log")]))
    assert "FAILED sphere_known_answer: 70GHz gaussian_total 1 Jy k3" in (tmp_path / "log").read_text()
    namespace["main"](SimpleNamespace(input=[str(flat)], log=[str(tmp_path / "log")]))


def test_verify_judges_the_spheres_and_maps_reports_only_where_their_outputs_are(tmp_path):
    """`snakemake verify` (a dry run on config/test.yaml and the test's sphere): on a flat results/
    it plans no sphere or map job; once results/sphere/tables/table3_cumulant_fit.csv is there
    (a `snakemake sphere` ran), it plans verify_sphere as well."""
    import subprocess
    import sys

    from .conftest import copy_workflow

    copy_workflow(tmp_path)

    def planned():
        cmd = [sys.executable, "-m", "snakemake", "verify", "-n", "--quiet", "rules", "--configfile", "config/test.yaml"]
        proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        return proc.stdout

    flat = planned()
    assert "verify_report" in flat and "verify_sphere" not in flat and "sphere_sky" not in flat and "verify_maps" not in flat
    table3 = tmp_path / "results" / "sphere" / "tables" / "table3_cumulant_fit.csv"
    table3.parent.mkdir(parents=True)
    table3.write_text("")
    assert "verify_sphere" in planned()
