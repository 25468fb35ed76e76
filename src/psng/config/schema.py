"""The workflow configuration file: its schema, its defaults and the rules across keys.

The JSON schema (``workflow/schemas/config.schema.yaml``) checks types, ranges and keys and fills in defaults;
:func:`validate` refuses NaN and inf, :func:`load` a key given twice, :func:`check` adds the cross-key rules and
memory.  Errors read ``config key 'a.b': <value>: <what is wrong>``; ``python -m psng.config FILE`` checks a file.
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
import os
import re
from pathlib import Path

import yaml

from psng.config import memory, plan
from psng.config.models import MHW1_MAX_R_OVER_GAMMA, MIN_BEAM_PIXELS, MIN_PATCH_FWHM, SAFE_PATCH_FWHM, even_ceil, noise_model_for
from psng.labels import NOISE_ZONES, SET_FIT, SIM_SETS, ConfigError, case_label
from psng.sphere.checks import map_values

__all__ = ["ConfigError", "REPO_ROOT", "SCHEMA_PATH", "DEFAULT_CONFIG", "load", "merge", "validate", "check", "machine_memory"]

#: The checkout this package was installed from (editable install): the schema and config/ are there.
REPO_ROOT = Path(__file__).resolve().parents[3]
SCHEMA_PATH = REPO_ROOT / "workflow" / "schemas" / "config.schema.yaml"
#: The workflow's own config file, onto which ``--configfile`` files are merged.
DEFAULT_CONFIG = REPO_ROOT / "config" / "config.yaml"


class _Loader(yaml.SafeLoader):
    """PyYAML's SafeLoader that refuses a key given twice in one mapping (YAML keeps the last)."""

    def compose_document(self):
        node = super().compose_document()
        _refuse_duplicate_keys(node, [], self.name, set())
        return node


def _node_text(node) -> str:
    if isinstance(node, yaml.ScalarNode):
        return _short(node.value) if node.style in ("'", '"') else node.value
    return "{...}" if isinstance(node, yaml.MappingNode) else "[...]"


def _refuse_duplicate_keys(node, path: list, name: str, seen: set) -> None:
    """A :class:`ConfigError` at the first key given twice in a mapping under ``node``, naming
    the key, the file and both lines."""
    if id(node) in seen:  # an alias: its anchor's node, walked already
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first = {}
        for key_node, value_node in node.value:
            key = key_node.value if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge" else None
            if key is not None and key in first:
                line, before = first[key][0].start_mark.line + 1, _node_text(first[key][1])
                raise ConfigError(
                    f"config key '{_key(path + [key])}': {_node_text(value_node)}: given twice in {name}, line "
                    f"{key_node.start_mark.line + 1} (first at line {line}: {before}); YAML would keep only the last"
                )
            if key is not None:
                first[key] = (key_node, value_node)
            _refuse_duplicate_keys(value_node, path + [key_node.value if key is not None else "?"], name, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _refuse_duplicate_keys(item, path + [i], name, seen)


def load(path: str | Path) -> dict:
    """A YAML config file, read as a mapping of keys; a syntax error or a key given twice names the file and line.

    Parameters
    ----------
    path : str or pathlib.Path
        The YAML file.

    Returns
    -------
    dict
        The file's keys (empty for an empty file), not yet validated nor filled with defaults.

    Raises
    ------
    ConfigError
        If the file is not valid YAML (the message names the file, line and column), its top
        level is not a mapping, or a key is given twice in one mapping (the message names the
        key, the file and both lines: YAML would silently keep the last).
    """
    try:
        with open(path) as f:
            data = yaml.load(f, Loader=_Loader)  # a SafeLoader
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
    """``override`` merged onto ``base`` key by key, as Snakemake merges ``--configfile``.

    Snakemake merges a ``--configfile`` onto the ``configfile:`` of the Snakefile the same way:
    mappings recursively, anything else replaced.

    Parameters
    ----------
    base : dict
        The config merged onto; changed in place.
    override : dict
        The keys that win.

    Returns
    -------
    dict
        ``base``, itself, with ``override`` merged in.

    Examples
    --------
    >>> from psng.config.schema import merge
    >>> merge({"sets": {"fit": 252, "power": 1000}, "seed": 1}, {"sets": {"fit": 10}})
    {'sets': {'fit': 10, 'power': 1000}, 'seed': 1}
    """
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
    types = err.validator_value if isinstance(err.validator_value, list) else [err.validator_value]
    if err.validator == "type" and isinstance(instance, str) and {"number", "integer"} & set(types):
        what += _string_number_hint(instance, "number" in types)
    if err.validator in _RANGE_VALIDATORS and err.schema.get("description"):
        what += f" ({err.schema['description']})"  # the unit, and why the range
    return [f"config key '{_key(path)}': {_short(instance)}: {what}"]


_RANGE_VALIDATORS = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")
#: A number with an exponent, as Python reads it; YAML 1.1 (PyYAML) reads one as a number only
#: with a dot in its mantissa and a sign in its exponent (1.0e+6, not 1.0e6 nor 1e-6).
_EXPONENT = re.compile(r"([-+]?(?:\d+\.?\d*|\.\d+))[eE]([-+]?)(\d+)")
#: A number followed by something else, e.g. a unit ("35 uK", "14'").
_NUMBER_AND_MORE = re.compile(r"\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*\S")


def _string_number_hint(text: str, real: bool) -> str:
    """Why a number-like string is a string, and how to write the number (for a type error)."""
    try:
        number = float(text)
    except ValueError:
        if _NUMBER_AND_MORE.match(text):
            return " (write the number alone, in the key's unit: config/README.md)"
        return ""
    exp = _EXPONENT.fullmatch(text.strip())
    if not math.isfinite(number) or not exp:
        return f" (YAML read {text!r} as a string: write it without quotes)" if math.isfinite(number) else ""
    if not real and number.is_integer():
        return f" (YAML read {text} as a string; write {int(number)})"
    mantissa = exp[1] if "." in exp[1] else exp[1] + ".0"
    return f" (YAML read {text} as a string; write {mantissa}e{exp[2] or '+'}{exp[3]})"


def _non_finite(value, path: tuple = ()):
    """``config key`` lines for every NaN or infinite number under ``value``: they pass every
    range test (NaN compares false), so the schema cannot see them."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _non_finite(item, (*path, key))
    elif isinstance(value, list | tuple):
        for i, item in enumerate(value):
            yield from _non_finite(item, (*path, i))
    elif isinstance(value, float) and not math.isfinite(value):
        yield f"config key '{_key(path)}': {value!r}: not a finite number (NaN and inf are never numbers in the config)"


def _joined(lines: list[str], max_errors: int) -> str:
    more = f" (and {len(lines) - max_errors} more)" if len(lines) > max_errors else ""
    return "\n".join(lines[:max_errors]) + more


def validate(config: dict, schema_path: str | Path = SCHEMA_PATH, max_errors: int = 3) -> dict:
    """Check ``config`` against the JSON schema, filling in its defaults, then :func:`check`.

    First every value is checked to be no NaN nor inf (the schema's ranges let them through);
    the defaults are filled in in place, as ``snakemake.utils.validate`` does.

    Parameters
    ----------
    config : dict
        The merged config (e.g. :data:`DEFAULT_CONFIG` read by :func:`load`, a ``--configfile``
        merged onto it by :func:`merge`); its missing keys are filled with the schema's defaults
        in place.
    schema_path : str or pathlib.Path, optional
        The JSON schema, in YAML (default :data:`SCHEMA_PATH`).
    max_errors : int, optional
        The most schema errors the message lists (default 3; the rest are counted).

    Returns
    -------
    dict
        ``config``, itself, with the defaults filled in.

    Raises
    ------
    ConfigError
        If a value is NaN or infinite, or the config breaks the schema, one line per error (at
        most ``max_errors``): ``config key 'a.b': <value>: <what is wrong>`` (a number that YAML
        read as a string says so; a value out of its range quotes the key's description: its
        unit and why the range); or a rule of :func:`check`.

    Examples
    --------
    A value out of its range is refused with its key, its value and the key's description:

    >>> from psng.config.schema import DEFAULT_CONFIG, load, validate
    >>> config = load(DEFAULT_CONFIG)
    >>> validate(config)["tests"]["significance"]
    0.05
    >>> config["tests"]["significance"] = 1.5
    >>> validate(config)
    Traceback (most recent call last):
    ...
    psng.labels.ConfigError: config key 'tests.significance': 1.5: greater than or equal to the maximum of 1 (...)
    """
    import jsonschema

    lines = list(_non_finite(config))  # before the schema: a NaN passes its ranges and fails elsewhere
    if lines:
        raise ConfigError(_joined(lines, max_errors))
    with open(schema_path) as f:
        schema = yaml.safe_load(f)
    validator = _default_filling(jsonschema.Draft202012Validator)(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: [str(p) for p in e.absolute_path])
    lines = list(dict.fromkeys(line for e in errors for line in _schema_messages(e)))
    if lines:
        raise ConfigError(_joined(lines, max_errors))
    check(config)
    return config


def check(config: dict) -> None:
    """Check the rules across keys, and the values the schema cannot see.

    The rules: channels defined in ``instrument`` (with horns where the noise is ``scanning``),
    each zone's noise rms no lower in the high zone than in the low, Omega_b h^2 < Omega_m h^2,
    a scan of whole spins per pointing period, contrast bounds in increasing order, counts models
    defined (a ``cumulant_fit`` model not a fallback, its knee at most S_max), S_min < S_max, flux limits > 0 Jy, whole
    mJy, distinct and at most S_max, the flux limits that ``reporting`` selects among the
    simulated ones (Figure 3's fit and Table 4's rows), at least 2 half skies, a patch larger than
    its border and than :data:`psng.config.models.MIN_PATCH_FWHM` beams of each channel, each beam
    at least :data:`psng.config.models.MIN_BEAM_PIXELS` pixels, positive MHW1 fit scales (flat and
    on the sphere, whose offsets include 0), noise-zone weights not all zero, known Daubechies
    wavelets with at least one DWT level on the patch, at most :data:`psng.config.plan.MAX_CHUNKS`
    jobs per set and zone, each map entry's fit offsets (0 among them), flux limit (above S_min),
    header and a sample of its pixels (:func:`psng.sphere.checks.map_values`), and
    the largest arrays of every kind of job (:func:`psng.config.memory.job_memory`) within the
    machine's memory (:func:`machine_memory`).

    Parameters
    ----------
    config : dict
        The config, validated against the schema and with its defaults filled in.

    Raises
    ------
    ConfigError
        At the first rule broken, as ``config key 'a.b': <value>: <what is wrong>``.
    """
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
    for ch, inst in config["instrument"].items():
        rms = inst["noise_rms"]
        if rms["low"] > rms["high"]:
            raise ConfigError(
                f"config key 'instrument.{ch}.noise_rms.low': {rms['low']}: above high={rms['high']} "
                "(the low-noise zone is the deep one, with the most hits: its rms is the lower)"
            )
    _check_cosmology(config["cosmology"])
    if "scanning" in config["noise"]:
        _check_scan(config["noise"]["scanning"])
    if "calibration" in config["foregrounds"]:
        bounds = config["foregrounds"]["calibration"]["contrast_bounds"]
        if not bounds[0] < bounds[1]:
            raise ConfigError(f"config key 'foregrounds.calibration.contrast_bounds': {bounds}: must be [low, high], low < high")
    counts = config["source_counts"]
    if counts["model"] not in config["counts_models"]:
        defined = ", ".join(config["counts_models"])
        raise ConfigError(f"config key 'source_counts.model': {counts['model']!r}: not defined in 'counts_models' (defined: {defined})")
    # a model drawn from, or drawn against, in every channel: a table or power_law model
    for key, fallback in (
        ("source_counts.fallback_model", counts["fallback_model"]),
        ("reporting.fig3_counts_model", config["reporting"]["fig3_counts_model"]),
    ):
        if fallback not in config["counts_models"]:
            defined = ", ".join(config["counts_models"])
            raise ConfigError(f"config key '{key}': {fallback!r}: not defined in 'counts_models' (defined: {defined})")
        if config["counts_models"][fallback]["kind"] == "cumulant_fit":
            raise ConfigError(
                f"config key '{key}': {fallback!r}: a cumulant_fit model is fitted to paper rows, so it "
                "cannot stand in for a channel without them (use a table or power_law model, e.g. dezotti2005)"
            )
    if counts["s_min_jy"] >= counts["s_max_jy"]:
        raise ConfigError(f"config key 'source_counts.s_min_jy': {counts['s_min_jy']}: must be below s_max_jy={counts['s_max_jy']}")
    for name, spec in config["counts_models"].items():
        if spec["kind"] == "cumulant_fit" and spec["s_knee_jy"] > counts["s_max_jy"]:
            raise ConfigError(
                f"config key 'counts_models.{name}.s_knee_jy': {spec['s_knee_jy']}: above source_counts.s_max_jy={counts['s_max_jy']} "
                "(the fit of rule counts_model fails: its faint end would reach past the counts)"
            )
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
    _check_simulated(fit_flux, "reporting.fit_flux_limit_jy", labels, config["flux_limits_jy"], "Figure 3 would draw no fit")
    for i, flux in enumerate(config["reporting"]["separation_flux_limits_jy"]):
        key = f"reporting.separation_flux_limits_jy.{i}"
        _check_simulated(flux, key, labels, config["flux_limits_jy"], "Table 4's page would have no row for it")
    half_skies = config["sets"][SET_FIT]["half_skies"]
    if half_skies < 2:
        raise ConfigError(f"config key 'sets.{SET_FIT}.half_skies': {half_skies}: an rms over half skies (Tables 2, 3, 5) needs at least 2")
    npix, pixel = config["patch"]["npix"], config["patch"]["pixel_arcmin"]
    border = config["patch"]["border_pixels"]
    if 2 * border >= npix:
        raise ConfigError(f"config key 'patch.border_pixels': {border}: leaves no pixels in a {npix}-pixel patch")
    _check_daubechies(config["daubechies"], npix)
    offsets = config["scales"]["fit_offsets_arcmin"]
    for ch in config["channels"]:
        fwhm = config["instrument"][ch]["fwhm_arcmin"]
        if fwhm < MIN_BEAM_PIXELS * pixel:
            raise ConfigError(
                f"config key 'instrument.{ch}.fwhm_arcmin': {fwhm}: under {MIN_BEAM_PIXELS:g} pixels of patch.pixel_arcmin={pixel}': "
                "the MHW optimal-scale search needs the beam resolved (arcmin; Planck: 5' to 33')"
            )
        if npix * pixel < MIN_PATCH_FWHM * fwhm:
            raise ConfigError(
                f"config key 'patch.npix': {npix}: a {npix * pixel:g}' patch is under {MIN_PATCH_FWHM} beams of {ch} (FWHM {fwhm}'), "
                f"too small for the MHW optimal scales: needs npix >= {even_ceil(MIN_PATCH_FWHM * fwhm / pixel)} "
                f"(from about {even_ceil(SAFE_PATCH_FWHM * fwhm / pixel)}, {SAFE_PATCH_FWHM:g} FWHM, at any noise)"
            )
        r_max = MHW1_MAX_R_OVER_GAMMA * fwhm / math.sqrt(8.0 * math.log(2.0)) + 0.005  # R_opt is rounded to 0.01'
        if min(offsets) + r_max <= 0:
            raise ConfigError(
                f"config key 'scales.fit_offsets_arcmin': {offsets}: offset {min(offsets)}' makes the MHW1 fit scale of {ch} <= 0 "
                f"(its R_opt is below sqrt(3) gamma = {r_max:.2f}')"
            )
    sphere_offsets = config["sphere"]["fit_offsets_arcmin"]
    if 0 not in sphere_offsets:
        raise ConfigError(f"config key 'sphere.fit_offsets_arcmin': {sphere_offsets}: must include 0 (the optimal scale of the tests)")
    for ch in config["channels"]:
        r_max = MHW1_MAX_R_OVER_GAMMA * config["instrument"][ch]["fwhm_arcmin"] / math.sqrt(8.0 * math.log(2.0))
        if min(sphere_offsets) + r_max <= 0:
            raise ConfigError(
                f"config key 'sphere.fit_offsets_arcmin': {sphere_offsets}: offset {min(sphere_offsets)}' makes the MHW1 fit scale "
                f"of {ch} <= 0 on the sphere (its R_opt is below sqrt(3) gamma = {r_max:.2f}')"
            )
    _check_regions(config["sphere"])
    weights = config["scales"]["noise_zone_weights"]
    if sum(weights.values()) <= 0:
        raise ConfigError(f"config key 'scales.noise_zone_weights': {weights}: must not all be zero")
    _check_chunks(config)
    _check_memory(config)
    s_min = config["source_counts"]["s_min_jy"]
    for name, entry in config["maps"].items():
        if 0 not in entry["fit_offsets_arcmin"]:
            raise ConfigError(
                f"config key 'maps.{name}.fit_offsets_arcmin': {entry['fit_offsets_arcmin']}: "
                "must include 0 (the optimal scale of the tests)"
            )
        if entry["flux_limit_jy"] <= s_min:
            raise ConfigError(
                f"config key 'maps.{name}.flux_limit_jy': {entry['flux_limit_jy']}: must be above source_counts.s_min_jy={s_min} "
                "(the training skies draw their sources from s_min_jy up to it)"
            )
        map_values(config, name, entry)


def _check_regions(sphere: dict) -> None:
    """Refuse a ``sphere.b_min_deg`` that leaves no superpixel of ``sphere.region_nside`` wholly kept.

    Checked at a coarse nside (64 x region_nside, at most the sphere's): a superpixel's pixel centres
    come closer to its edges at a finer nside, so one that is not wholly kept there is not at the
    map's nside either; the run's own :meth:`psng.sphere.regions.Regions.build` is the exact check.
    """
    from psng.sphere.regions import Regions

    nside = min(sphere["nside"], 64 * sphere["region_nside"])
    try:
        Regions.build(nside, sphere["b_min_deg"], sphere["region_nside"])
    except ValueError as err:
        raise ConfigError(
            f"config key 'sphere.b_min_deg': {sphere['b_min_deg']}: leaves no region ({err}); lower it or raise sphere.region_nside"
        ) from None


def _check_cosmology(cosmology: dict) -> None:
    if cosmology["ombh2"] >= cosmology["omh2"]:
        raise ConfigError(
            f"config key 'cosmology.ombh2': {cosmology['ombh2']}: not below omh2={cosmology['omh2']} "
            "(Omega_m h^2 is baryons + CDM: CAMB's C_l would be NaN)"
        )


def _check_scan(scanning: dict) -> None:
    from psng.sky.scanning import STRATEGY_KEYS, ScanStrategy

    try:
        ScanStrategy.from_config({k: scanning[k] for k in STRATEGY_KEYS})
    except ValueError as err:
        raise ConfigError(
            f"config key 'noise.scanning.repointing_hours': {scanning['repointing_hours']}: with spin_rpm={scanning['spin_rpm']}: {err}"
        ) from None


def _check_simulated(flux: float, key: str, labels: dict, simulated: list, otherwise: str) -> None:
    """A reported flux limit must be one of the simulated ones (the same case label)."""
    try:
        label = case_label(flux)
    except ConfigError:
        label = None
    if label not in labels:
        raise ConfigError(f"config key '{key}': {flux}: not simulated: not one of flux_limits_jy {simulated} ({otherwise})")


def _check_chunks(config: dict) -> None:
    size = config["chunk_size"]
    for sim_set in SIM_SETS:
        for zone in NOISE_ZONES:
            n = plan.patch_counts(config, sim_set)[zone]
            if math.ceil(n / size) > plan.MAX_CHUNKS:
                raise ConfigError(
                    f"config key 'chunk_size': {size}: the {n} patches of sets.{sim_set}, zone {zone}, make {math.ceil(n / size)} "
                    f"jobs, more than the {plan.MAX_CHUNKS} their file names hold (chunk000 ... chunk999): "
                    f"chunk_size >= {math.ceil(n / plan.MAX_CHUNKS)}, or fewer patches"
                )


def machine_memory() -> tuple[int, str]:
    """The physical memory of this machine.

    Returns
    -------
    bytes : int
        The total physical memory (B), from ``psutil`` where it is installed, else ``os.sysconf``.
    source : str
        Which of the two said so.
    """
    try:
        import psutil
    except ImportError:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"), "os.sysconf"
    return int(psutil.virtual_memory().total), "psutil"


def _size(nbytes) -> str:
    """A number of bytes in binary units (KiB ... PiB), to 3 figures."""
    value = float(nbytes) if nbytes < 1e300 else math.inf
    unit = "B"
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if value < 1024 or unit == "PiB":
            break
        value /= 1024
    return f"{value:.3g} {unit}" if math.isfinite(value) else "over 1e300 B"


@functools.cache
def _integer_minima(schema_path: str | Path = SCHEMA_PATH) -> dict:
    """Config key -> the ``minimum`` of each integer key of the schema (the floors of
    :func:`psng.config.memory.job_memory`)."""
    with open(schema_path) as f:
        schema = yaml.safe_load(f)
    out = {}

    def walk(node, path):
        for name, sub in node.get("properties", {}).items():
            key = f"{path}{name}"
            if sub.get("type") == "integer" and "minimum" in sub:
                out[key] = sub["minimum"]
            walk(sub, key + ".")

    walk(schema, "")
    return out


def _value_at(config: dict, key: str):
    value = config
    for part in key.split("."):
        value = value[part]
    return value


def _check_memory(config: dict) -> None:
    """The largest arrays of the largest job (:func:`psng.config.memory.job_memory`) within the machine's memory."""
    total, source = machine_memory()
    jobs = memory.job_memory(config, floors=_integer_minima())
    rule = max(jobs, key=lambda r: jobs[r]["bytes"])
    job = jobs[rule]
    if job["bytes"] > total:
        key = job["key"]
        value = _value_at(config, key)
        raise ConfigError(
            f"config key '{key}': {_short(value)}: a {rule} job would hold about {_size(job['bytes'])} of arrays "
            f"(its largest: {job['what']}), more than the {_size(total)} of memory of this machine ({source})"
        )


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
