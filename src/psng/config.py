"""The workflow configuration: validation and the Monte Carlo plan it implies.

The JSON schema (``workflow/schemas/config.schema.yaml``) checks types, ranges and
unknown keys; :func:`check` adds the rules that span several keys.  Every error names the
offending key and value.
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
from pathlib import Path

import yaml

from .flatsky import FlatPatch
from .labels import CASE_GAUSSIAN, CASE_NOSOURCES, NOISE_ZONES, SIM_SETS, ConfigError, case_flux_limit, case_label

__all__ = [
    "ConfigError",
    "SCHEMA_PATH",
    "PATCH_FILE",
    "BACKGROUND_FILES",
    "shares_background",
    "load",
    "merge",
    "validate",
    "check",
    "optimal_scales_of",
    "cases_of",
    "patch_counts",
    "half_sky_sizes",
    "half_sky_patches",
    "half_sky_size",
    "chunks",
    "patch_plan",
    "counts_model_of",
    "counts_model_covers",
    "counts_model_for",
    "sky_inputs_of",
    "foregrounds_in",
    "foreground_model_of",
    "foreground_model_for",
    "noise_model_for",
    "channel_models",
]

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"
#: One simulation job's Parquet file (the output of rule simulate_chunk; ``chunk`` is 3 digits).
PATCH_FILE = "results/patches/{sim_set}/{channel}/{case}/{zone}/chunk{chunk}.parquet"
#: The two files of one background job (rule simulate_background; psng.simulate.simulate_background):
#: the patches' spectra, and their rows and pixel sums.
BACKGROUND_FILES = (
    "results/background/{sim_set}/{channel}/{zone}/chunk{chunk}.spectra.npy",
    "results/background/{sim_set}/{channel}/{zone}/chunk{chunk}.rows.npz",
)


def load(path: str | Path) -> dict:
    """A YAML config file; a syntax error names the file and the line."""
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "?"
        context = f" ({err.context}, line {err.context_mark.line + 1})" if err.context and err.context_mark else ""
        raise ConfigError(f"{path}, {where}: YAML syntax error: {err.problem}{context}") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: YAML error: {err}") from err
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a config file is a mapping of keys, not a {type(data).__name__}")
    return data


def merge(base: dict, override: dict) -> dict:
    """``override`` merged onto ``base`` key by key, as Snakemake merges ``--configfile``
    onto the ``configfile:`` of the Snakefile (mappings recursively; anything else replaced)."""
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merge(base[key], value)
        else:
            base[key] = value
    return base


def _default_filling(validator_class):
    """The validator filling in each ``default`` of the schema, as
    ``snakemake.utils.validate(set_default=True)`` does (jsonschema FAQ recipe)."""
    from jsonschema import validators

    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, subschema in properties.items():
                if "default" in subschema:
                    instance.setdefault(name, copy.deepcopy(subschema["default"]))
        yield from validate_properties(validator, properties, instance, schema)

    return validators.extend(validator_class, {"properties": set_defaults})


def _key(path) -> str:
    return ".".join(str(p) for p in path) or "(top level)"


def _short(value, width: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 4] + " ..."


def _schema_messages(err) -> list[str]:
    """One jsonschema error as ``config key 'a.b': <value>: <what is wrong>`` lines."""
    path, instance = list(err.absolute_path), err.instance
    if err.validator == "additionalProperties" and err.validator_value is False and isinstance(instance, dict):
        known = list(err.schema.get("properties", {}))
        out = []
        for name in (k for k in instance if k not in known):
            hint = difflib.get_close_matches(str(name), known, n=1)
            what = f"unknown key (did you mean {hint[0]!r}?)" if hint else f"unknown key (known here: {', '.join(known)})"
            out.append(f"config key '{_key(path + [name])}': {_short(instance[name])}: {what}")
        return out
    if err.validator == "required" and isinstance(instance, dict):
        return [f"config key '{_key(path + [name])}': missing: required" for name in err.validator_value if name not in instance]
    if "propertyNames" in err.schema_path:
        what = err.message.removeprefix(repr(instance)).strip()
        return [f"config key '{_key(path + [instance])}': {_short(instance)}: not an allowed name, {what}"]
    if err.validator in ("oneOf", "anyOf"):
        branches = err.validator_value
        if all(set(b) == {"required"} for b in branches):
            options = " | ".join(" + ".join(b["required"]) for b in branches)
            return [f"config key '{_key(path)}': {_short(instance)}: needs exactly one of: {options}"]
        if err.context:
            from jsonschema.exceptions import best_match

            return _schema_messages(best_match(err.context))
    what = err.message.removeprefix(repr(instance)).strip().removeprefix("is ")
    if err.validator == "type" and err.validator_value == "boolean" and str(instance).lower() in ("true", "false"):
        # Snakemake's --config reads only True and False, capitalised, as booleans
        what += f" (on the command line: --config {_key(path)}={str(instance).capitalize()})"
    return [f"config key '{_key(path)}': {_short(instance)}: {what}"]


def validate(config: dict, schema_path: str | Path = SCHEMA_PATH, max_errors: int = 3) -> dict:
    """Check ``config`` against the JSON schema, filling in the schema's defaults (in place,
    as ``snakemake.utils.validate`` does), then :func:`check`.  Raises :class:`ConfigError`:
    one line per error (at most ``max_errors``), ``config key 'a.b': <value>: <what is wrong>``."""
    import jsonschema

    with open(schema_path) as f:
        schema = yaml.safe_load(f)
    validator = _default_filling(jsonschema.Draft202012Validator)(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: [str(p) for p in e.absolute_path])
    lines = list(dict.fromkeys(line for e in errors for line in _schema_messages(e)))
    if lines:
        more = f" (and {len(lines) - max_errors} more)" if len(lines) > max_errors else ""
        raise ConfigError("\n".join(lines[:max_errors]) + more)
    check(config)
    return config


#: R_opt / gamma of MHW1 is below sqrt(3), its white-noise limit (the CMB's red spectrum
#: lowers it): a fit offset below -sqrt(3) gamma makes a fit scale <= 0 whatever the noise.
MHW1_MAX_R_OVER_GAMMA = math.sqrt(3.0)
#: Below this many beam FWHM across, the patch is too small for the optimal-scale search of
#: MHW1-3 (the amplification grows up to the edge of the search); from about 4 to 6 FWHM it
#: depends on the noise, and rule optimal_scales says.
MIN_PATCH_FWHM, SAFE_PATCH_FWHM = 3.5, 6.0


def _even_ceil(x: float) -> int:
    n = math.ceil(x - 1e-9)
    return n + (n % 2)


def check(config: dict) -> None:
    """Rules across keys, and values the schema cannot see fail; raise :class:`ConfigError`
    as ``config key 'a.b': <value>: <what is wrong>``."""
    for i, ch in enumerate(config["channels"]):
        if ch not in config["instrument"]:
            defined = ", ".join(config["instrument"])
            raise ConfigError(f"config key 'channels.{i}': {ch!r}: not defined in 'instrument' (defined: {defined})")
    for ch in config["channels"]:
        if noise_model_for(config, ch) == "scanning":
            if "scan" not in config["instrument"][ch]:
                raise ConfigError(f"config key 'instrument.{ch}.scan': missing: noise.model 'scanning' needs each channel's horns")
            if "scanning" not in config["noise"]:
                raise ConfigError(f"config key 'noise.scanning': missing: instrument.{ch}.noise_model 'scanning' needs it")
    counts = config["source_counts"]
    if counts["model"] not in config["counts_models"]:
        defined = ", ".join(config["counts_models"])
        raise ConfigError(f"config key 'source_counts.model': {counts['model']!r}: not defined in 'counts_models' (defined: {defined})")
    fallback = counts["fallback_model"]
    if fallback not in config["counts_models"]:
        defined = ", ".join(config["counts_models"])
        raise ConfigError(f"config key 'source_counts.fallback_model': {fallback!r}: not defined in 'counts_models' (defined: {defined})")
    if config["counts_models"][fallback]["kind"] == "cumulant_fit":
        raise ConfigError(
            f"config key 'source_counts.fallback_model': {fallback!r}: a cumulant_fit model is fitted to paper rows, so it "
            "cannot stand in for a channel without them (use a table or power_law model, e.g. dezotti2005)"
        )
    if counts["s_min_jy"] >= counts["s_max_jy"]:
        raise ConfigError(f"config key 'source_counts.s_min_jy': {counts['s_min_jy']}: must be below s_max_jy={counts['s_max_jy']}")
    labels = {}
    for i, flux in enumerate(config["flux_limits_jy"]):
        if flux <= 0:
            raise ConfigError(f"config key 'flux_limits_jy.{i}': {flux}: must be > 0 Jy")
        if flux > counts["s_max_jy"]:
            raise ConfigError(f"config key 'flux_limits_jy.{i}': {flux}: above source_counts.s_max_jy={counts['s_max_jy']}")
        try:
            label = case_label(flux)
        except ConfigError:
            raise ConfigError(f"config key 'flux_limits_jy.{i}': {flux}: not a whole number of mJy (case names are whole mJy)") from None
        if label in labels:
            raise ConfigError(f"config key 'flux_limits_jy.{i}': {flux}: the same case {label} as {labels[label]}")
        labels[label] = flux
    s_max = counts["s_max_jy"]
    for i, flux in enumerate(config["powerlaw_check"]["flux_limits_jy"]):
        if flux > s_max:
            raise ConfigError(
                f"config key 'powerlaw_check.flux_limits_jy.{i}': {flux}: above source_counts.s_max_jy={s_max} (no source above it)"
            )
    for key in ("flux_limits_jy", "separation_flux_limits_jy"):
        for i, flux in enumerate(config["reporting"][key]):
            if flux > s_max:
                raise ConfigError(f"config key 'reporting.{key}.{i}': {flux}: above source_counts.s_max_jy={s_max} (no source above it)")
    fit_flux = config["reporting"]["fit_flux_limit_jy"]
    if fit_flux > s_max:
        raise ConfigError(f"config key 'reporting.fit_flux_limit_jy': {fit_flux}: above source_counts.s_max_jy={s_max}")
    half_skies = config["sets"]["fit"]["half_skies"]
    if half_skies < 2:
        raise ConfigError(f"config key 'sets.fit.half_skies': {half_skies}: an rms over half skies (Tables 2, 3, 5) needs at least 2")
    npix, pixel = config["patch"]["npix"], config["patch"]["pixel_arcmin"]
    border = config["patch"]["border_pixels"]
    if 2 * border >= npix:
        raise ConfigError(f"config key 'patch.border_pixels': {border}: leaves no pixels in a {npix}-pixel patch")
    _check_daubechies(config["daubechies"], npix)
    offsets = config["scales"]["fit_offsets_arcmin"]
    for ch in config["channels"]:
        fwhm = config["instrument"][ch]["fwhm_arcmin"]
        if npix * pixel < MIN_PATCH_FWHM * fwhm:
            raise ConfigError(
                f"config key 'patch.npix': {npix}: a {npix * pixel:g}' patch is under {MIN_PATCH_FWHM} beams of {ch} (FWHM {fwhm}'), "
                f"too small for the MHW optimal scales: needs npix >= {_even_ceil(MIN_PATCH_FWHM * fwhm / pixel)} "
                f"(from about {_even_ceil(SAFE_PATCH_FWHM * fwhm / pixel)}, {SAFE_PATCH_FWHM:g} FWHM, at any noise)"
            )
        r_max = MHW1_MAX_R_OVER_GAMMA * fwhm / math.sqrt(8.0 * math.log(2.0)) + 0.005  # R_opt is rounded to 0.01'
        if min(offsets) + r_max <= 0:
            raise ConfigError(
                f"config key 'scales.fit_offsets_arcmin': {offsets}: offset {min(offsets)}' makes the MHW1 fit scale of {ch} <= 0 "
                f"(its R_opt is below sqrt(3) gamma = {r_max:.2f}')"
            )
    weights = config["scales"]["noise_zone_weights"]
    if sum(weights.values()) <= 0:
        raise ConfigError(f"config key 'scales.noise_zone_weights': {weights}: must not all be zero")
    for name, entry in config["maps"].items():
        map_header(config, name, entry)


def map_header(config: dict, name: str, entry: dict | None = None, root: str | Path = ".") -> dict:
    """Check the ``maps.<name>`` entry against the other keys and the headers of its files
    (read without the data) and return the map's header (:func:`psng.healpix.read_header`);
    raise :class:`ConfigError` naming the key."""
    from .healpix import MIN_NSIDE, MapFileError, read_header

    entry = config["maps"][name] if entry is None else entry
    key = f"maps.{name}"
    if name == "pixel_window":
        raise ConfigError(f"config key '{key}': {name!r}: the name of the pixel windows' directory (results/maps/pixel_window): rename it")
    channel = entry["channel"]
    if channel not in config["instrument"]:
        defined = ", ".join(config["instrument"])
        raise ConfigError(f"config key '{key}.channel': {channel!r}: not defined in 'instrument' (defined: {defined})")
    if channel not in config["channels"]:
        raise ConfigError(
            f"config key '{key}.channel': {channel!r}: not in 'channels' ({', '.join(config['channels'])}): the map's scales and "
            "combined statistic come from the channel's simulations; add it to 'channels'"
        )
    s_max = config["source_counts"]["s_max_jy"]
    if entry["flux_limit_jy"] > s_max:
        raise ConfigError(f"config key '{key}.flux_limit_jy': {entry['flux_limit_jy']}: above source_counts.s_max_jy={s_max}")
    npix = config["patch"]["npix"]
    if 2 * entry["border_pixels"] >= npix:
        raise ConfigError(f"config key '{key}.border_pixels': {entry['border_pixels']}: leaves no pixels in a {npix}-pixel patch")
    try:
        header = read_header(Path(root) / entry["path"])
    except MapFileError as err:
        raise ConfigError(f"config key '{key}.path': {entry['path']!r}: {err.reason}") from None
    if header["nside"] < MIN_NSIDE:
        raise ConfigError(
            f"config key '{key}.path': {entry['path']!r}: nside {header['nside']} is below {MIN_NSIDE} "
            f"(HEALPix pixels coarser than the patches' {config['patch']['pixel_arcmin']}' pixels)"
        )
    if header["coordsys"] not in ("G", "GALACTIC"):
        coordsys = header["coordsys"]
        raise ConfigError(f"config key '{key}.path': {entry['path']!r}: COORDSYS {coordsys!r}: the tiling needs Galactic coordinates")
    for other in ("mask", "rms"):
        if entry[other] is None:
            continue
        try:
            head = read_header(Path(root) / entry[other])
        except MapFileError as err:
            raise ConfigError(f"config key '{key}.{other}': {entry[other]!r}: {err.reason}") from None
        if head["nside"] != header["nside"]:
            raise ConfigError(f"config key '{key}.{other}': {entry[other]!r}: nside {head['nside']}, the map's is {header['nside']}")
    if entry["rms"] is None and "scanning" not in config["noise"]:
        raise ConfigError(f"config key '{key}.rms': null: the channel's noise zones need the 'noise.scanning' block (or give an rms map)")
    return header


def _check_daubechies(wavelets, npix: int) -> None:
    import pywt

    known = pywt.wavelist(kind="discrete")
    for i, name in enumerate(wavelets):
        if name not in known:
            dbs = [w for w in known if w.startswith("db")]
            raise ConfigError(f"config key 'daubechies.{i}': {name!r}: not a PyWavelets Daubechies wavelet ({dbs[0]} ... {dbs[-1]})")
        taps = pywt.Wavelet(name).dec_len
        if pywt.dwt_max_level(npix, taps) < 1:
            need = 2 * (taps - 1)
            raise ConfigError(
                f"config key 'patch.npix': {npix}: too small for one level of the {name} DWT ({taps} taps): needs npix >= {need}"
            )


def optimal_scales_of(patch: FlatPatch, cl, channel: str, fwhm_arcmin: float, noise_variance: float, fit_offsets_arcmin) -> dict:
    """:func:`psng.wavelets.channel_optimal_scales` of a channel, a failure of the search
    raised as :class:`ConfigError` naming the key to change (rule optimal_scales)."""
    from .wavelets import beam_sigma_arcmin, channel_optimal_scales

    try:
        return channel_optimal_scales(patch, cl, beam_sigma_arcmin(fwhm_arcmin), noise_variance, fit_offsets_arcmin)
    except ValueError as err:
        if "fit scales" in str(err):
            raise ConfigError(f"config key 'scales.fit_offsets_arcmin': {list(fit_offsets_arcmin)}: {channel}: {err}") from err
        if "edge of beta range" in str(err):
            side = patch.npix * patch.pixel_arcmin
            raise ConfigError(
                f"config key 'patch.npix': {patch.npix}: {channel}: {err}: a {side:g}' patch is {side / fwhm_arcmin:.1f} beams "
                f"(FWHM {fwhm_arcmin}') "
                f"across, too small for this noise: try npix >= {_even_ceil(SAFE_PATCH_FWHM * fwhm_arcmin / patch.pixel_arcmin)}"
            ) from err
        raise


def cases_of(config: dict, sim_set: str) -> list[str]:
    """The cases simulated in a set: the Gaussian set holds only ``gaussian``; the power set
    also holds ``nosources`` (the same sky as every flux-limit case of the set, less the
    sources: the false-alarm rate of the tests on an independent non-source sky)."""
    if sim_set == "gaussian":
        return [CASE_GAUSSIAN]
    flux_cases = [case_label(f) for f in sorted(config["flux_limits_jy"])]
    return [CASE_NOSOURCES] + flux_cases if sim_set == "power" else flux_cases


def shares_background(config: dict, sim_set: str, case: str) -> bool:
    """Whether the job of ``case`` reads its patches' CMB, noise and foregrounds from the set's
    background job (``share_background``): the cases with a flux limit, whose skies differ
    only in their sources.  The gaussian set has one case, and ``nosources`` draws its own (it
    would otherwise depend on the counts model, through the sources' pixels of the files)."""
    return bool(config.get("share_background", True)) and sim_set != "gaussian" and case_flux_limit(case) is not None


def patch_counts(config: dict, sim_set: str) -> dict:
    """Patches per zone of one case of ``sim_set``, and the half-sky size per zone (fit set)."""
    sets = config["sets"]
    if sim_set == "fit":
        return {z: sets["fit"]["half_skies"] * n for z, n in half_sky_sizes(config).items()}
    return {z: sets[sim_set][z] for z in NOISE_ZONES}


def half_sky_sizes(config: dict) -> dict:
    """Patches per noise zone of one half sky of the fit set (the paper's 84 + 42)."""
    return {zone: config["sets"]["fit"][zone] for zone in NOISE_ZONES}


def half_sky_patches(config: dict) -> int:
    """Patches of one half sky of the fit set, all zones (the paper's 126)."""
    return sum(half_sky_sizes(config).values())


def half_sky_size(config: dict, sim_set: str, zone: str) -> int | None:
    """The half-sky size of a job's zone: its patches ``h * size ...`` are half sky h (fit set only)."""
    return half_sky_sizes(config)[zone] if sim_set == "fit" else None


def chunks(n_patches: int, chunk_size: int) -> list[range]:
    """Consecutive patch ranges of at most ``chunk_size`` patches."""
    return [range(start, min(start + chunk_size, n_patches)) for start in range(0, n_patches, chunk_size)]


def patch_plan(config: dict, sim_sets=None) -> dict[str, dict]:
    """Every per-job Parquet file of the Monte Carlo and what it holds, in the workflow's order:
    ``results/patches/<set>/<channel>/<case>/<zone>/chunkNNN.parquet`` -> ``sim_set``,
    ``channel``, ``case``, ``zone`` and ``patches`` ([start, stop)).  The workflow's file list
    (``patch_files`` in ``common.smk``) and the readers' check (:func:`psng.io.verify_patches`)
    both come from here."""
    plan = {}
    for sim_set in SIM_SETS if sim_sets is None else sim_sets:
        counts = patch_counts(config, sim_set)
        for channel in config["channels"]:
            for case in cases_of(config, sim_set):
                for zone in NOISE_ZONES:
                    for i, r in enumerate(chunks(counts[zone], config["chunk_size"])):
                        path = PATCH_FILE.format(sim_set=sim_set, channel=channel, case=case, zone=zone, chunk=f"{i:03d}")
                        plan[path] = {"sim_set": sim_set, "channel": channel, "case": case, "zone": zone, "patches": [r.start, r.stop]}
    return plan


def counts_model_of(config: dict, model: str, channel: str, root: str | Path = "."):
    """Build counts model ``model`` (an entry of ``counts_models``) for ``channel``:
    returns the :class:`psng.counts.SourceCounts` and a dict describing it."""
    from .calibration import build_model

    if model not in config["counts_models"]:
        raise ConfigError(f"unknown counts model {model!r} (defined in 'counts_models': {', '.join(config['counts_models'])})")
    frequency_ghz = float(config["instrument"][channel]["frequency_ghz"])
    flux_range = config["source_counts"]
    return build_model(
        config["counts_models"][model],
        model,
        frequency_ghz,
        FlatPatch.from_config(config["patch"]).pixel_area_sr,
        flux_range["s_min_jy"],
        flux_range["s_max_jy"],
        root,
    )


@functools.lru_cache(maxsize=32)
def _paper_table(path: str):
    """A paper table (CSV with ``#`` comments), read once per process."""
    import pandas as pd

    return pd.read_csv(path, comment="#")


def _channel(config: dict, channel: str):
    from .instrument import Channel

    return Channel.from_config(channel, config["instrument"][channel])


def _choice(model: str, configured: str, reason: str | None = None) -> dict:
    return {"model": model, "configured": configured, "fallback": reason is not None, "reason": reason}


def counts_model_covers(config: dict, model: str, channel: str, root: str | Path = ".") -> bool:
    """Whether counts model ``model`` (an entry of ``counts_models``) can be built for ``channel``:
    a ``cumulant_fit`` model only where its paper table ``target`` has rows at the channel's
    frequency (:meth:`psng.instrument.Channel.paper_rows`); ``table`` and ``power_law`` models
    everywhere (a ``table`` needs its file at the frequency, which the workflow names if missing)."""
    spec = config["counts_models"][model]
    if spec["kind"] != "cumulant_fit":
        return True
    return not _channel(config, channel).paper_rows(_paper_table(str(Path(root) / spec["target"]))).empty


def counts_model_for(config: dict, channel: str, model: str | None = None, root: str | Path = ".") -> dict:
    """The counts model ``channel`` actually uses in place of ``model`` (default
    ``source_counts.model``): ``model`` itself where it covers the channel
    (:func:`counts_model_covers`), else ``source_counts.fallback_model`` (default
    ``dezotti2005``).  Returns ``{"model", "configured", "fallback", "reason"}``; ``reason``
    (None unless ``fallback``) says why, naming the table and the key."""
    configured = config["source_counts"]["model"] if model is None else model
    if counts_model_covers(config, configured, channel, root):
        return _choice(configured, configured)
    fallback = config["source_counts"]["fallback_model"]
    target = config["counts_models"][configured]["target"]
    frequency = config["instrument"][channel]["frequency_ghz"]
    reason = (
        f"{channel}: counts model {configured!r} is fitted to {target}, which has no row at {frequency:g} GHz: "
        f"using source_counts.fallback_model {fallback!r}"
    )
    return _choice(fallback, configured, reason)


def foreground_model_for(config: dict, channel: str, root: str | Path = ".") -> dict:
    """The foreground model ``channel`` actually uses: ``foregrounds.model``, except that
    ``paper_table2`` on a channel without a Galactic-foreground row in its calibration target
    (``foregrounds.calibration.target``, the paper's Table 2, rows matched by
    :meth:`psng.instrument.Channel.paper_rows`) falls back to ``literature`` (the components as
    configured, uncalibrated).  Returns ``{"model", "configured", "fallback", "reason"}``."""
    from .foreground_calibration import TABLE2_ROW

    fg = config["foregrounds"]
    configured = fg["model"]
    if configured != "paper_table2":
        return _choice(configured, configured)
    target = fg["calibration"]["target"]
    rows = _channel(config, channel).paper_rows(_paper_table(str(Path(root) / target)))
    if (rows.component == TABLE2_ROW).any():
        return _choice(configured, configured)
    frequency = config["instrument"][channel]["frequency_ghz"]
    reason = (
        f"{channel}: foreground model 'paper_table2' is calibrated on {target}, which has no {TABLE2_ROW!r} row at "
        f"{frequency:g} GHz: using the 'literature' components (uncalibrated)"
    )
    return _choice("literature", configured, reason)


def noise_model_for(config: dict, channel: str) -> str:
    """The noise model of ``channel``'s patches: ``instrument.<channel>.noise_model`` where set,
    else ``noise.model`` (``scanning`` or ``uniform``)."""
    own = config["instrument"][channel]["noise_model"]
    return config["noise"]["model"] if own is None else own


def channel_models(config: dict, channel: str, root: str | Path = ".") -> dict:
    """What ``channel``'s sky is actually drawn from, for the outputs that record it:
    ``counts_model``, ``foreground_model`` (``none`` where foregrounds are disabled) and
    ``noise_model``, each fallback with its reason (``counts_model_reason``,
    ``foreground_model_reason``: '' where the configured model is used)."""
    counts = counts_model_for(config, channel, root=root)
    if config["foregrounds"]["enabled"]:
        fg = foreground_model_for(config, channel, root=root)
    else:
        fg = _choice("none", "none")
    return {
        "counts_model": counts["model"],
        "counts_model_reason": counts["reason"] or "",
        "foreground_model": fg["model"],
        "foreground_model_reason": fg["reason"] or "",
        "noise_model": noise_model_for(config, channel),
    }


def sky_inputs_of(config: dict, channel: str, cl, root: str | Path = ".", foregrounds=None):
    """A channel of ``config`` and what its patches are drawn from, built without the workflow
    (tests, benchmarks): its :class:`psng.instrument.Channel` and a
    :class:`psng.simulate.SkyInputs` of the C_l ``cl``, the optimal scales (eqs 6-7), the counts
    model ``source_counts.model`` and uniform noise of the zone rms (a scanning pool map costs
    the same per patch); ``foregrounds``: an optional region pool."""
    from .instrument import Channel, noise_model
    from .simulate import SkyInputs
    from .wavelets import mixed_noise_variance

    patch = FlatPatch.from_config(config["patch"])
    ch = Channel.from_config(channel, config["instrument"][channel])
    variance = mixed_noise_variance(ch.noise_rms, config["scales"]["noise_zone_weights"])
    scales = optimal_scales_of(patch, cl, channel, ch.fwhm_arcmin, variance, config["scales"]["fit_offsets_arcmin"])
    counts, _ = counts_model_of(config, counts_model_for(config, channel, root=root)["model"], channel, root)
    return ch, SkyInputs(cl=cl, scales=scales, noise=noise_model("uniform", ch, patch), counts=counts, foregrounds=foregrounds)


def foregrounds_in(config: dict, sim_set: str) -> bool:
    """Whether the patches of ``sim_set`` hold Galactic foregrounds: the power and fit sets
    do when ``foregrounds.enabled``; the gaussian set (CMB + noise) never does."""
    return bool(config["foregrounds"]["enabled"]) and sim_set != "gaussian"


def foreground_model_of(config: dict):
    """The components and regions of the ``foregrounds`` block."""
    from .foregrounds import ForegroundComponent, high_latitude_regions

    fg = config["foregrounds"]
    try:
        components = [ForegroundComponent.from_config(name, spec) for name, spec in fg["components"].items()]
        regions = high_latitude_regions(fg["regions"]["b_min_deg"], fg["regions"]["band_deg"])
    except ValueError as err:
        raise ConfigError(f"config key 'foregrounds': {err}") from err
    return components, regions


def main(argv=None) -> int:
    """``python -m psng.config [FILE ...]``: check config files as the workflow would, each
    merged onto ``config/config.yaml`` (as ``snakemake --configfile FILE`` merges it); errors
    (YAML syntax with file and line, or ``config key ...``) on stderr, exit status 1."""
    import sys

    files = list(sys.argv[1:] if argv is None else argv)
    default = SCHEMA_PATH.parents[2] / "config" / "config.yaml"
    try:
        config = load(default)
        for path in files:
            merge(config, load(path))
        validate(config)
    except ConfigError as err:
        print(f"{' + '.join(map(str, [default, *files]))}:\n{err}", file=sys.stderr)
        return 1
    print(f"valid: {' + '.join(map(str, [default, *files]))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
