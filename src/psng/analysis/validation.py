"""Checks of the analytic relations and the models against the simulated source-only maps.

Eq. 14 (with eqs 13, 27, 29) on the fit set's source rows, the counts models against eqs 27, 29
and the paper (Table 4, their separation), the noise check; ``pull`` is (measured - predicted) /
standard error of the mean over patches.  What each check compares: ``docs/models.md``, "The
analytic relations" and "Point-source counts".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from psng.labels import mhw_order
from psng.theory import beam_cumulant_factor, mhw_cumulant_factor, source_pixel_cumulant
from psng.units import arcmin_to_rad, flux_to_temperature_factor

__all__ = [
    "filter_factor",
    "source_cumulant_check",
    "simulate_source_counts",
    "source_count_cumulants",
    "counts_model_check",
    "source_only_half_skies",
    "table4_counts_models",
    "model_separation",
    "SOURCE_ROWS",
    "NOISE_ROWS",
    "source_cumulant_checks",
    "counts_check",
    "noise_check",
]

#: The rows of the patch files that the source-cumulant check reads (``read_patches`` filters).
SOURCE_ROWS = [("component", "==", "sources")]
#: The rows of the patch files that the noise check reads: the unfiltered noise maps.
NOISE_ROWS = [("component", "==", "noise"), ("filter", "==", "pixel")]


def filter_factor(m: int, filter_name: str, scale_arcmin, pixel_rad: float, gamma_rad: float) -> float:
    """K^f_m / K_m for the filters of the result files (eqs 13, 14; 1 for ``pixel``).

    Parameters
    ----------
    m : int
        Order of the cumulant.
    filter_name : str
        ``pixel``, ``beam`` (eq. 13) or ``mhw1`` ... ``mhw3`` (eq. 14).
    scale_arcmin : float or None
        The wavelet scale R (arcmin) of an MHW filter; unused for the others.
    pixel_rad : float
        Pixel side l (rad).
    gamma_rad : float
        Beam dispersion gamma (rad).

    Returns
    -------
    float
        K^f_m / K_m (dimensionless).

    Raises
    ------
    ValueError
        If the filter is none of those.

    Examples
    --------
    The beam's factor of eq. 13, A_p^(m-1) / (m (2 pi gamma^2)^(m-1)), for 3' pixels and a 14' beam:

    >>> import numpy as np
    >>> from psng.filters.wavelets import beam_sigma_arcmin
    >>> pixel, gamma = float(arcmin_to_rad(3.0)), float(arcmin_to_rad(beam_sigma_arcmin(14.0)))
    >>> f"{filter_factor(2, 'beam', None, pixel, gamma):.4g}", f"{pixel**2 / (2 * 2 * np.pi * gamma**2):.4g}"
    ('0.02026', '0.02026')
    >>> filter_factor(3, "pixel", None, pixel, gamma)
    1.0
    """
    if filter_name == "pixel":
        return 1.0
    if filter_name == "beam":
        return beam_cumulant_factor(m, pixel_rad, gamma_rad)
    if filter_name.startswith("mhw"):
        return mhw_cumulant_factor(m, mhw_order(filter_name), float(arcmin_to_rad(scale_arcmin)), pixel_rad, gamma_rad)
    raise ValueError(f"unknown filter {filter_name!r}")


def source_cumulant_check(rows: pd.DataFrame, channel, counts, patch) -> pd.DataFrame:
    """Compare the source rows of one channel (all flux limits) with eqs 13, 14, 27, 29.

    Parameters
    ----------
    rows : pandas.DataFrame
        The ``component == "sources"`` rows of that channel (columns ``flux_limit_jy``,
        ``filter``, ``scale_arcmin``, ``k3``, ``k4``, ``n_sources``).
    channel : psng.sky.instrument.Channel
        The channel (its frequency, GHz, and beam).
    counts : psng.sky.counts.SourceCounts
        Its counts model (dn/dS in Jy^-1 sr^-1).
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    pandas.DataFrame
        Per flux limit (Jy), filter and scale (arcmin): rows ``K3`` and ``K4``
        (``statistic``; ``measured``, ``measured_sem``, ``predicted_counts`` from eqs 27 and
        29 times the filter factor, ``predicted_pixel`` the factor times the measured pixel
        cumulant, in (Delta T / T)^3 or ^4), ``ratio_counts`` and ``pull_counts``
        (dimensionless), and for the pixel filter a row ``N`` (the number of sources per
        patch against its Poisson mean).
    """
    g = flux_to_temperature_factor(channel.frequency_ghz)
    gamma_rad = channel.gamma_rad
    out = []
    for (flux, filt, scale), grp in rows.groupby(["flux_limit_jy", "filter", "scale_arcmin"], dropna=False, sort=True):
        pixel_rows = rows[(rows.flux_limit_jy == flux) & (rows["filter"] == "pixel")]
        for m in (3, 4):
            col = f"k{m}"
            factor = filter_factor(m, filt, scale, patch.pixel_rad, gamma_rad)
            theory = factor * source_pixel_cumulant(m, counts, flux, g, patch.pixel_area_sr)
            values = grp[col].to_numpy()
            mean, sem = values.mean(), values.std(ddof=1) / np.sqrt(values.size)
            out.append(
                dict(
                    channel=channel.name,
                    flux_limit_jy=flux,
                    filter=filt,
                    scale_arcmin=scale,
                    statistic=f"K{m}",
                    n_patches=values.size,
                    measured=mean,
                    measured_sem=sem,
                    predicted_counts=theory,
                    predicted_pixel=factor * pixel_rows[col].mean(),
                    ratio_counts=mean / theory,
                    pull_counts=(mean - theory) / sem,
                )
            )
        if filt == "pixel":
            n = grp["n_sources"].to_numpy(dtype=float)
            expected = counts.expected_number(patch.area_sr, flux)
            out.append(
                dict(
                    channel=channel.name,
                    flux_limit_jy=flux,
                    filter="pixel",
                    scale_arcmin=np.nan,
                    statistic="N",
                    n_patches=n.size,
                    measured=n.mean(),
                    measured_sem=n.std(ddof=1) / np.sqrt(n.size),
                    predicted_counts=expected,
                    predicted_pixel=np.nan,
                    ratio_counts=n.mean() / expected,
                    pull_counts=(n.mean() - expected) / (n.std(ddof=1) / np.sqrt(n.size)),
                )
            )
    return pd.DataFrame(out)


def simulate_source_counts(
    counts, model: str, channel, patch, seed: int, half_skies: int, patches_per_half_sky: int, flux_limits_jy
) -> pd.DataFrame:
    """Source-only pixel maps of one counts model and channel (rules counts_check and table4).

    ``half_skies`` x ``patches_per_half_sky`` patches (those of the fit set), each drawn from
    its own stream (purpose "counts_check", the model's name in the zone's place) and cut at
    every flux limit.

    Parameters
    ----------
    counts : psng.sky.counts.SourceCounts
        The counts model (dn/dS in Jy^-1 sr^-1).
    model : str
        Its name (in the stream key and the rows).
    channel : psng.sky.instrument.Channel
        The channel (its name and frequency, GHz).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    seed : int
        The workflow's seed.
    half_skies : int
        The number of half skies.
    patches_per_half_sky : int
        Patches per half sky.
    flux_limits_jy : sequence of float
        The flux limits (Jy).

    Returns
    -------
    pandas.DataFrame
        One row per patch and flux limit (patch-major, flux limits ascending): ``model``,
        ``channel``, ``patch``, ``half_sky``, ``flux_limit_jy`` (Jy), ``k3``, ``k4`` (the pixel
        map's K3, K4; (Delta T / T)^3, ^4).
    """
    from psng.filters.statistics import from_moments
    from psng.seeds import stream
    from psng.sky.sources import draw_point_sources

    fluxes = sorted(flux_limits_jy)
    n = half_skies * patches_per_half_sky
    sims = np.empty((n, len(fluxes), 2))
    for i in range(n):
        sources = draw_point_sources(stream(seed, "counts_check", channel.name, "sources", model, i), counts, patch)
        for j, s_lim in enumerate(fluxes):
            sims[i, j] = from_moments(sources.below(s_lim).pixel_moments(patch, channel.frequency_ghz))[[1, 2]]
    index = np.arange(n).repeat(len(fluxes))
    return pd.DataFrame(
        {
            "model": model,
            "channel": channel.name,
            "patch": index,
            "half_sky": index // patches_per_half_sky,
            "flux_limit_jy": np.tile(np.asarray(fluxes, dtype=float), n),
            "k3": sims[:, :, 0].ravel(),
            "k4": sims[:, :, 1].ravel(),
        }
    )


def source_count_cumulants(rows: pd.DataFrame, flux_limits_jy) -> np.ndarray:
    """K3, K4 of one model's source-only patches (:func:`simulate_source_counts`) as an array.

    Parameters
    ----------
    rows : pandas.DataFrame
        The rows of :func:`simulate_source_counts` of one model.
    flux_limits_jy : sequence of float
        The flux limits (Jy), in the order wanted.

    Returns
    -------
    numpy.ndarray
        Shape (patch, flux limit in the order given, 2): K3 ((Delta T / T)^3) and K4
        ((Delta T / T)^4), patches in order 0, 1, ...

    Raises
    ------
    ValueError
        If the patches are not 0 .. n - 1, or a flux limit is missing for a patch.
    """
    patches = np.sort(rows["patch"].unique())
    n = patches.size
    if not np.array_equal(patches, np.arange(n)):
        raise ValueError(f"source-only patches of {sorted(rows['model'].unique())} are not 0..{n - 1}")
    sims = np.empty((n, len(flux_limits_jy), 2))
    for j, s_lim in enumerate(flux_limits_jy):
        at = rows[np.isclose(rows["flux_limit_jy"], s_lim)].sort_values("patch", kind="stable")
        if not np.array_equal(at["patch"].to_numpy(), patches):
            raise ValueError(f"flux limit {s_lim} Jy: not simulated for every patch (rule simulate_source_counts, its flux_limits_jy)")
        sims[:, j] = at[["k3", "k4"]].to_numpy()
    return sims


def counts_model_check(sims: pd.DataFrame, models: dict, channel, patch, flux_limits_jy, paper: dict) -> pd.DataFrame:
    """K3_ps, K4_ps of each counts model: simulated source-only pixel maps, eqs 27 and 29, the paper.

    The simulated means and their standard errors are over every patch.

    Parameters
    ----------
    sims : pandas.DataFrame
        The rows of :func:`simulate_source_counts` of this channel (every model).
    models : dict
        Name -> :class:`psng.sky.counts.SourceCounts`.
    channel : psng.sky.instrument.Channel
        The channel (its name and frequency, GHz).
    patch : psng.flatsky.FlatPatch
        The patch geometry (its pixel solid angle).
    flux_limits_jy : sequence of float
        The flux limits (Jy).
    paper : dict
        Label -> DataFrame of that channel's K3/K4
        (:func:`psng.sky.counts_calibration.read_paper_cumulants`), e.g. the De Zotti counts of
        Table 3 and the Toffolatti counts of Table 4.

    Returns
    -------
    pandas.DataFrame
        One row per model and flux limit: ``model``, ``channel``, ``flux_limit_jy`` (Jy),
        ``n_patches`` and, for m = 3, 4 ((Delta T / T)^m), ``k{m}_integral`` (eqs 27, 29),
        ``k{m}_sim_mean``, ``k{m}_sim_sem`` and ``k{m}_<label>`` per paper table (NaN where it
        has no row).
    """
    g = flux_to_temperature_factor(channel.frequency_ghz)
    out = []
    for name, counts in models.items():
        k = source_count_cumulants(sims[sims["model"] == name], flux_limits_jy)
        n_patches = k.shape[0]
        for j, s_lim in enumerate(flux_limits_jy):
            row = dict(model=name, channel=channel.name, flux_limit_jy=s_lim, n_patches=n_patches)
            for m, col in ((3, 0), (4, 1)):
                row[f"k{m}_integral"] = source_pixel_cumulant(m, counts, s_lim, g, patch.pixel_area_sr)
                row[f"k{m}_sim_mean"] = k[:, j, col].mean()
                row[f"k{m}_sim_sem"] = k[:, j, col].std(ddof=1) / np.sqrt(n_patches)
                for label, table in paper.items():
                    hit = table[np.isclose(table.flux_limit_jy, s_lim)]
                    row[f"k{m}_{label}"] = float(hit[f"k{m}"].iloc[0]) if len(hit) else np.nan
            out.append(row)
    return pd.DataFrame(out)


def source_only_half_skies(sims: pd.DataFrame, models, flux_limits_jy) -> pd.DataFrame:
    """K3_ps, K4_ps of source-only pixel maps per half sky (Table 4).

    For each counts model, the mean over the patches of each half sky (column ``half_sky`` of
    :func:`simulate_source_counts`; contiguous patches) at every flux limit.

    Parameters
    ----------
    sims : pandas.DataFrame
        The rows of :func:`simulate_source_counts` of one channel.
    models : sequence of str
        The models' names, in the order of the output.
    flux_limits_jy : sequence of float
        The flux limits (Jy), sorted ascending in the output.

    Returns
    -------
    pandas.DataFrame
        One row per model, half sky and flux limit: ``model``, ``channel``, ``flux_limit_jy``
        (Jy), ``half_sky``, ``k3_ps`` ((Delta T / T)^3) and ``k4_ps`` ((Delta T / T)^4).

    Raises
    ------
    ValueError
        If a half sky's patches are not contiguous (or as :func:`source_count_cumulants`).
    """
    out = []
    fluxes = sorted(flux_limits_jy)
    for name in models:
        rows = sims[sims["model"] == name]
        k = source_count_cumulants(rows, fluxes)
        half = rows.drop_duplicates("patch").sort_values("patch")["half_sky"].to_numpy()
        (channel,) = rows["channel"].unique()
        for h in np.unique(half):
            where = np.flatnonzero(half == h)
            if where[-1] - where[0] + 1 != where.size:
                raise ValueError(f"{name}, half sky {h}: its patches are not contiguous")
            part = k[where[0] : where[-1] + 1]
            for j, s_lim in enumerate(fluxes):
                out.append(
                    dict(
                        model=name,
                        channel=channel,
                        flux_limit_jy=s_lim,
                        half_sky=int(h),
                        k3_ps=part[:, j, 0].mean(),
                        k4_ps=part[:, j, 1].mean(),
                    )
                )
    return pd.DataFrame(out)


def table4_counts_models(half_skies: pd.DataFrame, channel, paper_dezotti: pd.DataFrame, paper_toffolatti: pd.DataFrame) -> pd.DataFrame:
    """Table 4 of one channel: mean and rms over half skies of K3_ps, K4_ps per counts model and flux limit.

    Beside the paper's K_ps of the De Zotti counts it simulated (Table 3) and of the Toffolatti
    et al. (1998) counts (Table 4).

    Parameters
    ----------
    half_skies : pandas.DataFrame
        The rows of :func:`source_only_half_skies`.
    channel : psng.sky.instrument.Channel
        The channel (its name; its paper rows matched by frequency).
    paper_dezotti : pandas.DataFrame
        The paper's Table 3, whole (column ``channel_ghz``).
    paper_toffolatti : pandas.DataFrame
        The paper's Table 4, whole (column ``channel_ghz``).

    Returns
    -------
    pandas.DataFrame
        Per model and flux limit (Jy): ``channel``, ``k3_ps_mean``, ``k3_ps_rms``
        ((Delta T / T)^3), ``k4_ps_mean``, ``k4_ps_rms`` ((Delta T / T)^4) and the paper's
        ``k{m}_paper_dezotti``, ``k{m}_paper_toffolatti`` (NaN where it has no row).
    """
    from psng.analysis.cumulant_fit import mean_rms

    agg = mean_rms(half_skies, ["model", "flux_limit_jy"], ["k3_ps", "k4_ps"]).reset_index()
    agg.insert(1, "channel", channel.name)
    ref3 = channel.paper_rows(paper_dezotti).set_index("flux_limit_jy")
    ref4 = channel.paper_rows(paper_toffolatti).set_index("flux_limit_jy")
    for m in ("k3", "k4"):
        agg[f"{m}_paper_dezotti"] = agg.flux_limit_jy.map(ref3[f"{m}_ps_mean"])
        agg[f"{m}_paper_toffolatti"] = agg.flux_limit_jy.map(ref4[f"{m}_ps_mean"])
    return agg


def model_separation(table: pd.DataFrame, estimates: pd.DataFrame, models, flux_limits_jy) -> pd.DataFrame:
    """How far apart one half sky puts each pair of counts models (Table 4), for one channel.

    |K_a - K_b| / sigma, K the models' mean K3_ps, K4_ps and sigma the rms over half skies of
    one half sky's MHWF estimate.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`table4_counts_models` of the channel.
    estimates : pandas.DataFrame
        The half-sky rows of one estimator of Table 3: columns ``flux_limit_jy`` (Jy), ``k3``,
        ``k4``.
    models : sequence of str
        The models, whose pairs are taken in this order.
    flux_limits_jy : sequence of float
        The flux limits (Jy), sorted ascending in the output.

    Returns
    -------
    pandas.DataFrame
        One row per pair and flux limit: ``channel``, ``model_a``, ``model_b``,
        ``flux_limit_jy``, ``k3_sigma_half_sky`` ((Delta T / T)^3), ``k3_separation``
        (dimensionless), ``k4_sigma_half_sky`` ((Delta T / T)^4), ``k4_separation`` (NaN at a
        flux limit the estimates lack); no row for a single model.
    """
    from itertools import combinations

    (channel,) = table["channel"].unique()
    sigma = estimates.groupby("flux_limit_jy")[["k3", "k4"]].std()
    pairs = []
    for a, b in combinations(models, 2):
        for flux in sorted(flux_limits_jy):
            ka = table[(table.model == a) & np.isclose(table.flux_limit_jy, flux)].iloc[0]
            kb = table[(table.model == b) & np.isclose(table.flux_limit_jy, flux)].iloc[0]
            row = dict(channel=channel, model_a=a, model_b=b, flux_limit_jy=flux)
            for m in ("k3", "k4"):
                s = float(sigma.loc[flux, m]) if flux in sigma.index else np.nan
                row[f"{m}_sigma_half_sky"] = s
                row[f"{m}_separation"] = abs(ka[f"{m}_ps_mean"] - kb[f"{m}_ps_mean"]) / s
            pairs.append(row)
    columns = ["channel", "model_a", "model_b", "flux_limit_jy"] + [
        f"{m}_{q}" for m in ("k3", "k4") for q in ("sigma_half_sky", "separation")
    ]
    return pd.DataFrame(pairs, columns=columns)  # no pair (one model): no row


def _read_counts(path):
    """The counts model of a file of rule counts_model."""
    import json

    from psng.sky.counts import from_json_dict

    with open(path) as f:
        return from_json_dict(json.load(f))


def source_cumulant_checks(rows: pd.DataFrame, channels, instrument: dict, counts_files, patch) -> pd.DataFrame:
    """:func:`source_cumulant_check` of every channel (rule eq14_check), one table.

    Parameters
    ----------
    rows : pandas.DataFrame
        The fit set's :data:`SOURCE_ROWS` of every channel.
    channels : list of str
        The channels, in the order of ``counts_files``.
    instrument : dict
        Channel -> its ``instrument`` slice (:meth:`psng.sky.instrument.Channel.from_config`).
    counts_files : list of str or pathlib.Path
        Each channel's counts model (rule counts_model).
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    pandas.DataFrame
        The rows of :func:`source_cumulant_check`, channel after channel.
    """
    from psng.sky.instrument import Channel

    tables = []
    for name, counts_file in zip(channels, counts_files, strict=True):
        channel = Channel.from_config(name, instrument[name])
        tables.append(source_cumulant_check(rows[rows.channel == name], channel, _read_counts(counts_file), patch))
    return pd.concat(tables, ignore_index=True)


def counts_check(
    channels, instrument: dict, pairs, model_files, sim_files, paper_table3, paper_table4, patch, flux_limits_jy
) -> pd.DataFrame:
    """Every counts model against eqs 27 and 29 and the paper's K3_ps, K4_ps (rule counts_check).

    :func:`counts_model_check` of each channel, with the models that cover it.

    Parameters
    ----------
    channels : list of str
        The channels.
    instrument : dict
        Channel -> its ``instrument`` slice (:meth:`psng.sky.instrument.Channel.from_config`).
    pairs : list of (str, str)
        (counts model, channel) of each of ``model_files`` and ``sim_files``, model-major; a
        channel has only the models that cover it (a cumulant_fit model needs the paper's rows
        at its frequency).
    model_files, sim_files : list of str or pathlib.Path
        Each pair's counts model (rule counts_model) and source-only patches
        (:func:`simulate_source_counts`).
    paper_table3, paper_table4 : str or pathlib.Path
        The paper's Tables 3 and 4 (:func:`psng.sky.counts_calibration.read_paper_cumulants`;
        NaN, no paper value, at a frequency the paper did not simulate).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    flux_limits_jy : list of float
        The flux limits of the check (Jy).

    Returns
    -------
    pandas.DataFrame
        The rows of :func:`counts_model_check`, channel after channel.
    """
    from psng.io import read_checked
    from psng.sky.counts_calibration import read_paper_cumulants
    from psng.sky.instrument import Channel

    keys = [tuple(pair) for pair in pairs]
    model_files = dict(zip(keys, model_files, strict=True))
    sim_files = dict(zip(keys, sim_files, strict=True))
    tables = []
    for name in channels:
        channel = Channel.from_config(name, instrument[name])
        names = [model for model, ch in keys if ch == name]
        models = {model: _read_counts(model_files[model, name]) for model in names}
        # each file must be the model's and channel's (its metadata), not another copied over it
        sims = [read_checked(sim_files[model, name], {"counts_model": model, "channel": name}) for model in names]
        sims = pd.concat(sims, ignore_index=True)
        paper = {
            "paper_table3": read_paper_cumulants(paper_table3, channel.frequency_ghz, missing_ok=True),
            "paper_table4": read_paper_cumulants(paper_table4, channel.frequency_ghz, missing_ok=True),
        }
        print(f"{name}: counts models {names}" + ("" if len(paper["paper_table3"]) else "; no paper value at this frequency"))
        tables.append(counts_model_check(sims, models, channel, patch, flux_limits_jy, paper))
    return pd.concat(tables, ignore_index=True)


def noise_check(channels, instrument: dict, pool_files, rows: pd.DataFrame, paper: pd.DataFrame) -> pd.DataFrame:
    """The unfiltered noise K4 of each channel and zone (rule noise_check): pool, simulations, paper.

    From its rms-map pool (:func:`psng.sky.rms_pool.pool_k4`; the pool's hits per 3' pixel
    beside it), from the pool's hit histograms (:func:`psng.sky.rms_pool.histogram_k4`: exact,
    K4 / sigma^4 = 3 Var(1/N) / E(1/N)^2 per map, and the rms of one patch's k4 that the pool
    predicts, :func:`psng.sky.rms_pool.half_sky_k4` with one patch), from the gaussian set's
    noise maps, and from the paper's Table 2 noise rows.

    Parameters
    ----------
    channels : list of str
        The channels with scanning noise, in the order of ``pool_files``.
    instrument : dict
        Channel -> its ``instrument`` slice (:meth:`psng.sky.instrument.Channel.from_config`).
    pool_files : list of str or pathlib.Path
        Each channel's rms-map pool (:func:`psng.sky.rms_pool.rms_pools`).
    rows : pandas.DataFrame
        The gaussian set's :data:`NOISE_ROWS` of every channel.
    paper : pandas.DataFrame
        The paper's Table 2 (its noise rows; NaN, no paper value, at a frequency the paper did
        not simulate).

    Returns
    -------
    pandas.DataFrame
        One row per channel and zone: ``mean_rms`` (rms of the pool's rms maps, Delta T / T),
        ``k4_pool``, ``k4_over_sigma4_pool``, the hits per 3' pixel at the 5, 50 and 95 %
        quantiles and ``zero_hit_pixels``; from the hit histograms ``k4_hits``,
        ``k4_over_sigma4_hits`` (means over the pool's maps) and ``k4_rms_hits`` (the predicted
        rms of one patch's k4); the simulated ``k4_sim_mean``, its standard error ``k4_sim_sem``,
        the rms of the patches' k4 ``k4_sim_rms`` and the mean of their k4 / k2^2
        ``k4_over_sigma4_sim``; ``k4_paper`` and ``ratio_to_paper`` (simulated over paper), and
        ``k3_sim_mean``, ``k3_paper`` ((Delta T / T)^3, ^4).

    Raises
    ------
    ValueError
        If a pool file has no hit histograms (made before
        :data:`psng.sky.scanning.POOL_FORMAT` 2), naming it and the rule to rerun.
    """
    from psng.integrity import load_npz
    from psng.labels import NOISE_ZONES, table2_noise_row
    from psng.sky.instrument import Channel
    from psng.sky.rms_pool import half_sky_k4, histogram_k4, pool_k4

    out = []
    for name, pool_file in zip(channels, pool_files, strict=True):
        paper_rows = Channel.from_config(name, instrument[name]).paper_rows(paper)
        _, pools = load_npz(pool_file, {"channel": name})  # the channel's pool, each array checked (psng.integrity)
        missing = [f"hit_histogram_{z}" for z in NOISE_ZONES if f"hit_histogram_{z}" not in pools]
        if missing:
            raise ValueError(
                f"{pool_file}: no {', '.join(missing)} (a pool made before psng.sky.scanning.POOL_FORMAT 2): "
                "remake it with `snakemake --cores 2 --forcerun rms_pool`"
            )
        for zone in NOISE_ZONES:
            rms = pools[zone].astype(np.float64)
            k4, k4_over_sigma4 = pool_k4(rms)
            quantiles = dict(zip(*pools[f"hit_quantiles_{zone}"], strict=True))  # hits per 3' pixel
            exact = histogram_k4(pools[f"hit_histogram_{zone}"], float(rms.mean()))  # the scale of rms_from_hits
            _, k4_rms_hits = half_sky_k4(exact["k4"], exact["k4_variance"], 1)
            sims = rows[(rows.channel == name) & (rows.zone == zone)]
            ref = paper_rows[paper_rows.component == table2_noise_row(zone)]
            k4_paper = float(ref.k4_mean.iloc[0]) if len(ref) else np.nan
            k3_paper = float(ref.k3_mean.iloc[0]) if len(ref) else np.nan
            out.append(
                dict(
                    channel=name,
                    zone=zone,
                    mean_rms=float(np.sqrt((rms**2).mean())),
                    k4_pool=float(k4.mean()),
                    k4_over_sigma4_pool=float(k4_over_sigma4.mean()),
                    hits_q05=float(quantiles[0.05]),
                    hits_q50=float(quantiles[0.5]),
                    hits_q95=float(quantiles[0.95]),
                    zero_hit_pixels=int(pools[f"zero_hits_{zone}"]),
                    k4_hits=float(exact["k4"].mean()),
                    k4_over_sigma4_hits=float(exact["k4_over_sigma4"].mean()),
                    k4_rms_hits=k4_rms_hits,
                    k4_sim_mean=float(sims.k4.mean()),
                    k4_sim_sem=float(sims.k4.std(ddof=1) / np.sqrt(len(sims))),
                    k4_sim_rms=float(sims.k4.std(ddof=1)),
                    k4_over_sigma4_sim=float((sims.k4 / sims.k2**2).mean()),
                    k4_paper=k4_paper,
                    ratio_to_paper=float(sims.k4.mean()) / k4_paper,
                    k3_sim_mean=float(sims.k3.mean()),
                    k3_paper=k3_paper,
                )
            )
    return pd.DataFrame(out)
