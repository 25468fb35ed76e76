"""The workflow configuration file: its schema, its defaults and the rules across keys.

The JSON schema (``workflow/schemas/config.schema.yaml``) checks types, ranges and unknown keys
and fills in every default; :func:`check` adds the rules that span several keys.  Every error
names the offending key and value: ``config key 'a.b': <value>: <what is wrong>``.
``python -m psng.config FILE`` checks a file as the workflow would (:mod:`psng.config.__main__`).
"""

from __future__ import annotations

import copy
import difflib
import math
from pathlib import Path

import yaml

from psng.config.models import MHW1_MAX_R_OVER_GAMMA, MIN_PATCH_FWHM, SAFE_PATCH_FWHM, even_ceil, noise_model_for
from psng.labels import SET_FIT, ConfigError, case_label
from psng.sphere.healpix import map_values

__all__ = ["ConfigError", "REPO_ROOT", "SCHEMA_PATH", "DEFAULT_CONFIG", "load", "merge", "validate", "check"]

#: The checkout this package was installed from (editable install): the schema and config/ are there.
REPO_ROOT = Path(__file__).resolve().parents[3]
SCHEMA_PATH = REPO_ROOT / "workflow" / "schemas" / "config.schema.yaml"
#: The workflow's own config file, onto which ``--configfile`` files are merged.
DEFAULT_CONFIG = REPO_ROOT / "config" / "config.yaml"


def load(path: str | Path) -> dict:
    """A YAML config file, read as a mapping of keys; a syntax error names the file and the line.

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
        If the file is not valid YAML (the message names the file, line and column) or its top
        level is not a mapping.
    """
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
    return [f"config key '{_key(path)}': {_short(instance)}: {what}"]


def validate(config: dict, schema_path: str | Path = SCHEMA_PATH, max_errors: int = 3) -> dict:
    """Check ``config`` against the JSON schema, filling in its defaults, then :func:`check`.

    The defaults are filled in in place, as ``snakemake.utils.validate`` does.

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
        If the config breaks the schema, one line per error (at most ``max_errors``):
        ``config key 'a.b': <value>: <what is wrong>``; or a rule of :func:`check`.
    """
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


def check(config: dict) -> None:
    """Check the rules across keys, and the values the schema cannot see.

    The rules: channels defined in ``instrument`` (with horns where the noise is ``scanning``),
    counts models defined (a ``cumulant_fit`` model not a fallback), S_min < S_max, flux limits
    > 0 Jy, whole mJy, distinct and at most S_max, at least 2 half skies, a patch larger than its
    border and than :data:`psng.config.models.MIN_PATCH_FWHM` beams of each channel, positive MHW1
    fit scales (flat and on the sphere, whose offsets include 0), noise-zone weights not all zero,
    known Daubechies wavelets with at least one DWT level on the patch, and each map entry's header
    (:func:`psng.sphere.healpix.map_header`).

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
    weights = config["scales"]["noise_zone_weights"]
    if sum(weights.values()) <= 0:
        raise ConfigError(f"config key 'scales.noise_zone_weights': {weights}: must not all be zero")
    for name, entry in config["maps"].items():
        map_values(config, name, entry)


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
