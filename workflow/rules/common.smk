# Configuration checks, wildcard constraints and the plan of the Monte Carlo.
import psng.config as pcfg
from psng.labels import (
    CASE_GAUSSIAN,
    CASE_NOSOURCES,
    NOISE_ZONES,
    SIM_SETS,
    case_flux_limit,
    case_label,
)

# The schema (defaults filled in) and the rules across keys: one line per error,
# "config key 'a.b': <value>: <what is wrong>".
try:
    pcfg.validate(config, workflow.source_path("../schemas/config.schema.yaml"))
except pcfg.ConfigError as err:
    raise WorkflowError(f"invalid configuration:\n{err}") from None


# Small aggregation rules (under 3 s at paper scale, not growing with the Monte Carlo) run on the
# launching node under a cluster executor; the rules that read the patch sets go to the cluster.
localrules:
    counts_model,
    optimal_scales,
    foreground_calibration,
    foreground_pool,
    example_patches,
    fig1,
    fig2,
    fig3,
    table3,
    table5,
    summary,
    report_pages,


wildcard_constraints:
    sim_set="|".join(SIM_SETS),
    channel=r"\d+GHz",
    case=rf"{CASE_GAUSSIAN}|{CASE_NOSOURCES}|\d+mJy",
    zone="|".join(NOISE_ZONES),
    chunk=r"\d{3}",
    counts_model=r"[A-Za-z0-9_]+",


def chunk_ranges(sim_set, zone):
    """Patch ranges of the jobs of one (set, zone), for every case of the set."""
    n = pcfg.patch_counts(config, sim_set)[zone]
    return pcfg.chunks(n, config["chunk_size"])


def patch_files(sim_sets=SIM_SETS):
    """Every per-job Parquet file of the Monte Carlo (the plan the readers check them against)."""
    return list(pcfg.patch_plan(config, sim_sets))


def channel_patch_files(sim_set, channel):
    """The per-job Parquet files of one set and channel."""
    return [f for f in patch_files([sim_set]) if f"/{channel}/" in f]


#: The instrument keys of a channel that the beam-only scripts use.
BEAM = ("frequency_ghz", "fwhm_arcmin")


def instrument(channel, keys):
    """The slice of ``instrument.<channel>`` that a script uses (a rule's params hold no more)."""
    return {k: config["instrument"][channel][k] for k in keys}


def instruments(keys):
    """:func:`instrument` of every channel."""
    return {ch: instrument(ch, keys) for ch in config["channels"]}


# The functions below name other rules' outputs (rules.<name>.output); they are called when
# the rules that use them are parsed, after the rules they name are defined.


def counts_file(channel, model=None):
    """The built counts model a channel's simulations draw from."""
    model = model or config["source_counts"]["model"]
    return expand(rules.counts_model.output[0], counts_model=model, channel=channel)[0]


def counts_inputs(wildcards):
    """The data file a counts model is built from (table or paper table), if any."""
    spec = config["counts_models"][wildcards.counts_model]
    if spec["kind"] == "table":
        freq = config["instrument"][wildcards.channel]["frequency_ghz"]
        return spec["table"].format(frequency=int(round(freq)))
    if spec["kind"] == "cumulant_fit":
        freq = config["instrument"][wildcards.channel]["frequency_ghz"]
        faint = spec["faint_end_table"]
        return [spec["target"]] + (
            [faint.format(frequency=int(round(freq)))] if faint else []
        )
    return []


def scanning_keys(exclude):
    """The ``noise.scanning`` block less the keys ``exclude`` (noise.model scanning only)."""
    return {k: v for k, v in config["noise"]["scanning"].items() if k not in exclude}


def noise_pool(channel):
    """The rms-map pool a channel's noise draws from (scanning model), or nothing."""
    if config["noise"]["model"] != "scanning":
        return []
    return expand(rules.rms_pool.output[0], channel=channel)


def noise_figure():
    """Figure 1 (the hits of the scan), or nothing (noise.model uniform)."""
    return [rules.fig1.output[0]] if config["noise"]["model"] == "scanning" else []


def noise_check_file():
    """The noise K4 check, or nothing (noise.model uniform)."""
    return (
        [rules.noise_check.output[0]] if config["noise"]["model"] == "scanning" else []
    )


def foreground_pool(sim_set, channel):
    """The foreground region pool a set's patches draw from, or nothing."""
    if not pcfg.foregrounds_in(config, sim_set):
        return []
    return expand(rules.foreground_pool.output[0], channel=channel)


def foreground_sky():
    """The keys of the foregrounds block that make the region fields."""
    fg = config["foregrounds"]
    return {k: fg[k] for k in ("regions", "realisations_per_region", "components")}


def foreground_calibration_file(wildcards):
    """The channel's calibration (model paper_table2), or nothing (model literature)."""
    if config["foregrounds"]["model"] != "paper_table2":
        return []
    return expand(rules.foreground_calibration.output[0], channel=wildcards.channel)


def foreground_outputs():
    """The foreground check of rule all (needs the fit set's patches)."""
    if not config["foregrounds"]["enabled"]:
        return []
    return [rules.foreground_check.output[0]]
