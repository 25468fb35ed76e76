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


# Issue #27 item 3: NaN and inf are never numbers; every number has a finite, argued range; sizes
# beyond the machine, values in the wrong unit, unsimulated reported flux limits, keys given twice
# and numbers that YAML read as strings are all refused up front, naming the key.


@pytest.mark.parametrize(
    "key, value",
    [
        ("instrument.70GHz.noise_rms.high", float("nan")),  # main named 'patch.npix' for it
        ("patch.pixel_arcmin", float("nan")),  # main: a rule failed late
        ("tests.significance", float("nan")),
        ("source_counts.s_max_jy", float("inf")),  # main: deep inside numpy
        ("cosmology.ns", float("nan")),  # main: deep inside CAMB
        ("foregrounds.components.dust.sed.beta", float("-inf")),
        ("scales.fit_offsets_arcmin.1", float("nan")),  # an item of a list
        ("chunk_size", float("inf")),  # an integer key
    ],
)
def test_nan_and_inf_are_refused_first_naming_their_key(good, key, value):
    # NaN compares false to every bound, so it passed the schema's ranges and failed elsewhere,
    # often under another key's name: the generic check runs first, over every value.
    bad = copy.deepcopy(good)
    *parents, last = key.split(".")
    node = bad
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[int(last) if isinstance(node, list) else last] = value
    with pytest.raises(ConfigError) as err:
        validate(bad)
    assert str(err.value).startswith(f"config key '{key}': {value!r}: not a finite number"), err.value


def test_nan_in_a_yaml_file_is_named_by_python_m_psng_config(tmp_path):
    # the same through a file, as a user writes it (YAML's .nan and .inf)
    path = tmp_path / "nan.yaml"
    path.write_text("instrument:\n  70GHz:\n    noise_rms: {high: .nan, low: 2.19e-5}\npatch: {pixel_arcmin: .inf}\n")
    proc = subprocess.run([sys.executable, "-m", "psng.config", str(path)], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 1, proc.stderr
    assert "config key 'instrument.70GHz.noise_rms.high': nan: not a finite number" in proc.stderr, proc.stderr
    assert "config key 'patch.pixel_arcmin': inf: not a finite number" in proc.stderr, proc.stderr


def test_every_number_of_the_schema_has_a_finite_argued_range():
    # Every `type: number` has a lower and an upper bound, and a description that says its unit
    # or why the range (the message of a value out of range quotes it).
    import yaml

    from psng.config.schema import SCHEMA_PATH

    unbounded = []

    def walk(node, path):
        if isinstance(node, dict):
            if node.get("type") == "number":
                lower = {"minimum", "exclusiveMinimum"} & set(node)
                upper = {"maximum", "exclusiveMaximum"} & set(node)
                if not (lower and upper and node.get("description")):
                    unbounded.append(path)
            for k, v in node.items():
                walk(v, f"{path}.{k}")
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{path}.{i}")

    walk(yaml.safe_load(SCHEMA_PATH.read_text()), "")
    assert not unbounded, unbounded


@pytest.mark.parametrize(
    "change, start, says",
    [
        # the noise rms is dimensionless dT/T per 3' pixel: 35.1 is uK typed; main ran to the end
        (
            {"instrument": {"70GHz": {"noise_rms": {"high": 35.1, "low": 21.9}}}},
            "config key 'instrument.70GHz.noise_rms.high': 35.1: greater than the maximum of 0.01",
            "looks like uK, not dT/T",
        ),
        # H0 typed in km/s/Mpc: main failed inside CAMB ("failed to find end of recombination")
        ({"cosmology": {"h": 72.0}}, "config key 'cosmology.h': 72.0: greater than the maximum", "0.72, not 72"),
        # a beam in degrees: main named scales.fit_offsets_arcmin
        ({"instrument": {"70GHz": {"fwhm_arcmin": 0.23}}}, "config key 'instrument.70GHz.fwhm_arcmin': 0.23: less than", "arcmin, not deg"),
        # a frequency in Hz: main stopped the dry run on a missing counts table
        ({"instrument": {"70GHz": {"frequency_ghz": 7.0e10}}}, "config key 'instrument.70GHz.frequency_ghz'", "GHz"),
        # a flux range in mJy: main failed in rule counts_model
        ({"source_counts": {"s_max_jy": 10000.0}}, "config key 'source_counts.s_max_jy': 10000.0: greater than", "Jy, not mJy"),
    ],
)
def test_a_value_in_the_wrong_unit_is_refused_with_its_unit(good, change, start, says):
    bad = merge(copy.deepcopy(good), change)
    with pytest.raises(ConfigError) as err:
        validate(bad)
    assert str(err.value).startswith(start) and says in str(err.value), err.value


@pytest.mark.parametrize(
    "key, value, rule",
    [
        ("patch.npix", 150_000, "rms_pool"),  # main: "Unable to allocate 149 GiB" in a rule
        ("noise.scanning.nside", 100_000, "hit_map"),  # main: likewise
        ("foregrounds.regions.box_factor", 100, "foreground_pool"),  # the key of the product term's outlier, not npix
    ],
)
def test_a_size_beyond_the_machine_is_refused_with_the_estimate(good, monkeypatch, key, value, rule):
    # The memory of the largest arrays of each kind of job (psng.config.memory.job_memory) against
    # the machine's: a fixed 16 GiB here, so that the test does not depend on the machine.
    import psng.config.schema as schema

    monkeypatch.setattr(schema, "machine_memory", lambda: (16 * 2**30, "test"), raising=False)  # main has none
    ok = validate(copy.deepcopy(good))  # the paper's scale fits in 16 GiB
    bad = copy.deepcopy(ok)
    *parents, last = key.split(".")
    node = bad
    for part in parents:
        node = node[part]
    node[last] = value
    with pytest.raises(ConfigError) as err:
        schema.check(bad)
    text = str(err.value)
    pattern = rf"^config key '{re.escape(key)}': {value}: a {rule} job would hold about [0-9.]+ [TPG]iB of arrays .*more than the 16 GiB"
    assert re.match(pattern, text), text


def test_the_memory_estimate_holds_to_the_measured_peak(good, setup100, patch):
    # psng.config.memory.job_memory is arithmetic on the shapes the jobs allocate; its coefficients
    # must follow the code.  tracemalloc's peak (numpy's arrays included) of a simulate_chunk job
    # (uniform noise, no foregrounds: the workspace term alone) and of a hit map must lie within a
    # factor 2 of the estimate (the estimate is for refusing sizes beyond a machine by orders of
    # magnitude, not for packing jobs).
    import tracemalloc

    from psng.config.memory import SIMULATE_BYTES_PER_PIXEL, job_memory
    from psng.simulation.inputs import SimJob
    from psng.simulation.simulate import simulate_chunk
    from psng.sky.scanning import HIT_MAP_KEYS, ScanStrategy, coarse_hit_map, hit_map

    channel, sky = setup100
    job = SimJob("power", "500mJy", "high", range(2), None)
    simulate_chunk(job, channel, patch, sky, 7, daubechies=good["daubechies"])  # imports and caches, untraced
    tracemalloc.start()
    simulate_chunk(job, channel, patch, sky, 7, daubechies=good["daubechies"])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    estimate = SIMULATE_BYTES_PER_PIXEL * patch.npix**2
    assert estimate / 2 < peak < 2 * estimate, (peak, estimate)

    config = validate(load(REPO / "config" / "test.yaml"))
    scanning = config["noise"]["scanning"]
    hit_map(ScanStrategy(duration_days=1.0), 16)
    tracemalloc.start()
    coarse_hit_map({k: scanning[k] for k in HIT_MAP_KEYS})
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    estimate = job_memory(config)["hit_map"]["bytes"]
    assert estimate / 2 < peak < 2 * estimate, (peak, estimate)


@pytest.mark.parametrize(
    "change, named",
    [
        # Figure 3 draws the fits at this flux limit: main drew a figure with no fit
        ({"flux_limits_jy": [0.5, 1.0], "reporting": {"fit_flux_limit_jy": 0.3}}, "reporting.fit_flux_limit_jy"),
        # Table 4's page picks its rows among the simulated flux limits: main left the row out
        ({"reporting": {"separation_flux_limits_jy": [1.0, 0.25]}}, "reporting.separation_flux_limits_jy.1"),
    ],
)
def test_an_unsimulated_reporting_flux_limit_is_refused_naming_both_keys(good, change, named):
    bad = merge(copy.deepcopy(good), change)
    with pytest.raises(ConfigError) as err:
        validate(bad)
    text = str(err.value)
    assert text.startswith(f"config key '{named}'") and "not simulated: not one of flux_limits_jy" in text, text


def test_a_key_given_twice_names_the_file_and_both_lines(tmp_path):
    # YAML (and Snakemake's loader) silently keeps the last of a key given twice
    path = tmp_path / "twice.yaml"
    path.write_text("seed: 7\nchunk_size: 5\nseed: 8\n")
    with pytest.raises(ConfigError) as err:
        load(path)
    assert str(err.value) == f"config key 'seed': 8: given twice in {path}, line 3 (first at line 1: 7); YAML would keep only the last"
    # nested, in a flow mapping: the key's whole name
    path.write_text("instrument:\n  70GHz: {fwhm_arcmin: 14.0, fwhm_arcmin: 13.0}\n")
    with pytest.raises(ConfigError, match=re.escape(f"config key 'instrument.70GHz.fwhm_arcmin': 13.0: given twice in {path}, line 2")):
        load(path)
    proc = subprocess.run([sys.executable, "-m", "psng.config", str(path)], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 1 and "given twice" in proc.stderr and "line 2" in proc.stderr, proc.stderr


def test_snakemake_refuses_a_key_given_twice_in_any_config_file(tmp_path):
    # The workflow reads again every file Snakemake merged (workflow.configfiles): a --configfile
    # and the Snakefile's own config/config.yaml.  Main planned the run with the last value.
    work = copy_workflow(tmp_path)
    (work / "twice.yaml").write_text("chunk_size: 5\nseed: 7\nseed: 8\n")

    def dry_run(*configfiles):
        cmd = [sys.executable, "-m", "snakemake", "-n", "--cores", "1"] + (["--configfile", *configfiles] if configfiles else [])
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
        return proc.returncode, proc.stdout + proc.stderr

    rc, text = dry_run("config/test.yaml", "twice.yaml")
    assert rc != 0 and "config key 'seed': 8: given twice in" in text and "twice.yaml, line 3 (first at line 2: 7)" in text, text[-2000:]
    default = work / "config" / "config.yaml"
    default.write_text(default.read_text() + "chunk_size: 500\n")  # config.yaml has chunk_size: 1000 already
    rc, text = dry_run()
    assert rc != 0 and "config key 'chunk_size': 500: given twice in config/config.yaml" in text, text[-2000:]


@pytest.mark.parametrize(
    "text, hint",
    [
        ("cosmology: {amplitude: 1.0e6}", "(YAML read 1.0e6 as a string; write 1.0e+6)"),  # no sign in the exponent
        ("source_counts: {s_min_jy: 1e-3}", "(YAML read 1e-3 as a string; write 1.0e-3)"),  # no dot in the mantissa
        ("chunk_size: 1e3", "(YAML read 1e3 as a string; write 1000)"),  # an integer key
        ('patch: {npix: "256"}', "(YAML read '256' as a string: write it without quotes)"),
        ("instrument: {70GHz: {fwhm_arcmin: 14 arcmin}}", "(write the number alone, in the key's unit"),
    ],
)
def test_a_number_yaml_read_as_a_string_says_so(good, tmp_path, text, hint):
    # PyYAML (YAML 1.1) reads 1.0e6 as a string: main said only "not of type 'number'"
    path = tmp_path / "string.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as err:
        validate(merge(copy.deepcopy(good), load(path)))
    assert "not of type" in str(err.value) and hint in str(err.value), err.value


@pytest.mark.parametrize(
    "change, start",
    [
        # the low-noise zone has the more hits: zones swapped ran silently on main
        (
            {"instrument": {"70GHz": {"noise_rms": {"high": 2.19e-5, "low": 3.51e-5}}}},
            "config key 'instrument.70GHz.noise_rms.low': 3.51e-05: above high=2.19e-05",
        ),
        # omch2 < 0: CAMB returned NaN C_l silently, rule optimal_scales then named patch.npix
        ({"cosmology": {"omh2": 0.02}}, "config key 'cosmology.ombh2': 0.024: not below omh2=0.02"),
        # 60.3 spins per pointing period: main stopped rule rms_pool
        ({"noise": {"scanning": {"spin_rpm": 1.005}}}, "config key 'noise.scanning.repointing_hours': 1.0: with spin_rpm=1.005"),
        # main stopped rule foreground_calibration
        ({"foregrounds": {"calibration": {"contrast_bounds": [10.0, 0.05]}}}, "config key 'foregrounds.calibration.contrast_bounds'"),
        # a 4' beam on 3' pixels: the optimal-scale search fails, main's message said "try npix >= 8"
        ({"instrument": {"100GHz": {"fwhm_arcmin": 4.0}}}, "config key 'instrument.100GHz.fwhm_arcmin': 4.0: under 1.5 pixels"),
        # a knee above S_max: rule counts_model failed in scipy ("Residuals are not finite in the initial point")
        ({"counts_models": {"paper_fit": {"s_knee_jy": 20.0}}}, "config key 'counts_models.paper_fit.s_knee_jy': 20.0: above"),
        # chunk labels have 3 digits: main spent minutes on a graph of 50,000 jobs whose 1000th had no rule
        ({"chunk_size": 1, "sets": {"gaussian": {"high": 1500}}}, "config key 'chunk_size': 1: the 1500 patches of sets.gaussian"),
    ],
)
def test_more_run_time_failures_are_caught_up_front(good, change, start):
    bad = merge(copy.deepcopy(good), change)
    with pytest.raises(ConfigError) as err:
        validate(bad)
    assert str(err.value).startswith(start), err.value


def test_a_sphere_b_min_that_leaves_no_region_is_refused_up_front(paper_config):
    # at |b| >= 70 deg no nside-4 superpixel is wholly kept: the sphere's jobs would fail one by one at
    # run time; check() names the key before any job starts, and the default 30 deg passes
    from psng.config.schema import check
    from psng.sphere.regions import Regions

    config = copy.deepcopy(paper_config)
    config["sphere"]["b_min_deg"] = 70.0
    with pytest.raises(ConfigError, match=r"^config key 'sphere\.b_min_deg': 70\.0: leaves no region"):
        check(config)
    config["sphere"]["b_min_deg"] = 30.0
    check(config)
    # the check runs at a coarse nside; where it refuses near the edge, the map's own nside refuses too
    # (a finer grid's pixel centres come closer to each superpixel's edge: never more whole regions)
    coarse, fine = 64 * 4, paper_config["sphere"]["nside"]
    for b_min in (62.0, 64.0, 66.0, 68.0):
        try:
            Regions.build(coarse, b_min, 4)
        except ValueError:
            with pytest.raises(ValueError, match="no superpixel"):
                Regions.build(fine, b_min, 4)
