"""The jobs of ``snakemake sphere`` (workflow/rules/sphere.smk), file in, file out.

Each function is one rule's work: it reads the rule's inputs, calls the science of
:mod:`psng.sphere` and returns or writes what the rule writes, so that the scripts stay thin.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from psng.sphere.filters import channel_optimal_scales, map_window, white_noise_power
from psng.sphere.healpix import lmax_of

__all__ = [
    "named_files",
    "sphere_spectrum",
    "noise_job",
    "read_window",
    "noise_power_of",
    "sphere_scales",
    "scales_job",
    "read_sphere_scales",
    "sky_job",
    "read_skies",
    "tables_job",
]


def named_files(inputs) -> dict:
    """A rule's named inputs as name -> path.

    A list of one path is that path, an empty list (an optional input the rule does not need)
    None, a longer list stays a list.

    Parameters
    ----------
    inputs : mapping
        Name -> a path or a list of paths (Snakemake's ``snakemake.input``, or a dict).

    Returns
    -------
    dict
        Name -> str, None or list of str (the paths as text).
    """
    out = {}
    for name, value in inputs.items():
        if isinstance(value, (str, Path)):
            out[name] = str(value)
        else:
            value = list(value)
            out[name] = None if not value else str(value[0]) if len(value) == 1 else [str(v) for v in value]
    return out


def sphere_spectrum(cosmology: dict, nside: int) -> tuple[np.ndarray, str]:
    """The lensed TT C_l from CAMB to lmax = 3 nside - 1 and its file header (rule sphere_spectrum).

    Parameters
    ----------
    cosmology : dict
        The ``cosmology`` block (:func:`psng.sky.spectra.camb_lensed_tt`; dimensionless).
    nside : int
        The map's HEALPix resolution.

    Returns
    -------
    cl : numpy.ndarray
        C_l for l = 0 ... 3 nside - 1 ((Delta T / T)^2 sr).
    header : str
        The header of the file rule sphere_spectrum writes (units, lmax, the cosmology).
    """
    from psng.sky.spectra import camb_lensed_tt

    lmax = lmax_of(nside)
    t0 = time.perf_counter()
    cl = camb_lensed_tt(cosmology, lmax)
    print(f"CAMB lensed TT to l = {lmax} in {time.perf_counter() - t0:.1f} s")
    return cl, f"lensed TT C_l, (Delta T / T)^2, CAMB, l = 0..{lmax} (nside {nside}); cosmology {cosmology}"


def noise_identity(channel: str, nside: int, params: dict) -> dict:
    """What a noise file of rule sphere_noise is, checked on every read.

    Parameters
    ----------
    channel : str
        The channel's name.
    nside : int
        The map's HEALPix resolution.
    params : dict
        The rule's params (:func:`noise_job`): the configuration the file is made from.

    Returns
    -------
    dict
        ``channel``, ``nside`` and ``config_digest`` (:func:`psng.io.config_hash` of ``params``).
    """
    from psng.io import config_hash

    return {"channel": channel, "nside": int(nside), "config_digest": config_hash(params)}


def noise_job(hits_file: str | Path, params: dict, channel: str, nside: int, output: str | Path) -> dict:
    """Rule sphere_noise: the channel's noise rms per pixel of a Galactic map, saved with its identity.

    The rms (Delta T / T) per RING pixel of ``nside`` from the channel's own scan
    (:func:`psng.sphere.noise.channel_noise`), with :func:`noise_identity`.

    Parameters
    ----------
    hits_file : path
        The coarse hit map of rule hit_map (ecliptic; the zones).
    params : dict
        ``seed``, ``scan`` (instrument.<channel>.scan), ``scanning`` (the strategy keys of
        noise.scanning), ``low_zone_fraction``, ``noise_rms`` (per zone, per ``pixel_arcmin``
        pixel, Delta T / T), ``pixel_arcmin``.
    channel : str
        The channel's name.
    nside : int
        The map's HEALPix resolution.
    output : path
        The ``.npz`` written (:func:`psng.sphere.noise.save_noise`).

    Returns
    -------
    dict
        The summary numbers of :func:`psng.sphere.noise.channel_noise`.
    """
    from psng.sphere.noise import channel_noise, save_noise

    result = channel_noise(
        params["scan"],
        params["scanning"],
        np.load(hits_file),
        params["noise_rms"],
        int(nside),
        params["pixel_arcmin"],
        channel=channel,
        seed=int(params["seed"]),
        low_zone_fraction=params["low_zone_fraction"],
    )
    save_noise(output, result, noise_identity(channel, nside, params))
    print(json.dumps(result.get("summary", {}), indent=2, default=str))
    return result.get("summary", {})


def read_window(path: str | Path, lmax: int) -> np.ndarray:
    """The pixel window w_l written by rule pixel_window (l = 0 ... lmax).

    Parameters
    ----------
    path : path
        The text file of rule pixel_window (one row per l, w_l in its last column).
    lmax : int
        The highest multipole needed.

    Returns
    -------
    numpy.ndarray
        Shape (lmax + 1,): w_l (dimensionless).

    Raises
    ------
    ValueError
        If the file stops before ``lmax``.
    """
    w = np.loadtxt(path)
    w = w[:, -1] if w.ndim == 2 else w
    if w.size <= lmax:
        raise ValueError(f"{path}: pixel window to l = {w.size - 1}, lmax {lmax} needed; rm {path} and rerun")
    return w[: lmax + 1]


def noise_power_of(rms: np.ndarray) -> float:
    """N_l of white noise of per-pixel rms ``rms`` on a HEALPix map: mean(sigma_p^2) A_p.

    The angular power of independent pixel noise (any anisotropy averages over the sphere;
    :func:`psng.sphere.filters.white_noise_power`), A_p = 4 pi / 12 nside^2.

    Parameters
    ----------
    rms : numpy.ndarray
        Shape (12 nside^2,): noise rms per pixel (Delta T / T).

    Returns
    -------
    float
        N_l ((Delta T / T)^2 sr), the same at every l.
    """
    rms = np.asarray(rms, dtype=float)
    return white_noise_power(float(np.sqrt(np.mean(rms**2))), 4.0 * np.pi / rms.size)


def sphere_scales(cl: np.ndarray, window: np.ndarray, rms: np.ndarray, channel: str, beam: dict, nside: int) -> dict:
    """The optimal scales of MHW1-3 on the sphere for a channel's map, as rule sphere_scales records them.

    The scales that maximise the amplification of eqs 6-7 with the background
    C_l b_l^2 w_l^2 + N_l (:func:`psng.sphere.filters.channel_optimal_scales`).

    Parameters
    ----------
    cl : numpy.ndarray
        CMB C_l to at least 3 nside - 1 ((Delta T / T)^2 sr).
    window : numpy.ndarray
        Pixel window w_l to 3 nside - 1 (dimensionless).
    rms : numpy.ndarray
        Noise rms per pixel (Delta T / T), RING.
    channel : str
        The channel's name.
    beam : dict
        ``frequency_ghz`` (GHz), ``fwhm_arcmin`` (arcmin).
    nside : int
        The map's resolution.

    Returns
    -------
    dict
        ``channel``, ``nside``, ``lmax``, ``fwhm_arcmin`` (arcmin), ``noise_power_sr`` (N_l,
        (Delta T / T)^2 sr) and per ``mhwN`` the scale (arcmin), R / gamma and the
        amplification lambda (dimensionless).
    """
    lmax = lmax_of(nside)
    n_l = noise_power_of(rms)
    t0 = time.perf_counter()
    scales = channel_optimal_scales(cl, beam["fwhm_arcmin"], n_l, lmax, window)
    out = {"channel": channel, "nside": int(nside), "lmax": lmax, "fwhm_arcmin": beam["fwhm_arcmin"], "noise_power_sr": n_l}
    out.update({k: {kk: float(vv) for kk, vv in v.items()} for k, v in scales.items()})
    print(f"optimal scales on the sphere, {channel}, nside {nside}, in {time.perf_counter() - t0:.1f} s")
    return out


def scales_job(files: dict, beam: dict, channel: str, nside: int, noise_params: dict, output: str | Path) -> dict:
    """Rule sphere_scales: :func:`sphere_scales` from the rule's files, written as JSON.

    Parameters
    ----------
    files : dict
        ``cl`` (rule sphere_spectrum), ``window`` (rule pixel_window) and ``noise`` (rule
        sphere_noise) paths.
    beam : dict
        ``frequency_ghz`` (GHz), ``fwhm_arcmin`` (arcmin).
    channel : str
        The channel's name.
    nside : int
        The map's HEALPix resolution.
    noise_params : dict
        The params of rule sphere_noise (the noise file's identity, :func:`noise_identity`).
    output : path
        The JSON file written.

    Returns
    -------
    dict
        The record written (:func:`sphere_scales`).
    """
    from psng.sky.spectra import read_cl
    from psng.sphere.noise import load_noise

    lmax = lmax_of(nside)
    noise = load_noise(files["noise"], noise_identity(channel, nside, noise_params))
    record = sphere_scales(read_cl(files["cl"]), read_window(files["window"], lmax), noise["rms"], channel, beam, nside)
    Path(output).write_text(json.dumps(record, indent=2))
    print(json.dumps(record, indent=2))
    return record


def read_sphere_scales(path: str | Path) -> dict:
    """``mhwN`` -> R_opt (arcmin) from a file of rule sphere_scales.

    Parameters
    ----------
    path : path
        The JSON file of rule sphere_scales (:func:`scales_job`).

    Returns
    -------
    dict
        ``mhw1`` ... ``mhw3`` -> the optimal scale R_opt on the sphere (arcmin).
    """
    data = json.loads(Path(path).read_text())
    return {k: v["scale_arcmin"] for k, v in data.items() if k.startswith("mhw")}


def sky_job(files: dict, params: dict, sky: int, output: str | Path, nthreads: int = 1) -> dict:
    """One job of rule sphere_sky: every case of one full sky of one channel, to Parquet.

    Parameters
    ----------
    files : dict
        ``cl``, ``window``, ``noise``, ``scales``, ``counts`` (or None) and ``foregrounds``
        (the channel's calibration file, or None; the model's own amplitudes where the
        foreground model is literature) paths.
    params : dict
        ``seed``, ``channel``, ``beam`` (frequency_ghz, fwhm_arcmin), ``nside``, ``sphere``
        (b_min_deg, region_nside, fit_offsets_arcmin, iterations of the config block),
        ``flux_limits_jy``, ``foregrounds`` (None, or ``model``: paper_table2 or literature,
        ``components`` and ``regions`` of the foreground block, ``patch``: the flat geometry
        the fields are matched to, :func:`psng.sphere.foregrounds.sky_foregrounds`) and
        ``noise`` (the params of rule sphere_noise: the noise file's identity).
    sky : int
        The sky's index (>= 0, its random streams: :func:`psng.sphere.montecarlo.simulate_sky`).
    output : path
        The Parquet file (:data:`psng.sphere.montecarlo.SPHERE_SCHEMA`).
    nthreads : int, optional
        Threads of the transforms (the job's cores; the rows do not depend on it).

    Returns
    -------
    dict
        The seconds (s) of ``generate``, ``transforms``, ``statistics`` and ``total``, and
        ``rows``, the rows written.
    """
    from psng.io import write_table
    from psng.sky.counts import from_json_dict
    from psng.sky.instrument import Channel
    from psng.sky.spectra import read_cl
    from psng.sphere.montecarlo import SphereSky, filter_columns, simulate_sky
    from psng.sphere.noise import load_noise
    from psng.sphere.regions import Regions

    nside = int(params["nside"])
    lmax = lmax_of(nside)
    beam = params["beam"]
    channel = Channel(params["channel"], beam["frequency_ghz"], beam["fwhm_arcmin"])
    window = read_window(files["window"], lmax)
    noise = load_noise(files["noise"], noise_identity(params["channel"], nside, params["noise"]))
    sphere = params["sphere"]
    regions = Regions.build(nside, sphere["b_min_deg"], sphere["region_nside"], noise["low_zone"])
    columns = filter_columns(
        read_sphere_scales(files["scales"]), sphere["fit_offsets_arcmin"], map_window(beam["fwhm_arcmin"], lmax, window)
    )
    counts = from_json_dict(json.loads(Path(files["counts"]).read_text())) if files.get("counts") else None
    foregrounds = None
    fg = params["foregrounds"]
    if fg is not None:
        from psng.sky.foreground_calibration import model_calibration
        from psng.sphere.foregrounds import sky_foregrounds

        calibration = model_calibration(fg["model"], [files["foregrounds"]] if files.get("foregrounds") else [])
        foregrounds = sky_foregrounds(
            fg,
            beam["frequency_ghz"],
            calibration,
            fg["patch"],
            nside,
            lmax,
            sphere["b_min_deg"],
            params["seed"],
            nthreads,
        )
    job = SphereSky(
        channel=channel,
        nside=nside,
        cl=read_cl(files["cl"]),
        pixel_window=window,
        rms=noise.pop("rms").astype(np.float32),  # held in single precision (module montecarlo: memory)
        regions=regions,
        columns=columns,
        counts=counts,
        flux_limits_jy=tuple(params["flux_limits_jy"]),
        foregrounds=foregrounds,
        iterations=int(sphere["iterations"]),
        nthreads=int(nthreads),
    )
    clock: dict = {}
    t0 = time.perf_counter()
    table = simulate_sky(job, int(params["seed"]), int(sky), clock)
    write_table(table, output, {**params, "sky": int(sky)}, schema=None)
    clock["total"] = time.perf_counter() - t0
    clock["rows"] = table.num_rows
    print(json.dumps({k: round(v, 2) if isinstance(v, float) else v for k, v in clock.items()}))
    return clock


def read_skies(files) -> pd.DataFrame:
    """The rows of the sky files of rule sphere_sky, as one frame.

    Parameters
    ----------
    files : iterable of path
        The Parquet files of rule sphere_sky (:func:`sky_job`).

    Returns
    -------
    pandas.DataFrame
        Their rows of :data:`psng.sphere.montecarlo.SPHERE_SCHEMA`, file after file (units of
        the schema: Delta T / T and its powers, arcmin, Jy).

    Raises
    ------
    ValueError
        If a file is unreadable or does not hold one sky's rows of
        :data:`psng.sphere.montecarlo.SPHERE_SCHEMA`; the message names it with its ``rm``.
    """
    import pyarrow.parquet as pq

    from psng.sphere.montecarlo import SPHERE_SCHEMA

    frames = []
    for path in files:
        try:
            table = pq.read_table(path)
        except Exception as err:  # noqa: BLE001 (any unreadable file gets the same fix)
            raise ValueError(f"{path}: unreadable ({err}); rm {path} and rerun") from err
        if table.schema.remove_metadata() != SPHERE_SCHEMA or table.num_rows == 0:
            raise ValueError(f"{path}: not a sphere_sky file of this version; rm {path} and rerun")
        frames.append(table.to_pandas())
    return pd.concat(frames, ignore_index=True)


def tables_job(files: dict, params: dict) -> dict:
    """Rule sphere_tables: Tables 1, 3 and 5 on the sphere (:mod:`psng.sphere.tables`).

    Parameters
    ----------
    files : dict
        ``skies`` (every sky file), ``scales`` (per channel, in ``params["channels"]``'
        order), ``window`` (the pixel window) and ``counts`` (per channel).
    params : dict
        ``channels``, ``instrument`` (beam per channel), ``sphere`` (nside, fit_offsets_arcmin),
        ``pixel_arcmin`` and ``tests`` (significance, confidence, interval, half_sky_rule,
        half_sky_detection_probability).

    Returns
    -------
    dict
        ``table1`` (:func:`psng.sphere.tables.power_table`), ``table3``
        (:func:`psng.sphere.tables.powerlaw_table`: K3, K4, alpha, A over skies) and
        ``per_sky`` (:func:`psng.sphere.tables.cumulant_table` of every channel).
    """
    from psng.sky.counts import from_json_dict
    from psng.sphere.montecarlo import filter_columns
    from psng.sphere.tables import cumulant_table, power_table, powerlaw_table

    rows = read_skies(files["skies"])
    tests = params["tests"]
    nside = int(params["sphere"]["nside"])
    lmax = lmax_of(nside)
    window = read_window(files["window"][0], lmax)
    table1 = power_table(
        rows, tests["significance"], tests["confidence"], tests["interval"], tests["half_sky_rule"], tests["half_sky_detection_probability"]
    )
    per_sky = []
    for channel, scales_file, counts_file in zip(params["channels"], files["scales"], files["counts"], strict=True):
        beam = params["instrument"][channel]
        columns = filter_columns(
            read_sphere_scales(scales_file), params["sphere"]["fit_offsets_arcmin"], map_window(beam["fwhm_arcmin"], lmax, window)
        )
        kernels = {(c.filter, c.scale_arcmin): c.kernel for c in columns}
        counts = from_json_dict(json.loads(Path(counts_file).read_text()))
        fit = cumulant_table(rows[rows["channel"] == channel], kernels, counts, beam["frequency_ghz"], params["pixel_arcmin"])
        per_sky.append(fit.assign(channel=channel))
    per_sky = pd.concat(per_sky, ignore_index=True)
    return {"table1": table1, "table3": powerlaw_table(per_sky), "per_sky": per_sky}
