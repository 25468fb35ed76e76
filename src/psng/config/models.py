"""From the configuration to model objects: what each channel's sky is drawn from.

The builders of a channel's counts model, optimal scales, foregrounds and sky inputs, and the
fallbacks where the paper has no row at its frequency (:func:`channel_models`;
``docs/models.md``, "Models the paper did not calibrate").
"""

from __future__ import annotations

import math
from pathlib import Path

from psng.flatsky import FlatPatch
from psng.labels import TABLE2_FOREGROUNDS, ConfigError
from psng.paper import read_paper_table

__all__ = [
    "MHW1_MAX_R_OVER_GAMMA",
    "MIN_PATCH_FWHM",
    "SAFE_PATCH_FWHM",
    "MIN_BEAM_PIXELS",
    "even_ceil",
    "noise_model_for",
    "optimal_scales_of",
    "counts_model_of",
    "counts_model_covers",
    "counts_model_for",
    "foreground_model_for",
    "channel_models",
    "sky_inputs_of",
    "foreground_model_of",
    "scales_record",
    "counts_table_file",
    "counts_model_from",
    "counts_model_record",
    "region_fields_of",
]


#: R_opt / gamma of MHW1 is below sqrt(3), its white-noise limit (the CMB's red spectrum
#: lowers it): a fit offset below -sqrt(3) gamma makes a fit scale <= 0 whatever the noise.
MHW1_MAX_R_OVER_GAMMA = math.sqrt(3.0)
#: Below this many beam FWHM across, the patch is too small for the optimal-scale search of
#: MHW1-3 (the amplification grows up to the edge of the search); from about 4 to 6 FWHM it
#: depends on the noise, and rule optimal_scales says.
MIN_PATCH_FWHM, SAFE_PATCH_FWHM = 3.5, 6.0
#: Below this many pixels per beam FWHM, the optimal-scale search of MHW1-3 fails at every noise
#: (the amplification of MHW3 grows to the edge of the search: 1.4 pixels fail and 1.5 pass at
#: 3' and 2' pixels and rms 1.2e-5 to 1e-4; a lower noise needs more); Planck's narrowest beam,
#: 5' at 217 GHz, is 1.7 of the paper's 3' pixels.
MIN_BEAM_PIXELS = 1.5


def even_ceil(x: float) -> int:
    """The smallest even integer at or above ``x`` (an ``x`` within 1e-9 above an integer counts as it).

    Parameters
    ----------
    x : float
        A number, e.g. a patch side in pixels (dimensionless).

    Returns
    -------
    int
        The even ceiling of ``x``.
    """
    n = math.ceil(x - 1e-9)
    return n + (n % 2)


def noise_model_for(config: dict, channel: str) -> str:
    """The noise model of ``channel``'s patches: its own where set, else the configuration's.

    That is ``instrument.<channel>.noise_model`` where set, else ``noise.model``.

    Parameters
    ----------
    config : dict
        The validated configuration (``instrument`` and ``noise``).
    channel : str
        The channel's name, a key of ``instrument``.

    Returns
    -------
    str
        ``"scanning"`` or ``"uniform"``.
    """
    own = config["instrument"][channel]["noise_model"]
    return config["noise"]["model"] if own is None else own


def optimal_scales_of(patch: FlatPatch, cl, channel: str, fwhm_arcmin: float, noise_variance: float, fit_offsets_arcmin) -> dict:
    """The optimal scales of a channel (eqs 6-7), a failed search raised naming the key to change.

    :func:`psng.filters.wavelets.channel_optimal_scales` at the beam's sigma; a failure of the
    search is raised as :class:`ConfigError` naming the config key to change (rule
    optimal_scales).

    Parameters
    ----------
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    cl : numpy.ndarray
        The CMB C_l for l = 0, 1, ... ((Delta T / T)^2 sr).
    channel : str
        The channel's name (for the message).
    fwhm_arcmin : float
        The beam's FWHM (arcmin).
    noise_variance : float
        The white-noise variance per pixel ((Delta T / T)^2).
    fit_offsets_arcmin : sequence of float
        Offsets of the fit scales from R_opt (arcmin), ``scales.fit_offsets_arcmin``.

    Returns
    -------
    dict
        Filter name (``"mhw1"`` ...) -> its optimal scale, amplification and fit scales
        (arcmin), as :func:`psng.filters.wavelets.channel_optimal_scales` returns them.

    Raises
    ------
    ConfigError
        If a fit scale is not positive (key ``scales.fit_offsets_arcmin``) or the amplification
        peaks at the edge of the search (key ``patch.npix``: the patch is too small).
    ValueError
        Any other failure of the search, as it is.
    """
    from psng.filters.wavelets import beam_sigma_arcmin, channel_optimal_scales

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
                f"across, too small for this noise: try npix >= {even_ceil(SAFE_PATCH_FWHM * fwhm_arcmin / patch.pixel_arcmin)}"
            ) from err
        raise


def scales_record(patch: FlatPatch, cl, channel: str, instrument: dict, scales: dict) -> dict:
    """The optimal scales of a channel as rule optimal_scales writes them.

    :func:`optimal_scales_of` at the zones' mixed noise
    (:func:`psng.filters.wavelets.mixed_noise_variance`).

    Parameters
    ----------
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    cl : numpy.ndarray
        The CMB C_l for l = 0, 1, ... ((Delta T / T)^2 sr).
    channel : str
        The channel's name.
    instrument : dict
        ``fwhm_arcmin`` and ``noise_rms`` (zone -> Delta T / T) of ``instrument.<channel>``.
    scales : dict
        The ``scales`` block (``noise_zone_weights``, ``fit_offsets_arcmin``).

    Returns
    -------
    dict
        ``channel``, ``fwhm_arcmin``, ``gamma_arcmin`` (the beam's sigma), ``noise_rms_mixed``
        (Delta T / T), ``noise_zone_weights`` and, per MHW filter, its optimal and fit scales
        (arcmin).

    Raises
    ------
    ConfigError
        If the optimal-scale search fails (:func:`optimal_scales_of`).
    """
    from psng.filters.wavelets import beam_sigma_arcmin, mixed_noise_variance

    weights = scales["noise_zone_weights"]
    noise_variance = mixed_noise_variance(instrument["noise_rms"], weights)
    # a failed search is raised naming the config key to change (patch.npix, scales.fit_offsets_arcmin)
    found = optimal_scales_of(patch, cl, channel, instrument["fwhm_arcmin"], noise_variance, scales["fit_offsets_arcmin"])
    return {
        "channel": channel,
        "fwhm_arcmin": instrument["fwhm_arcmin"],
        "gamma_arcmin": beam_sigma_arcmin(instrument["fwhm_arcmin"]),
        "noise_rms_mixed": noise_variance**0.5,
        "noise_zone_weights": weights,
        **found,
    }


def counts_model_of(config: dict, model: str, channel: str, root: str | Path = "."):
    """Build counts model ``model`` (an entry of ``counts_models``) for ``channel``.

    :func:`counts_model_from` at the channel's frequency, the configuration's patch and flux
    range.

    Parameters
    ----------
    config : dict
        The validated configuration (``counts_models``, ``instrument``, ``patch``,
        ``source_counts``).
    model : str
        The model's name, a key of ``counts_models``.
    channel : str
        The channel's name, a key of ``instrument``.
    root : str or pathlib.Path, optional
        The directory the model's data files are relative to (default the working directory).

    Returns
    -------
    counts : psng.sky.counts.SourceCounts
        The model (dn/dS in Jy^-1 sr^-1).
    info : dict
        What it is and, for a cumulant fit, the quality of the fit.

    Raises
    ------
    ConfigError
        If ``model`` is not defined in ``counts_models``.
    """
    if model not in config["counts_models"]:
        raise ConfigError(f"unknown counts model {model!r} (defined in 'counts_models': {', '.join(config['counts_models'])})")
    return counts_model_from(
        config["counts_models"][model],
        model,
        config["instrument"][channel]["frequency_ghz"],
        FlatPatch.from_config(config["patch"]),
        config["source_counts"],
        root,
    )


def counts_table_file(pattern: str, frequency_ghz: float) -> str:
    """The file of a tabulated counts model at a channel's frequency.

    ``pattern`` with ``{frequency}`` the frequency in whole GHz (70.0 -> ``..._70GHz.txt``).

    Parameters
    ----------
    pattern : str
        ``table`` or ``faint_end_table`` of a ``counts_models`` entry, which may hold
        ``{frequency}``.
    frequency_ghz : float
        The channel's frequency (GHz), rounded to whole GHz.

    Returns
    -------
    str
        The file's path.
    """
    return pattern.format(frequency=int(round(frequency_ghz)))


def counts_model_from(spec: dict, model: str, frequency_ghz: float, patch: FlatPatch, flux_range: dict, root: str | Path = "."):
    """Build a counts model from its slices of the configuration.

    :func:`psng.sky.counts_calibration.build_model` at the patch's pixel solid angle.

    Parameters
    ----------
    spec : dict
        The model's entry ``counts_models.<model>``.
    model : str
        Its name.
    frequency_ghz : float
        The channel's frequency (GHz).
    patch : psng.flatsky.FlatPatch
        The patch geometry (its pixel's solid angle).
    flux_range : dict
        ``s_min_jy`` and ``s_max_jy`` (Jy) of ``source_counts``.
    root : str or pathlib.Path, optional
        The directory the model's data files are relative to (default the working directory).

    Returns
    -------
    counts : psng.sky.counts.SourceCounts
        The model (dn/dS in Jy^-1 sr^-1).
    info : dict
        What it is and, for a cumulant fit, the quality of the fit.
    """
    from psng.sky.counts_calibration import build_model

    return build_model(spec, model, float(frequency_ghz), patch.pixel_area_sr, flux_range["s_min_jy"], flux_range["s_max_jy"], root)


def counts_model_record(
    spec: dict, model: str, channel: str, frequency_ghz: float, patch: FlatPatch, flux_range: dict, root: str | Path = "."
) -> dict:
    """A counts model of one channel as rule counts_model writes it.

    Its nodes (:func:`psng.sky.counts.to_json_dict`) and, under ``model``, what it is (with the
    fit quality of a cumulant fit, printed to the log beside the paper's K3, K4).

    Parameters
    ----------
    spec : dict
        The model's entry ``counts_models.<model>``.
    model : str
        Its name.
    channel : str
        The channel's name (for the log).
    frequency_ghz : float
        The channel's frequency (GHz).
    patch : psng.flatsky.FlatPatch
        The patch geometry (its pixel's solid angle).
    flux_range : dict
        ``s_min_jy`` and ``s_max_jy`` (Jy) of ``source_counts``.
    root : str or pathlib.Path, optional
        The directory the model's data files are relative to (default the working directory).

    Returns
    -------
    dict
        :func:`psng.sky.counts.to_json_dict` of the model (fluxes in Jy, dn/dS in
        Jy^-1 sr^-1) and ``model``: the ``info`` of :func:`counts_model_from`.
    """
    from psng.sky.counts import to_json_dict

    counts, info = counts_model_from(spec, model, frequency_ghz, patch, flux_range, root)
    if "chi2" in info:
        print(f"{model} {channel}: log-parabola {info['params']}, chi2 = {info['chi2']:.1f} for {info['dof']} dof")
        for row in info["comparison"]:
            print(f"  S_lim {row['flux_limit_jy']:.1f} Jy: K3 model/paper {row['ratio_k3']:.3f}, K4 model/paper {row['ratio_k4']:.3f}")
    return {**to_json_dict(counts), "model": info}


def _channel(config: dict, channel: str):
    from psng.sky.instrument import Channel

    return Channel.from_config(channel, config["instrument"][channel])


def _choice(model: str, configured: str, reason: str | None = None) -> dict:
    return {"model": model, "configured": configured, "fallback": reason is not None, "reason": reason}


def counts_model_covers(config: dict, model: str, channel: str, root: str | Path = ".") -> bool:
    """Whether counts model ``model`` (an entry of ``counts_models``) can be built for ``channel``.

    A ``cumulant_fit`` model only where its paper table ``target`` has rows at the channel's
    frequency (:meth:`psng.sky.instrument.Channel.paper_rows`); ``table`` and ``power_law`` models
    everywhere (a ``table`` needs its file at the frequency, which the workflow names if missing).

    Parameters
    ----------
    config : dict
        The validated configuration (``counts_models``, ``instrument``).
    model : str
        The model's name, a key of ``counts_models``.
    channel : str
        The channel's name, a key of ``instrument``.
    root : str or pathlib.Path, optional
        The directory the paper table is relative to (default the working directory).

    Returns
    -------
    bool
        True where the model covers the channel.
    """
    spec = config["counts_models"][model]
    if spec["kind"] != "cumulant_fit":
        return True
    return not _channel(config, channel).paper_rows(read_paper_table(str(Path(root) / spec["target"]))).empty


def counts_model_for(config: dict, channel: str, model: str | None = None, root: str | Path = ".") -> dict:
    """The counts model ``channel`` actually uses in place of ``model``.

    ``model`` itself where it covers the channel (:func:`counts_model_covers`), else
    ``source_counts.fallback_model`` (default ``dezotti2005``).

    Parameters
    ----------
    config : dict
        The validated configuration (``source_counts``, ``counts_models``, ``instrument``).
    channel : str
        The channel's name, a key of ``instrument``.
    model : str, optional
        The configured model (default ``source_counts.model``).
    root : str or pathlib.Path, optional
        The directory the paper tables are relative to (default the working directory).

    Returns
    -------
    dict
        ``model`` (the one used), ``configured``, ``fallback`` (bool) and ``reason`` (None
        unless ``fallback``: why, naming the table and the key).
    """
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
    """The foreground model ``channel`` actually uses: ``foregrounds.model``, or its fallback.

    ``paper_table2`` on a channel without a Galactic-foreground row in its calibration target
    (``foregrounds.calibration.target``, the paper's Table 2, rows matched by
    :meth:`psng.sky.instrument.Channel.paper_rows`) falls back to ``literature`` (the components as
    configured, uncalibrated).

    Parameters
    ----------
    config : dict
        The validated configuration (``foregrounds``, ``instrument``).
    channel : str
        The channel's name, a key of ``instrument``.
    root : str or pathlib.Path, optional
        The directory the calibration target is relative to (default the working directory).

    Returns
    -------
    dict
        ``model`` (the one used), ``configured``, ``fallback`` (bool) and ``reason`` (None
        unless ``fallback``: why).
    """
    fg = config["foregrounds"]
    configured = fg["model"]
    if configured != "paper_table2":
        return _choice(configured, configured)
    target = fg["calibration"]["target"]
    rows = _channel(config, channel).paper_rows(read_paper_table(str(Path(root) / target)))
    if (rows.component == TABLE2_FOREGROUNDS).any():
        return _choice(configured, configured)
    frequency = config["instrument"][channel]["frequency_ghz"]
    reason = (
        f"{channel}: foreground model 'paper_table2' is calibrated on {target}, which has no {TABLE2_FOREGROUNDS!r} row at "
        f"{frequency:g} GHz: using the 'literature' components (uncalibrated)"
    )
    return _choice("literature", configured, reason)


def channel_models(config: dict, channel: str, root: str | Path = ".") -> dict:
    """What ``channel``'s sky is actually drawn from, for the outputs that record it.

    Parameters
    ----------
    config : dict
        The validated configuration.
    channel : str
        The channel's name, a key of ``instrument``.
    root : str or pathlib.Path, optional
        The directory the paper tables are relative to (default the working directory).

    Returns
    -------
    dict
        ``counts_model`` (:func:`counts_model_for`), ``foreground_model``
        (:func:`foreground_model_for`; ``none`` where foregrounds are disabled) and
        ``noise_model`` (:func:`noise_model_for`), each fallback with its reason
        (``counts_model_reason``, ``foreground_model_reason``: '' where the configured model is
        used).

    Examples
    --------
    From the repository root: the paper calibrated its models at 70 and 100 GHz only.

    >>> from psng.config.schema import DEFAULT_CONFIG, load, merge, validate
    >>> config = validate(merge(load(DEFAULT_CONFIG), load("config/planck_all.yaml")))
    >>> for channel in ("30GHz", "70GHz"):
    ...     models = channel_models(config, channel)
    ...     print(channel, models["counts_model"], models["foreground_model"], models["noise_model"])
    30GHz dezotti2005 literature uniform
    70GHz paper_fit paper_table2 scanning
    """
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
    """A channel of ``config`` and what its patches are drawn from, built without the workflow.

    For tests and benchmarks: the optimal scales (eqs 6-7) at the zones' mixed noise, the
    counts model ``source_counts.model`` (or its fallback) and uniform noise of the zone rms (a
    scanning pool map costs the same per patch).

    Parameters
    ----------
    config : dict
        The validated configuration.
    channel : str
        The channel's name, a key of ``instrument``.
    cl : numpy.ndarray
        The CMB C_l for l = 0, 1, ... ((Delta T / T)^2 sr).
    root : str or pathlib.Path, optional
        The directory the counts model's files are relative to (default the working directory).
    foregrounds : psng.sky.foregrounds.RegionFields, optional
        A region pool of foreground fields (default none).

    Returns
    -------
    channel : psng.sky.instrument.Channel
        The channel.
    inputs : psng.simulation.inputs.SkyInputs
        What its patches are drawn from.

    Raises
    ------
    ConfigError
        If the optimal-scale search fails (:func:`optimal_scales_of`).
    """
    from psng.filters.wavelets import mixed_noise_variance
    from psng.simulation.inputs import SkyInputs
    from psng.sky.instrument import Channel, noise_model

    patch = FlatPatch.from_config(config["patch"])
    ch = Channel.from_config(channel, config["instrument"][channel])
    variance = mixed_noise_variance(ch.noise_rms, config["scales"]["noise_zone_weights"])
    scales = optimal_scales_of(patch, cl, channel, ch.fwhm_arcmin, variance, config["scales"]["fit_offsets_arcmin"])
    counts, _ = counts_model_of(config, counts_model_for(config, channel, root=root)["model"], channel, root)
    return ch, SkyInputs(cl=cl, scales=scales, noise=noise_model("uniform", ch, patch), counts=counts, foregrounds=foregrounds)


def foreground_model_of(fg: dict):
    """The components and regions of the ``foregrounds`` block ``fg``.

    Parameters
    ----------
    fg : dict
        The ``foregrounds`` block, or its slice with ``components`` (name -> spec) and
        ``regions`` (``b_min_deg`` and ``band_deg``, deg).

    Returns
    -------
    components : list of psng.sky.foregrounds.ForegroundComponent
        One per entry of ``components``, in order.
    regions : list of psng.sky.foregrounds.Region
        The high-latitude bands (:func:`psng.sky.foregrounds.high_latitude_regions`).

    Raises
    ------
    ConfigError
        If a component or the regions are invalid (the ``ValueError`` under key
        ``foregrounds``).
    """
    from psng.sky.foregrounds import ForegroundComponent, high_latitude_regions

    try:
        components = [ForegroundComponent.from_config(name, spec) for name, spec in fg["components"].items()]
        regions = high_latitude_regions(fg["regions"]["b_min_deg"], fg["regions"]["band_deg"])
    except ValueError as err:
        raise ConfigError(f"config key 'foregrounds': {err}") from err
    return components, regions


def region_fields_of(sky: dict, patch: FlatPatch, seed: int):
    """The foreground fields of every region (:meth:`psng.sky.foregrounds.RegionFields.draw`).

    Parameters
    ----------
    sky : dict
        The slice of ``foregrounds`` that makes them: ``components``, ``regions``
        (``b_min_deg``, ``band_deg`` in deg, ``box_factor``) and ``realisations_per_region``.
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    seed : int
        The configuration's ``seed``.

    Returns
    -------
    psng.sky.foregrounds.RegionFields
        The unit-variance fields of every component, region and realisation, with their rms
        at each component's reference frequency (uK).

    Raises
    ------
    ConfigError
        If a component or the regions are invalid (:func:`foreground_model_of`).
    """
    from psng.sky.foregrounds import RegionFields

    components, regions = foreground_model_of(sky)
    return RegionFields.draw(components, regions, patch, seed, sky["realisations_per_region"], sky["regions"]["box_factor"])
