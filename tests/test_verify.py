"""Checks that can fail the run (psng.analysis.verify, `snakemake verify`): pulls against their
tolerance, NaN as failure, the false-failure rates, and the verify script failing on a biased input."""

import runpy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from psng.analysis.verify import cell_false_failure, check_rates, failures, verify_table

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
