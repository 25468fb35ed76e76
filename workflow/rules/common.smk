# Configuration checks, wildcard constraints and the plan of the Monte Carlo.

from snakemake.logging import logger

import psng.config.schema as pcfg
import psng.config.models as models
import psng.config.plan as plan
import psng.sky.scanning as scanning
from psng.paper import paper_table_path
from psng.labels import (
    CHANNEL_PATTERN,
    SET_FIT,
    SET_GAUSSIAN,
    SET_POWER,
    CASE_GAUSSIAN,
    CASE_NOSOURCES,
    NOISE_ZONES,
    SIM_SETS,
    case_flux_limit,
    case_label,
)

# The schema (defaults filled in) and the rules across keys: one line per error,
# "config key 'a.b': <value>: <what is wrong>".  First each file Snakemake merged into `config`
# (the Snakefile's configfile where it exists, and each --configfile) is read again by
# psng.config.schema.load, which refuses a key given twice (Snakemake's loader keeps the last).
try:
    for path in workflow.configfiles:
        pcfg.load(path)
    pcfg.validate(config, workflow.source_path("../schemas/config.schema.yaml"))
except pcfg.ConfigError as err:
    raise WorkflowError(f"invalid configuration:\n{err}") from None


# Small aggregation rules (seconds at paper scale, not growing with the Monte Carlo) run on the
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
    sphere_summary,
    report_pages,
    verify_report,
    verify_sphere,
    verify_maps,
    verify,


wildcard_constraints:
    sim_set="|".join(SIM_SETS),
    channel=CHANNEL_PATTERN,
    case=rf"{CASE_GAUSSIAN}|{CASE_NOSOURCES}|\d+mJy",
    zone="|".join(NOISE_ZONES),
    chunk=plan.CHUNK_PATTERN,
    counts_model=r"[A-Za-z0-9_]+",


def background_files(sim_set, channel, case, zone, chunk):
    """The background job's files that a simulate_chunk job reads, or nothing
    (psng.config.plan.shares_background)."""
    if not plan.shares_background(config, sim_set, case):
        return []
    return expand(
        plan.BACKGROUND_FILES, sim_set=sim_set, channel=channel, zone=zone, chunk=chunk
    )


def patch_files(sim_sets=SIM_SETS):
    """Every per-job Parquet file of the Monte Carlo (the plan the readers check them against)."""
    return list(plan.patch_plan(config, sim_sets))


def channel_patch_files(sim_set, channel):
    """The per-job Parquet files of one set and channel."""
    return list(patch_plan_of([sim_set], channel))


def patch_plan_of(sim_sets, channel=None):
    """The plan entries (psng.config.plan.patch_plan) of the sets' patch files, of one channel
    or all: what a reader checks its input files against (psng.io.read_patches).
    Passed through params, so that a change of the plan reruns the reader."""
    return {
        path: entry
        for path, entry in plan.patch_plan(config, sim_sets).items()
        if channel is None or entry["channel"] == channel
    }


#: The instrument keys of a channel that the beam-only scripts use.
BEAM = ("frequency_ghz", "fwhm_arcmin")
#: The keys of the patch block that make its geometry (psng.flatsky.FlatPatch.from_config).
GEOMETRY = ("npix", "pixel_arcmin")


def patch_geometry():
    """The slice of ``patch`` that fixes the patch's pixels and Fourier grid (no border)."""
    return {k: config["patch"][k] for k in GEOMETRY}


def paper_table(name):
    """The path of the paper's table ``name`` (psng.paper.PAPER_TABLES: table1 ... table5)."""
    return paper_table_path(name)


def instrument(channel, keys):
    """The slice of ``instrument.<channel>`` that a script uses (a rule's params hold no more)."""
    return {k: config["instrument"][channel][k] for k in keys}


def frequency_ghz(channel):
    """The channel's frequency (GHz), ``instrument.<channel>.frequency_ghz``."""
    return config["instrument"][channel]["frequency_ghz"]


def flux_range():
    """The flux range of every counts model, ``s_min_jy`` and ``s_max_jy`` of ``source_counts``."""
    return {k: config["source_counts"][k] for k in ("s_min_jy", "s_max_jy")}


def instruments(keys):
    """:func:`instrument` of every channel."""
    return {ch: instrument(ch, keys) for ch in config["channels"]}


def channel_models():
    """Per channel, the counts, foreground and noise models its sky is drawn from, with the
    reason for each fallback (psng.config.models.channel_models): recorded in the tables and summary.
    """
    return {ch: models.channel_models(config, ch) for ch in config["channels"]}


def counts_pairs():
    """(counts model, channel) of every counts model that covers the channel (a cumulant_fit
    model only where its paper table has rows), model-major: the source-only Monte Carlo of
    the counts check and Table 4."""
    return [
        (model, ch)
        for model in config["counts_models"]
        for ch in config["channels"]
        if models.counts_model_covers(config, model, ch)
    ]


def pair_files(pattern):
    """``pattern`` (wildcards counts_model, channel) for every pair of counts_pairs()."""
    models, channels = zip(*counts_pairs())
    return expand(pattern, zip, counts_model=models, channel=channels)


def scanning_channels():
    """The channels whose noise comes from the simulated scan (rms-map pools)."""
    return [
        ch
        for ch in config["channels"]
        if models.noise_model_for(config, ch) == "scanning"
    ]


# Say once, when the workflow is parsed, which channel uses a fallback model and why.
for _models in channel_models().values():
    for _key in ("counts_model_reason", "foreground_model_reason"):
        if _models[_key]:
            logger.info(f"fallback: {_models[_key]}")


# The functions below name other rules' outputs (rules.<name>.output); they are called when
# the rules that use them are parsed, after the rules they name are defined.


def chunk_job_files():
    """Every file that the plan's chunked jobs (rules simulate_chunk, simulate_background) write,
    their logs and benchmarks included, and the folders those files are in."""
    files, folders = [], []
    for rule, outputs in (
        (rules.simulate_chunk, patch_files()),
        (rules.simulate_background, plan.background_plan(config)),
    ):
        patterns = [rule.output[0], rule.log[0], rule.benchmark]
        wildcards = glob_wildcards(rule.output[0], files=outputs)._asdict()
        files += outputs
        for pattern in patterns[1:]:
            files += expand(pattern, zip, **wildcards) if outputs else []
        folders += [str(pattern).split("{")[0].rstrip("/") for pattern in patterns]
    return files, folders


def move_stale_chunks():
    """Move the chunk files of an older plan (another chunk_size, set size, case or channel) out of
    results/patches and results/background, with their logs and benchmarks, into results/stale/:
    so that the readers of results/patches (README) see only this plan's files, and the run's cost
    (results/summary.md) only this plan's jobs.  Run when the workflow starts (onstart: not in a
    dry run, and not in the jobs Snakemake spawns)."""
    import psng.io as psng_io  # (here: the jobs that Snakemake spawns parse this file too)

    files, folders = chunk_job_files()
    stale = psng_io.stale_files(folders, files)
    where = psng_io.move_stale(stale)
    if where:
        logger.warning(
            f"{len(stale)} files of an older plan of the Monte Carlo (another chunk_size, set size, case or "
            f"channel) moved out of {', '.join(sorted(set(folders)))} into {where}/ (rm -r {psng_io.STALE_ROOT} "
            "when they are no longer wanted)"
        )


onstart:
    move_stale_chunks()


def summary_inputs():
    """The inputs of results/summary.md (rule summary; rule sphere_summary adds the sphere's section)."""
    return dict(
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        table1=rules.table1.output.csv,
        table1_explained=rules.table1_explained.output.csv,
        paper_table1=paper_table("table1"),
        table2=rules.table2.output.csv,
        table3=rules.table3.output.csv,
        table5=rules.table5.output.csv,
        recovery=expand(rules.powerlaw_check.output[0], channel=config["channels"]),
        checks=noise_check_file()
        + foreground_outputs()
        + [rules.counts_check.output[0]],
        eq14=rules.eq14_check.output[0],
        verify=rules.verify_report.output[0],
        design=expand(rules.cumulant_fit.output.design, channel=config["channels"]),
        products=[
            rules.table4.output.csv,
            rules.fig2.output[0],
            rules.fig3.output[0],
            rules.example_patches.output[0],
        ],
    )


def counts_file(channel, model=None):
    """The built counts model a channel's simulations draw from."""
    model = model or models.counts_model_for(config, channel)["model"]
    return expand(rules.counts_model.output[0], counts_model=model, channel=channel)[0]


def counts_inputs(wildcards):
    """The data file a counts model is built from (table or paper table), if any."""
    spec = config["counts_models"][wildcards.counts_model]
    freq = frequency_ghz(wildcards.channel)
    if spec["kind"] == "table":
        return models.counts_table_file(spec["table"], freq)
    if spec["kind"] == "cumulant_fit":
        faint = spec["faint_end_table"]
        return [spec["target"]] + (
            [models.counts_table_file(faint, freq)] if faint else []
        )
    return []


def scanning_keys(keys):
    """The ``keys`` of the ``noise.scanning`` block, in its order (noise.model scanning only)."""
    return {k: v for k, v in config["noise"]["scanning"].items() if k in keys}


def scanning_key(key):
    """``noise.scanning.<key>`` (noise.model scanning only)."""
    return config["noise"]["scanning"][key]


def noise_pool(channel):
    """The rms-map pool a channel's noise draws from (scanning model), or nothing."""
    if models.noise_model_for(config, channel) != "scanning":
        return []
    return expand(rules.rms_pool.output[0], channel=channel)


def noise_figure():
    """Figure 1 (the hits of the scan), or nothing (noise.model uniform)."""
    return [rules.fig1.output[0]] if scanning_channels() else []


def noise_check_file():
    """The noise K4 check, or nothing (noise.model uniform)."""
    return [rules.noise_check.output[0]] if scanning_channels() else []


def foreground_pool(sim_set, channel):
    """The foreground region pool a set's patches draw from, or nothing."""
    if not plan.foregrounds_in(config, sim_set):
        return []
    return expand(rules.foreground_pool.output[0], channel=channel)


def foreground_sky():
    """The keys of the foregrounds block that make the region fields."""
    fg = config["foregrounds"]
    return {k: fg[k] for k in ("regions", "realisations_per_region", "components")}


def foreground_model(channel):
    """The foreground model the channel uses: ``foregrounds.model``, or literature where the
    paper_table2 model has no Table 2 row at its frequency (psng.config.models.foreground_model_for).
    """
    return models.foreground_model_for(config, channel)["model"]


def foreground_calibration_file(wildcards):
    """The channel's calibration (model paper_table2), or nothing (model literature, or
    paper_table2 on a channel without a Table 2 row, which falls back to literature)."""
    if foreground_model(wildcards.channel) != "paper_table2":
        return []
    return expand(rules.foreground_calibration.output[0], channel=wildcards.channel)


def foreground_outputs():
    """The foreground check of rule all (needs the fit set's patches)."""
    if not config["foregrounds"]["enabled"]:
        return []
    return [rules.foreground_check.output[0]]


# Users' HEALPix maps (config maps; workflow/rules/maps.smk).
from psng.sphere.checks import map_header
from psng.sphere.maps import MapEntry

MAPS = config["maps"]


def map_entry(name):
    """The ``maps.<name>`` entry (psng.sphere.maps.MapEntry)."""
    return MapEntry.from_config(name, MAPS[name])


def map_keys(*keys):
    """The params function of the slice ``keys`` of a map rule's ``maps.<map_name>`` entry: the
    keys its job reads (psng.sphere.maps.MapEntry.from_config), so that a change of another key,
    or of another map's entry, reruns nothing of it."""
    return lambda w: {k: MAPS[w.map_name][k] for k in keys}


def map_channel(name):
    """The channel of the map ``name``."""
    return MAPS[name]["channel"]


def map_nside(name):
    """The map's nside, from its header (checked with the configuration)."""
    return map_header(config, name)["nside"]


def map_inputs(name, keys=("map", "mask")):
    """The user's files of a map entry that a job reads (``map``: its path; mask, rms where given)."""
    entry = MAPS[name]
    files = {"map": entry["path"], "mask": entry["mask"], "rms": entry["rms"]}
    return {k: files[k] for k in keys if files[k] is not None}


def map_noise_inputs(name):
    """What the map's null draws its noise from: the entry's rms map, or the scan's hit map (the zones)."""
    if MAPS[name]["rms"]:
        return {"rms": MAPS[name]["rms"]}
    return {"hits": rules.hit_map.output[0]}


def map_noise_params(name):
    """The noise keys of a map's null: the channel's zone rms per ``patch.pixel_arcmin`` pixel
    and, without an rms map, ``noise.scanning.low_zone_fraction``."""
    return {
        "noise_rms": config["instrument"][map_channel(name)]["noise_rms"],
        "pixel_arcmin": config["patch"]["pixel_arcmin"],
        "low_zone_fraction": (
            None if MAPS[name]["rms"] else scanning_key("low_zone_fraction")
        ),
    }


def map_spectrum(name):
    """The CMB C_l to 3 nside - 1 of the map's nside (rule sphere_spectrum)."""
    return expand(rules.sphere_spectrum.output[0], nside=map_nside(name))[0]


def map_window_file(name):
    """The pixel window of the map's nside (rule pixel_window), or nothing for a map sampled at pixel centres."""
    if MAPS[name]["sampling"] != "pixel_averaged":
        return []
    return expand(rules.pixel_window.output[0], nside=map_nside(name))[0]


def map_null_files(name):
    """The files of the map's null jobs (rule map_null), one per chunk of realisations."""
    chunks = [plan.chunk_label(i) for i in range(len(map_entry(name).null_chunks))]
    return expand(rules.map_null.output[0], map_name=name, chunk=chunks)


def map_null_realisations(wildcards):
    """The realisations of a map_null job (psng.sphere.maps.MapEntry.null_chunks): with more
    ``null_realisations`` only the new chunks' jobs run."""
    return list(map_entry(wildcards.map_name).null_chunks[int(wildcards.chunk)])


# The full-sky Monte Carlo (config sphere; workflow/rules/sphere.smk, target sphere).
SPHERE = config["sphere"]


def sphere_skies():
    """The sky labels of the spherical Monte Carlo: 0000 ... skies - 1."""
    return [f"{k:04d}" for k in range(SPHERE["skies"])]


def sphere_noise_params(channel):
    """What a channel's noise map is made from (rule sphere_noise's params; the noise file's
    identity, checked by every rule that reads it)."""
    return {
        "seed": config["seed"],
        "scan": config["instrument"][channel]["scan"],
        "scanning": scanning_keys(scanning.STRATEGY_KEYS),
        "low_zone_fraction": scanning_key("low_zone_fraction"),
        "noise_rms": config["instrument"][channel]["noise_rms"],
        "pixel_arcmin": config["patch"]["pixel_arcmin"],
    }


def sphere_files(pattern, **wildcards):
    """``pattern`` for every channel at the configured nside."""
    return expand(
        pattern, channel=config["channels"], nside=SPHERE["nside"], **wildcards
    )


def sphere_keys(*keys):
    """The slice ``keys`` of the ``sphere`` block (a sphere rule's params hold only what its job reads)."""
    return {k: SPHERE[k] for k in keys}


def sphere_foregrounds(channel):
    """What a sphere_sky job's foregrounds are made from (psng.sphere.jobs.sky_job), or None
    without them (``sphere.foregrounds`` or ``foregrounds.enabled`` false): the channel's model,
    the components, the flat box they are matched to (``regions.box_factor`` and the patch's
    geometry)."""
    if not (SPHERE["foregrounds"] and config["foregrounds"]["enabled"]):
        return None
    fg = config["foregrounds"]
    return {
        "model": foreground_model(channel),
        "components": fg["components"],
        "regions": {"box_factor": fg["regions"]["box_factor"]},
        "patch": patch_geometry(),
    }
