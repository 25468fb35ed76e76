"""Every Planck channel (issue #11): the instrument blocks of 30, 44, 143 and 217 GHz, the
models that stand in where the paper has no row to calibrate on, and config/planck_all.yaml."""

import copy
import math

import numpy as np
import pandas as pd
import pytest

from psng.config.models import (
    channel_models,
    counts_model_covers,
    counts_model_for,
    foreground_model_for,
    noise_model_for,
    optimal_scales_of,
)
from psng.config.plan import half_sky_patches
from psng.config.schema import ConfigError, load, merge, validate
from psng.filters.wavelets import beam_sigma_arcmin, mixed_noise_variance
from psng.flatsky import FlatPatch
from psng.labels import MHW_FILTERS, TEST_STATISTICS
from psng.sky.instrument import Channel

from .conftest import REPO

NEW = ("30GHz", "44GHz", "143GHz", "217GHz")
PAPER = ("70GHz", "100GHz")
#: Blue Book (ESA-SCI(2005)1, Table 1.1): FWHM (arcmin), Delta T/T per FWHM pixel (1e-6)
BLUE_BOOK = {
    "30GHz": (33.0, 2.0),
    "44GHz": (24.0, 2.7),
    "70GHz": (14.0, 4.7),
    "100GHz": (9.5, 2.5),
    "143GHz": (7.1, 2.2),
    "217GHz": (5.0, 4.8),
}
REFERENCE = {"30GHz": "70GHz", "44GHz": "70GHz", "143GHz": "100GHz", "217GHz": "100GHz"}


@pytest.fixture()
def default():
    return validate(load(REPO / "config" / "config.yaml"))


@pytest.fixture()
def planck_all():
    return validate(merge(load(REPO / "config" / "config.yaml"), load(REPO / "config" / "planck_all.yaml")))


def test_new_instrument_blocks_validate_and_leave_the_default_channels(default):
    assert default["channels"] == list(PAPER)
    for name in NEW:
        block = default["instrument"][name]
        channel = Channel.from_config(name, block)
        assert channel.frequency_ghz == float(name.removesuffix("GHz"))
        assert channel.fwhm_arcmin == BLUE_BOOK[name][0]
        assert block["scan"]["horns"] and block["scan"]["sample_rate_hz"] > 0
    # the 12 bolometers of HFI 143 and 217 GHz, 2 radiometers per LFI horn
    assert sum(h["detectors"] for h in default["instrument"]["143GHz"]["scan"]["horns"]) == 12
    assert sum(h["detectors"] for h in default["instrument"]["217GHz"]["scan"]["horns"]) == 12
    assert [h["name"] for h in default["instrument"]["30GHz"]["scan"]["horns"]] == ["LFI-28", "LFI-27"]
    assert [h["name"] for h in default["instrument"]["44GHz"]["scan"]["horns"]] == ["LFI-24", "LFI-26", "LFI-25"]


@pytest.mark.parametrize("name", NEW)
def test_noise_rms_is_the_reference_zone_rms_times_the_blue_book_ratio(default, name):
    ref = REFERENCE[name]
    ratio = (BLUE_BOOK[name][0] * BLUE_BOOK[name][1]) / (BLUE_BOOK[ref][0] * BLUE_BOOK[ref][1])
    for zone in ("high", "low"):
        expected = default["instrument"][ref]["noise_rms"][zone] * ratio
        assert default["instrument"][name]["noise_rms"][zone] == pytest.approx(expected, rel=5e-3)


def test_planck_all_validates_with_the_paper_half_sky(planck_all):
    assert planck_all["channels"] == ["30GHz", "44GHz", "70GHz", "100GHz", "143GHz", "217GHz"]
    assert half_sky_patches(planck_all) == 126  # the half-sky criterion of Table 1 is the paper's
    assert planck_all["sets"]["power"] == {"high": 200, "low": 100}
    assert planck_all["source_counts"]["fallback_model"] == "dezotti2005"  # the schema's default


@pytest.mark.parametrize("name", NEW)
def test_a_channel_without_paper_rows_falls_back_and_says_why(planck_all, name):
    counts = counts_model_for(planck_all, name, root=REPO)
    assert counts["model"] == "dezotti2005" and counts["configured"] == "paper_fit" and counts["fallback"]
    assert "table3_cumulant_fit.csv" in counts["reason"] and "source_counts.fallback_model" in counts["reason"]
    fg = foreground_model_for(planck_all, name, root=REPO)
    assert fg["model"] == "literature" and fg["configured"] == "paper_table2" and fg["fallback"]
    assert "table2_component_cumulants.csv" in fg["reason"]
    assert not counts_model_covers(planck_all, "toffolatti_standin", name, root=REPO)
    assert counts_model_covers(planck_all, "dezotti2005", name, root=REPO)
    models = channel_models(planck_all, name, root=REPO)
    assert (models["counts_model"], models["foreground_model"]) == ("dezotti2005", "literature")
    assert models["counts_model_reason"] == counts["reason"]


@pytest.mark.parametrize("name", PAPER)
def test_the_paper_channels_keep_the_calibrated_models(planck_all, name):
    assert counts_model_for(planck_all, name, root=REPO) == {
        "model": "paper_fit",
        "configured": "paper_fit",
        "fallback": False,
        "reason": None,
    }
    assert foreground_model_for(planck_all, name, root=REPO)["model"] == "paper_table2"
    assert counts_model_covers(planck_all, "toffolatti_standin", name, root=REPO)
    models = channel_models(planck_all, name, root=REPO)
    assert models == {
        "counts_model": "paper_fit",
        "counts_model_reason": "",
        "foreground_model": "paper_table2",
        "foreground_model_reason": "",
        "noise_model": "scanning",
    }


def test_a_model_that_needs_no_paper_row_is_not_replaced(planck_all):
    cfg = copy.deepcopy(planck_all)
    cfg["source_counts"]["model"] = "dezotti2005"
    cfg["foregrounds"]["model"] = "literature"
    assert not counts_model_for(cfg, "30GHz", root=REPO)["fallback"]
    assert not foreground_model_for(cfg, "30GHz", root=REPO)["fallback"]
    cfg["foregrounds"]["enabled"] = False
    assert channel_models(cfg, "30GHz", root=REPO)["foreground_model"] == "none"


@pytest.mark.parametrize("block, key", [("source_counts", "fallback_model"), ("reporting", "fig3_counts_model")])
@pytest.mark.parametrize(
    "fallback, message",
    [("dezotti", r"'dezotti': not defined in 'counts_models'"), ("toffolatti_standin", r"'toffolatti_standin': a cumulant_fit model")],
)
def test_a_bad_fallback_model_is_rejected_by_name(block, key, fallback, message):
    """A model drawn in every channel (the fallback; Figure 3's paper counts) must be defined and
    not a cumulant fit (which covers only the channels of its paper table's rows)."""
    bad = load(REPO / "config" / "config.yaml")
    bad.setdefault(block, {})[key] = fallback
    with pytest.raises(ConfigError, match=rf"^config key '{block}\.{key}': {message}"):
        validate(bad)


def test_noise_model_per_channel(planck_all):
    assert {ch: noise_model_for(planck_all, ch) for ch in planck_all["channels"]} == {
        "30GHz": "uniform",
        "44GHz": "uniform",
        "70GHz": "scanning",
        "100GHz": "scanning",
        "143GHz": "scanning",
        "217GHz": "scanning",
    }
    bad = copy.deepcopy(planck_all)
    del bad["instrument"]["143GHz"]["scan"]
    with pytest.raises(ConfigError, match=r"^config key 'instrument\.143GHz\.scan': missing"):
        validate(bad)
    bad = load(REPO / "config" / "config.yaml")
    bad["instrument"]["70GHz"]["noise_model"] = "isotropic"
    with pytest.raises(ConfigError, match=r"instrument\.70GHz\.noise_model"):
        validate(bad)


def test_optimal_scales_of_every_channel_from_the_config_alone(planck_all, cl):
    patch = FlatPatch.from_config(planck_all["patch"])
    scales = {}
    for name in planck_all["channels"]:
        inst = planck_all["instrument"][name]
        variance = mixed_noise_variance(inst["noise_rms"], planck_all["scales"]["noise_zone_weights"])
        s = optimal_scales_of(patch, cl, name, inst["fwhm_arcmin"], variance, planck_all["scales"]["fit_offsets_arcmin"])
        gamma = beam_sigma_arcmin(inst["fwhm_arcmin"])
        r = [s[f]["scale_arcmin"] for f in MHW_FILTERS]
        assert 0 < r[0] < r[1] < r[2], (name, r)
        assert r[0] / gamma < math.sqrt(3)  # below the white-noise limit of MHW1
        assert all(s[f]["amplification"] > 1 for f in MHW_FILTERS)
        assert min(s["mhw1"]["fit_scales_arcmin"]) > 0
        scales[name] = r
    # the 33' beam of 30 GHz has the largest scales, the 5' beam of 217 GHz the smallest
    assert scales["30GHz"][1] > scales["44GHz"][1] > scales["70GHz"][1] > scales["100GHz"][1] > scales["143GHz"][1] > scales["217GHz"][1]


def test_paper_comparison_gives_no_paper_value_for_a_new_channel():
    from psng.analysis.power_table import paper_comparison
    from psng.outputs.summary import table1_section

    paper = pd.read_csv(REPO / "data" / "paper" / "table1_power.csv", comment="#")
    rows = []
    for name in ("70GHz", "30GHz"):
        for case, flux in (("nosources", np.nan), ("400mJy", 0.4)):
            for f in MHW_FILTERS:
                for s in TEST_STATISTICS:
                    rows.append(
                        dict(
                            channel=name,
                            case=case,
                            flux_limit_jy=flux,
                            filter=f,
                            statistic=s,
                            dwt_level=np.nan,
                            power=0.5,
                            power_lo=0.45,
                            power_hi=0.55,
                            half_sky_detects=flux == 0.4,
                            half_sky_detection_prob=0.99 if flux == 0.4 else 0.0,
                        )
                    )
    table = pd.DataFrame(rows)
    channels = [Channel("70GHz", 70.0, 14.0), Channel("30GHz", 30.0, 33.0)]
    comp = paper_comparison(table, paper, channels)
    new = comp[comp.channel == "30GHz"]
    assert len(new) == 12 and new.paper_pct.isna().all() and new.diff_pct.isna().all()
    assert comp[comp.channel == "70GHz"].paper_pct.notna().all()
    text = table1_section(table, paper, channels)
    assert "No paper value" in text and "30GHz" in text
    # a run of channels the paper never had
    only_new = table1_section(table[table.channel == "30GHz"], paper, channels[1:])
    assert "No paper value" in only_new


def test_paper_rows_missing_are_nan_not_an_error(tmp_path):
    from psng.analysis.validation import model_separation
    from psng.sky.counts_calibration import read_paper_cumulants
    from psng.sky.foreground_calibration import pool_check
    from psng.sky.foregrounds import ForegroundPool

    target = REPO / "data" / "paper" / "table3_cumulant_fit.csv"
    assert read_paper_cumulants(target, 143.0, missing_ok=True).empty
    with pytest.raises(ValueError, match="no rows for channel 143"):
        read_paper_cumulants(target, 143.0)

    patch = FlatPatch(16, 3.0)
    rng = np.random.default_rng(1)
    pool = ForegroundPool(rng.normal(size=(2, 16, 16)) * 1e-6, np.array([0.5, 0.5]))
    beam = Channel("143GHz", 143.0, 7.1).beam_transfer(patch)
    sims = pd.DataFrame({"half_sky": [0, 1], "k3": [1e-20, 2e-20], "k4": [1e-24, 2e-24]})
    paper = pd.read_csv(REPO / "data" / "paper" / "table2_component_cumulants.csv", comment="#")
    check = pool_check(pool, beam, sims, paper, 143.0)
    assert check.paper_mean.isna().all() and np.isfinite(check.pool_expectation).all()

    one_model = pd.DataFrame(
        {"model": ["dezotti2005"], "channel": ["143GHz"], "flux_limit_jy": [1.0], "k3_ps_mean": [1.0], "k4_ps_mean": [1.0]}
    )
    pairs = model_separation(one_model, pd.DataFrame({"flux_limit_jy": [1.0], "k3": [1.0], "k4": [1.0]}), ["dezotti2005"], [1.0])
    assert pairs.empty and "k4_separation" in pairs.columns
