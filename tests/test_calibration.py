"""Counts models calibrated on the paper's point-source cumulants (Tables 3 and 4)."""

import numpy as np
import pandas as pd
import pytest

from psng.config.models import counts_model_of
from psng.config.schema import load, validate
from psng.sky.counts import log_parabola
from psng.sky.counts_calibration import fit_log_parabola, model_cumulants, read_paper_cumulants
from psng.units import arcmin_to_rad, flux_to_temperature_factor

from .conftest import REPO

AP = float(arcmin_to_rad(3.0)) ** 2


def test_fit_recovers_a_known_log_parabola():
    # Synthetic K3, K4 (eqs 27, 29) from a known log-parabola, 5 % errors, no noise: the fit
    # returns the parameters to 1e-5 (the optimiser's tolerance) and chi^2 ~ 0.
    g = flux_to_temperature_factor(100.0)
    truth = log_parabola(1.3, 0.1, -0.35, s_knee_jy=0.01, s_min_jy=1e-3, s_max_jy=10.0)
    s = np.round(np.arange(0.1, 1.01, 0.1), 1)
    k3, k4 = model_cumulants(truth, s, g, AP)
    data = pd.DataFrame({"flux_limit_jy": s, "k3": k3, "k3_err": 0.05 * k3, "k4": k4, "k4_err": 0.05 * k4})
    fit = fit_log_parabola(data, g, AP, 0.01, 1e-3, 10.0, "synthetic")
    assert fit["params"]["a"] == pytest.approx(1.3, abs=1e-5)
    assert fit["params"]["b"] == pytest.approx(0.1, abs=1e-5)
    assert fit["params"]["c"] == pytest.approx(-0.35, abs=1e-5)
    assert fit["chi2"] < 1e-6


@pytest.mark.parametrize("channel", ["70GHz", "100GHz"])
@pytest.mark.parametrize(
    "model, table", [("paper_fit", "table3_cumulant_fit.csv"), ("toffolatti_standin", "table4_toffolatti_cumulants.csv")]
)
def test_calibrated_models_reproduce_the_papers_cumulants(channel, model, table):
    # The smooth log-parabola cannot follow the point-to-point jumps of the published
    # K3_ps(S_lim) (e.g. 70 GHz: K3 rises by 54 % from 0.6 to 0.7 Jy, by 7 % from 0.9 to
    # 1 Jy), so chi^2/dof is large (reported by the counts_model rule); the model must
    # still follow the curves to 25 % at every flux limit and 10 % on average.
    config = validate(load(REPO / "config" / "config.yaml"))
    counts, info = counts_model_of(config, model, channel, root=REPO)
    ratios = pd.DataFrame(info["comparison"])[["ratio_k3", "ratio_k4"]].to_numpy()
    assert np.all(np.abs(np.log(ratios)) < np.log(1.25))
    assert np.mean(np.abs(np.log(ratios))) < 0.10
    data = read_paper_cumulants(REPO / "data" / "paper" / table, float(channel[:-3]))
    assert len(data) == 10 and info["dof"] == 17


def test_paper_counts_lie_below_the_public_de_zotti_tables():
    # The shared data's note: between 0.1 and 1 Jy the public De Zotti (2005) tables are
    # ~1.5 times the counts implied by the paper's K3_ps, K4_ps.  Our calibrated model
    # must show it: the ratio of dn/dS at 0.2-0.8 Jy (measured 1.2-1.6) lies between 1.1 and 2.
    config = validate(load(REPO / "config" / "config.yaml"))
    for channel in ("70GHz", "100GHz"):
        fitted, _ = counts_model_of(config, "paper_fit", channel, root=REPO)
        public, _ = counts_model_of(config, "dezotti2005", channel, root=REPO)
        s = np.geomspace(0.2, 0.8, 7)
        ratio = public.dnds(s) / fitted.dnds(s)
        assert np.all((ratio > 1.1) & (ratio < 2.0)), (channel, ratio)


def test_rule_counts_model_writes_the_model_and_its_fit(tmp_path):
    # psng.config.models.counts_model_record (rule counts_model), from the slices its rule
    # passes: through JSON, the same dn/dS as counts_model_of builds from the whole
    # configuration (to rounding, 1e-12), and the same description of the fit.
    import json

    from psng.config.models import counts_model_record
    from psng.flatsky import FlatPatch
    from psng.sky.counts import from_json_dict

    config = validate(load(REPO / "config" / "config.yaml"))
    spec, patch = config["counts_models"]["paper_fit"], FlatPatch.from_config(config["patch"])
    record = counts_model_record(spec, "paper_fit", "70GHz", 70.0, patch, config["source_counts"], root=REPO)
    counts, info = counts_model_of(config, "paper_fit", "70GHz", root=REPO)
    back = from_json_dict(json.loads(json.dumps(record)))
    s = np.geomspace(2e-3, 5.0, 9)
    assert back.dnds(s) == pytest.approx(counts.dnds(s), rel=1e-12)
    assert record["model"]["chi2"] == info["chi2"] and record["model"]["dof"] == info["dof"]
