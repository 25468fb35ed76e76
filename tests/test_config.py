"""Configuration checks: every kind of bad value stops the run with a message naming the key."""

import copy
import re
import subprocess
import sys

import pytest

from psng.config.plan import cases_of, chunks, patch_counts
from psng.config.schema import ConfigError, load, merge, validate
from psng.labels import case_flux_limit, case_label

from .conftest import REPO, copy_workflow


@pytest.fixture()
def good():
    return load(REPO / "config" / "config.yaml")


def test_shipped_configs_are_valid(good):
    validate(good)
    validate(load(REPO / "config" / "test.yaml"))


@pytest.mark.parametrize(
    "mutate, named",
    [
        (lambda c: c.update(colour="blue"), "colour"),  # unknown key
        (lambda c: c["patch"].update(pixel_size=3), "pixel_size"),  # unknown nested key
        (lambda c: c["sets"]["gaussian"].update(high=-5), "sets.gaussian.high"),  # negative count
        (lambda c: c["sets"]["fit"].update(half_skies=0), "sets.fit.half_skies"),  # zero count
        (lambda c: c.update(chunk_size=0), "chunk_size"),
        (lambda c: c.update(channels=["70GHz", "353GHz"]), "353GHz"),  # unknown channel (143GHz is defined)
        (lambda c: c.update(channels=["seventy"]), "channels.0"),  # not a channel label
        (lambda c: c["instrument"].update({"70 GHz": c["instrument"]["70GHz"]}), "instrument.70 GHz"),  # nor an instrument name
        (lambda c: c.update(maps={"m": {"path": "m.fits", "units": "K_CMB", "channel": "70ghz", "flux_limit_jy": 1.0}}), "maps.m.channel"),
        (lambda c: c.update(flux_limits_jy=[0.5, 0.0]), "flux_limits_jy.1"),  # flux limit <= 0
        (lambda c: c.update(flux_limits_jy=[-0.2]), "flux_limits_jy.0"),
        (lambda c: c.update(flux_limits_jy=[0.4, 0.4005]), "flux_limits_jy"),  # not whole mJy
        (lambda c: c.update(flux_limits_jy=[20.0]), "flux_limits_jy"),  # above s_max
    ],
)
def test_bad_config_is_rejected_by_name(good, mutate, named):
    bad = copy.deepcopy(good)
    mutate(bad)
    with pytest.raises(ConfigError, match=named.replace(".", r"\.")):
        validate(bad)


def test_the_schema_names_channels_with_the_pattern_of_psng_labels():
    """One definition of a channel's name: psng.labels.CHANNEL_PATTERN (the rules' wildcard
    constraint); the schema's $defs.channel is the same, anchored, and every channel key refers to it."""
    import yaml

    from psng.config.schema import SCHEMA_PATH
    from psng.labels import CHANNEL_PATTERN

    text = SCHEMA_PATH.read_text()
    assert yaml.safe_load(text)["$defs"]["channel"]["pattern"] == f"^{CHANNEL_PATTERN}$"
    assert text.count("GHz$") == 1 and text.count('$ref: "#/$defs/channel"') == 3
    assert re.fullmatch(CHANNEL_PATTERN, "70GHz") and not re.fullmatch(CHANNEL_PATTERN, "70 GHz")


def test_snakemake_refuses_a_bad_config_before_any_job(tmp_path):
    # The workflow validates before building the graph: a dry run with a negative count
    # fails and its message names the key.
    rc, text = snakemake_dry_run(tmp_path, {"sets": {"power": {"low": -1}}})
    assert rc != 0
    assert "-1" in text and "power" in text and "low" in text


def test_case_labels_round_trip():
    assert case_label(0.4) == "400mJy"
    assert case_label(1.0) == "1000mJy"
    assert case_flux_limit("400mJy") == 0.4
    assert case_flux_limit("gaussian") is None
    assert case_flux_limit("nosources") is None
    with pytest.raises(ConfigError, match="0.4005"):
        case_label(0.4005)


def test_plan_at_paper_scale(good):
    # Section 3: 1000 Gaussian and 1000 per case, two high-noise patches per low-noise one;
    # section 4.1: ten half skies of 126 patches (84 high, 42 low).
    assert sum(patch_counts(good, "gaussian").values()) == 1000
    assert sum(patch_counts(good, "power").values()) == 1000
    assert patch_counts(good, "fit") == {"high": 840, "low": 420}
    assert cases_of(good, "gaussian") == ["gaussian"]
    assert len(cases_of(good, "fit")) == 10
    assert cases_of(good, "power")[0] == "nosources" and len(cases_of(good, "power")) == 11
    assert [len(r) for r in chunks(667, 200)] == [200, 200, 200, 67]


@pytest.mark.parametrize(
    "mutate, named",
    [
        (lambda c: c["source_counts"].update(model="nonexistent"), "source_counts.model"),
        (lambda c: c["counts_models"]["paper_fit"].pop("target"), "counts_models.paper_fit"),
        (lambda c: c["counts_models"].update(bad={"kind": "magic"}), "counts_models.bad.kind"),
    ],
)
def test_bad_counts_model_is_rejected_by_name(good, mutate, named):
    bad = copy.deepcopy(good)
    mutate(bad)
    with pytest.raises(ConfigError, match=named.replace(".", r"\.")):
        validate(bad)


# Issue #10: one validation path, short messages `config key 'a.b': <value>: <what is wrong>`,
# and the values that used to fail only at run time caught before any job.


@pytest.mark.parametrize(
    "mutate, start",
    [
        (lambda c: c.update(colour="blue"), "config key 'colour': 'blue': unknown key"),
        (lambda c: c["patch"].update(pixel_size=3), "config key 'patch.pixel_size': 3: unknown key"),
        (lambda c: c["sets"]["power"].update(low=-1), "config key 'sets.power.low': -1: "),
        (lambda c: c["noise"].update(model="flat"), "config key 'noise.model': 'flat': "),
        (lambda c: c["sets"]["fit"].pop("high"), "config key 'sets.fit.high': missing"),
        (
            lambda c: c["foregrounds"]["components"]["dust"]["amplitude"].pop("ell_pivot"),
            "config key 'foregrounds.components.dust.amplitude'",
        ),
    ],
)
def test_messages_name_the_key_and_the_value_in_a_few_lines(good, mutate, start):
    bad = copy.deepcopy(good)
    mutate(bad)
    with pytest.raises(ConfigError) as err:
        validate(bad)
    text = str(err.value)
    assert text.startswith(start), text
    assert len(text.splitlines()) <= 3 and len(text) < 400, text


def test_a_typo_names_the_key_it_meant(good):
    bad = copy.deepcopy(good)
    bad["sets"]["gausian"] = bad["sets"].pop("gaussian")
    with pytest.raises(ConfigError, match=r"config key 'sets\.gausian': .*unknown key.*'gaussian'"):
        validate(bad)


@pytest.mark.parametrize(
    "mutate, named",
    [
        (lambda c: c.update(daubechies=["db99"]), "daubechies.0"),  # not a PyWavelets wavelet
        (lambda c: c["patch"].update(npix=10), "patch.npix"),  # no DWT level of db4, patch < 4 beams
        (lambda c: c.update(daubechies=[]) or c["patch"].update(npix=10), "patch.npix"),  # patch < 4 beams
        (lambda c: c["scales"].update(fit_offsets_arcmin=[-10, 0, 1]), "scales.fit_offsets_arcmin"),  # R_opt - 10' <= 0
        (lambda c: c["sphere"].update(fit_offsets_arcmin=[-1, 1]), "sphere.fit_offsets_arcmin"),  # no optimal scale for the tests
        (
            lambda c: c["instrument"]["100GHz"].update(fwhm_arcmin=5.0) or c["sphere"].update(fit_offsets_arcmin=[-5, 0]),
            "sphere.fit_offsets_arcmin",
        ),
        (lambda c: c["powerlaw_check"].update(flux_limits_jy=[20]), "powerlaw_check.flux_limits_jy.0"),  # above s_max_jy
        (lambda c: c["sets"]["fit"].update(half_skies=1), "sets.fit.half_skies"),  # an rms over half skies needs 2
    ],
)
def test_run_time_failures_are_caught_up_front(good, mutate, named):
    bad = copy.deepcopy(good)
    mutate(bad)
    with pytest.raises(ConfigError, match=re.escape(f"config key '{named}'")):
        validate(bad)


def test_the_largest_offsets_that_can_work_pass(good):
    # R_opt of MHW1 is below sqrt(3) gamma (the white-noise limit): -6' can work at 100 GHz
    # (gamma = 4.03'); the run-time check of rule optimal_scales says whether it does.
    ok = copy.deepcopy(good)
    ok["scales"]["fit_offsets_arcmin"] = [-6.0, 0.0, 1.0]
    validate(ok)
    ok["patch"]["npix"] = 16  # 48' > 4 beams of 9.5' and 14': may work (it does at 100 GHz)
    ok["channels"] = ["100GHz"]
    ok["daubechies"] = ["db2"]
    validate(ok)


def test_validate_fills_the_schema_defaults_as_snakemake_does(good):
    from snakemake.utils import validate as snakemake_validate

    ours, theirs = copy.deepcopy(good), copy.deepcopy(good)
    for cfg in (ours, theirs):
        cfg["patch"].pop("border_pixels", None)
        cfg.pop("daubechies", None)
        cfg["foregrounds"]["regions"].pop("box_factor", None)
        cfg["foregrounds"]["components"]["dust"].pop("latitude_exponent", None)
    snakemake_validate(theirs, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
    assert validate(ours) == theirs
    assert ours["patch"]["border_pixels"] == 0 and ours["daubechies"] == [] and ours["foregrounds"]["regions"]["box_factor"] == 1
    assert ours["foregrounds"]["components"]["dust"]["latitude_exponent"] == 1.0


def snakemake_dry_run(tmp_path, override):
    """``snakemake -n`` on config.yaml with ``override`` merged in (the whole config in one
    --configfile: the Snakefile's own config/config.yaml is relative to --directory)."""
    import yaml

    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(merge(load(REPO / "config" / "config.yaml"), override)))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-n",
            "--cores",
            "1",
            "--configfile",
            str(path),
            "--directory",
            str(tmp_path / "run"),
            "--snakefile",
            str(REPO / "Snakefile"),
        ],  # fmt: skip
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    return proc.returncode, proc.stdout + proc.stderr


def test_snakemake_prints_the_short_message_not_the_schema(tmp_path):
    # The defect: a typo'd top-level key printed Snakemake's ValidationError with the whole
    # schema (633 lines).
    rc, text = snakemake_dry_run(tmp_path, {"colour": "blue"})
    assert rc != 0
    assert "config key 'colour': 'blue': unknown key" in text, text[-2000:]
    assert len(text.splitlines()) < 25, text


def test_snakemake_catches_a_run_time_failure_before_any_job(tmp_path):
    rc, text = snakemake_dry_run(tmp_path, {"daubechies": ["db99"]})
    assert rc != 0 and "config key 'daubechies.0': 'db99'" in text, text[-2000:]


def test_a_yaml_syntax_error_names_the_file_and_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("seed: 7\npatch: {npix: 256\nchannels: [70GHz]\n")
    with pytest.raises(ConfigError, match=re.escape(str(path)) + r".*line \d"):
        load(path)
    # Snakemake's own loader names neither (it reads --configfile before the workflow);
    # python -m psng.config checks a file as the workflow would
    proc = subprocess.run([sys.executable, "-m", "psng.config", str(path)], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode != 0 and str(path) in proc.stderr and "line 3" in proc.stderr, proc.stderr
    assert len(proc.stderr.splitlines()) <= 3, proc.stderr
    ok = tmp_path / "ok.yaml"
    ok.write_text("chunk_size: 7\n")
    proc = subprocess.run([sys.executable, "-m", "psng.config", str(ok)], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, proc.stderr


def test_rule_optimal_scales_names_the_key_when_the_search_fails(cl):
    # What the static bounds let through and the search still refuses (rule optimal_scales).
    from psng.config.models import optimal_scales_of
    from psng.flatsky import FlatPatch

    noise = 1.2e-5**2
    # -6' passes the bound (-sqrt(3) gamma = -6.99' at 9.5'), but R_opt of MHW1 is 3.5'
    with pytest.raises(ConfigError, match=r"^config key 'scales\.fit_offsets_arcmin': \[-6\.0, 0\.0, 1\.0\]: 100GHz: "):
        optimal_scales_of(FlatPatch(256, 3.0), cl, "100GHz", 9.5, noise, [-6.0, 0.0, 1.0])
    # 48' is over 3.5 beams of 9.5', not enough at this noise
    with pytest.raises(ConfigError, match=r"^config key 'patch\.npix': 16: 100GHz: .*try npix >= 20"):
        optimal_scales_of(FlatPatch(16, 3.0), cl, "100GHz", 9.5, 1e-4**2, [0.0])
    assert optimal_scales_of(FlatPatch(256, 3.0), cl, "100GHz", 9.5, noise, [-1.0, 0.0, 1.0])["mhw1"]["scale_arcmin"] > 3


def test_a_boolean_on_the_command_line_names_the_spelling_snakemake_reads(tmp_path):
    # Snakemake's --config reads only True and False as booleans: `share_background=false`
    # reached the schema as the string 'false' with no hint.  The message now gives the
    # spelling, and that spelling passes.
    work = copy_workflow(tmp_path)

    def dry_run(value):
        cmd = [sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--configfile", "config/test.yaml"]
        proc = subprocess.run(cmd + ["--config", f"share_background={value}"], capture_output=True, text=True, cwd=work)
        return proc.returncode, proc.stdout + proc.stderr

    rc, text = dry_run("false")
    assert rc != 0 and "config key 'share_background': 'false': not of type 'boolean'" in text, text[-2000:]
    assert "(on the command line: --config share_background=False)" in text, text[-2000:]
    rc, text = dry_run("False")
    assert rc == 0 and "simulate_background" not in text, text[-2000:]


def test_chunk_labels_and_counts_tables_are_named_in_one_place():
    # psng.config.plan.chunk_label names a job's chunk in its files (and the wildcard
    # constraint CHUNK_PATTERN matches every label); psng.config.models.counts_table_file puts
    # the frequency in whole GHz into a counts table's name (as the workflow lists its inputs).
    from psng.config.models import counts_table_file
    from psng.config.plan import CHUNK_PATTERN, chunk_label

    assert [chunk_label(i) for i in (0, 4, 123)] == ["000", "004", "123"]
    assert all(re.fullmatch(CHUNK_PATTERN, chunk_label(i)) for i in (0, 999))
    assert counts_table_file("data/counts_{frequency}GHz.txt", 70.4) == "data/counts_70GHz.txt"
    assert counts_table_file("data/counts_{frequency}GHz.txt", 143.0) == "data/counts_143GHz.txt"


def test_rule_optimal_scales_record_is_the_search_at_the_mixed_noise(good, cl):
    # psng.config.models.scales_record (rule optimal_scales): the scales of optimal_scales_of at
    # the zones' weighted noise variance (mixed_noise_variance), its square root recorded, the
    # beam's sigma FWHM / sqrt(8 ln 2) (to rounding, 1e-12).
    import math

    from psng.config.models import optimal_scales_of, scales_record
    from psng.filters.wavelets import mixed_noise_variance
    from psng.flatsky import FlatPatch

    config = validate(good)
    inst, scales = config["instrument"]["100GHz"], config["scales"]
    patch = FlatPatch.from_config(config["patch"])
    record = scales_record(patch, cl, "100GHz", {k: inst[k] for k in ("fwhm_arcmin", "noise_rms")}, scales)
    variance = mixed_noise_variance(inst["noise_rms"], scales["noise_zone_weights"])
    assert record["noise_rms_mixed"] == pytest.approx(math.sqrt(variance), rel=1e-12)
    assert record["gamma_arcmin"] == pytest.approx(inst["fwhm_arcmin"] / math.sqrt(8 * math.log(2)), rel=1e-12)
    found = optimal_scales_of(patch, cl, "100GHz", inst["fwhm_arcmin"], variance, scales["fit_offsets_arcmin"])
    assert {k: record[k] for k in found} == found and record["channel"] == "100GHz"
