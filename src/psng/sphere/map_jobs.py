"""The jobs of ``snakemake maps`` (workflow/rules/maps.smk), file in, file out.

Each function is one rule's work on a user's map: it reads the rule's inputs, calls
:mod:`psng.sphere.maps`, :mod:`psng.sphere.null` and :mod:`psng.sphere.tables`, and writes what
the rule writes, so that the scripts stay thin.  The model: ``docs/models.md``, "A user's HEALPix map".
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pyarrow as pa

from psng.labels import TEST_STATISTICS, ConfigError
from psng.sphere.filters import map_window
from psng.sphere.healpix import lmax_of
from psng.sphere.maps import CASE_MAP, MAP_SCHEMA, MAP_SET, MapAnalysis, MapEntry, map_regions, statistics_rows
from psng.sphere.montecarlo import filter_columns
from psng.sphere.null import null_rms, observed_cl, read_null, simulate_null
from psng.sphere.regions import Regions
from psng.sphere.tables import CumulantFit, gaussianity

__all__ = [
    "read_scales",
    "map_provenance",
    "mask_job",
    "analysis_of",
    "scales_job",
    "map_job",
    "null_job",
    "gaussianity_job",
    "cumulants_job",
]


def read_scales(path) -> dict:
    """``mhwN`` -> R_opt (arcmin) from the map's optimal-scale file (rule map_scales).

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file (:func:`psng.sphere.jobs.sphere_scales`'s record).

    Returns
    -------
    dict
        ``"mhw1"`` ... ``"mhw3"`` -> the scale (arcmin).
    """
    from psng.sphere.jobs import read_sphere_scales

    return read_sphere_scales(path)


def map_provenance(params: dict, entry: MapEntry, nside: int, realisations=None) -> dict:
    """What a map's rows file records of its job (``psng.params`` of :func:`psng.io.write_table`).

    Parameters
    ----------
    params : dict
        The job's params.
    entry : MapEntry
        The map (its name).
    nside : int
        The map's nside.
    realisations : iterable of int, optional
        The null job's realisations (default None: the map's own rows).

    Returns
    -------
    dict
        ``params`` with ``map``, ``nside`` and, for a null job, ``realisations`` (list).
    """
    identity = {"map": entry.name, "nside": nside}
    if realisations is not None:
        identity["realisations"] = list(realisations)
    return {**params, **identity}


def mask_job(entry: MapEntry, map_file, mask_file, output) -> Regions:
    """Rule map_mask: the map's kept pixels (|b| >= b_min, the mask > 1/2, observed), saved, logged.

    Parameters
    ----------
    entry : MapEntry
        The map.
    map_file : str or pathlib.Path
        The map (its unobserved pixels: UNSEEN or NaN).
    mask_file : str or pathlib.Path or None
        The entry's mask (None without one).
    output : str or pathlib.Path
        The ``.npy`` written: one bool per RING pixel.

    Returns
    -------
    psng.sphere.regions.Regions
        The map's regions (:func:`psng.sphere.maps.map_regions`).

    Raises
    ------
    ConfigError
        If fewer than two regions are wholly kept (naming ``maps.<name>.mask`` / ``b_min_deg``).
    """
    from psng.sphere.fitsio import read_map
    from psng.sphere.healpix import nside_of

    sky = read_map(map_file)
    keep = np.isfinite(sky)
    if mask_file is not None:
        keep &= np.nan_to_num(read_map(mask_file), nan=0.0) > 0.5
    nside = nside_of(sky)
    regions = map_regions(nside, entry.b_min_deg, entry.region_nside, keep)
    print(f"map {entry.name}: nside {nside}, {regions.kept_fraction:.4f} of the sky kept (|b| >= {entry.b_min_deg}, mask, observed)")
    print(f"{regions.n_regions} regions of nside {entry.region_nside} ({regions.region_area_deg2:.1f} deg^2) wholly kept")
    if regions.n_regions < 2:
        raise ConfigError(
            f"config key 'maps.{entry.name}.mask': only {regions.n_regions} superpixels of nside {entry.region_nside} are wholly kept "
            f"at |b| >= {entry.b_min_deg}: check the mask and b_min_deg, or raise region_nside (smaller regions)"
        )
    keep_all = np.zeros(sky.size, dtype=bool)
    keep_all[regions.order] = True
    np.save(output, keep_all)
    return regions


def analysis_of(entry: MapEntry, keep_file, scales_file, fwhm_arcmin: float, window_file=None, nthreads: int = 1) -> MapAnalysis:
    """The map's :class:`psng.sphere.maps.MapAnalysis` from the files of its rules.

    Parameters
    ----------
    entry : MapEntry
        The map (b_min_deg, region_nside, sampling, iterations, fit_offsets_arcmin).
    keep_file : str or pathlib.Path
        Its kept pixels (rule map_mask).
    scales_file : str or pathlib.Path
        Its optimal scales (rule map_scales).
    fwhm_arcmin : float
        The channel's beam FWHM (arcmin).
    window_file : str or pathlib.Path, optional
        The pixel window of its nside (rule pixel_window); needed where ``sampling`` is pixel_averaged.
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    MapAnalysis
        The map's processing.
    """
    from psng.sphere.jobs import read_window

    keep = np.load(keep_file)
    nside = int(round(np.sqrt(keep.size / 12)))
    lmax = lmax_of(nside)
    window_l = map_window(fwhm_arcmin, lmax, read_window(window_file, lmax) if entry.pixel_averaged else None)
    regions = map_regions(nside, entry.b_min_deg, entry.region_nside, keep)
    columns = filter_columns(read_scales(scales_file), entry.fit_offsets_arcmin, window_l)
    return MapAnalysis(regions, columns, entry.iterations, nthreads)


def scales_job(entry: MapEntry, files: dict, beam: dict, noise: dict, output) -> dict:
    """Rule map_scales: the optimal scales of MHW1-3 on the sphere for the map (eqs 6-7).

    :func:`psng.sphere.jobs.sphere_scales` with the map's noise (:func:`psng.sphere.null.null_rms`) and window
    (b_l w_l, or b_l for a map sampled at pixel centres), written as JSON.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``map`` (for its nside), ``cl`` (rule sphere_spectrum), ``window`` (rule pixel_window;
        None for pixel_centres), ``rms`` or ``hits``.
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    noise : dict
        ``noise_rms`` (per zone), ``pixel_arcmin``, ``low_zone_fraction`` (None with an rms map).
    output : str or pathlib.Path
        The JSON file.

    Returns
    -------
    dict
        The record (:func:`psng.sphere.jobs.sphere_scales`).
    """
    import json
    from pathlib import Path

    from psng.sky.spectra import read_cl
    from psng.sphere.fitsio import read_header
    from psng.sphere.jobs import read_window, sphere_scales

    nside = read_header(files["map"])["nside"]
    lmax = lmax_of(nside)
    rms = null_rms(entry, noise["noise_rms"], nside, noise["pixel_arcmin"], files.get("rms"), files.get("hits"), noise["low_zone_fraction"])
    window = read_window(files["window"], lmax) if entry.pixel_averaged else None
    record = sphere_scales(read_cl(files["cl"]), window, rms, entry.channel, beam, nside)
    record["sampling"] = entry.sampling
    Path(output).write_text(json.dumps(record, indent=2))
    print(json.dumps(record, indent=2))
    return record


def _removed_dipole_line(name: str, fit: np.ndarray) -> str:
    """The log line of what :meth:`psng.sphere.maps.MapAnalysis.filled` removes from a map (uK_CMB).

    ``fit`` is :meth:`psng.sphere.maps.MapAnalysis.monopole_dipole`'s (Delta T / T): the monopole, and the
    dipole's amplitude and direction.
    """
    import healpy as hp

    from psng.units import T_CMB_K

    amplitude = float(np.linalg.norm(fit[1:]))
    lon, lat = hp.vec2ang(fit[1:] / amplitude, lonlat=True) if amplitude > 0 else (np.array([np.nan]), np.array([np.nan]))
    return (
        f"map {name}: monopole {fit[0] * T_CMB_K * 1e6:.4g} uK_CMB and dipole {amplitude * T_CMB_K * 1e6:.4g} uK_CMB toward "
        f"(l, b) = ({lon[0]:.1f}, {lat[0]:.1f}) deg over the kept sky, removed before the filters (as from the null's skies)"
    )


def map_job(entry: MapEntry, files: dict, beam: dict, params: dict, output, nthreads: int = 1) -> pa.Table:
    """Rule map_statistics: the map's rows (its regions and whole kept sky per filter column), written.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``map``, ``keep``, ``scales``, ``window`` (None for pixel_centres).
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    params : dict
        The job's params (recorded, :func:`map_provenance`).
    output : str or pathlib.Path
        The Parquet file (:data:`psng.sphere.maps.MAP_SCHEMA`).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    pyarrow.Table
        The rows written.
    """
    from psng.io import write_table
    from psng.sphere.fitsio import read_map

    setup = analysis_of(entry, files["keep"], files["scales"], beam["fwhm_arcmin"], files.get("window"), nthreads)
    t0 = time.perf_counter()
    sky = read_map(files["map"], entry.units)
    print(_removed_dipole_line(entry.name, setup.monopole_dipole(sky)))
    table = statistics_rows(
        setup.statistics(sky), setup, map_name=entry.name, channel=entry.channel, sim_set=MAP_SET, case=CASE_MAP, sky=-1
    )
    print(f"map {entry.name}: {len(setup.columns)} filters, {setup.regions.n_regions} regions, in {time.perf_counter() - t0:.1f} s")
    write_table(table, output, map_provenance(params, entry, setup.nside), schema=MAP_SCHEMA)
    return table


def null_job(entry: MapEntry, files: dict, beam: dict, noise: dict, params: dict, realisations, output, nthreads: int = 1) -> pa.Table:
    """Rule map_null: the null skies of one chunk and their training skies (:func:`psng.sphere.null.simulate_null`), written.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``keep``, ``scales``, ``cl``, ``window`` (None for pixel_centres), ``counts`` (the
        channel's counts model, JSON), ``rms`` or ``hits``.
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    noise : dict
        ``noise_rms``, ``pixel_arcmin``, ``low_zone_fraction``.
    params : dict
        The job's params (``seed``; recorded).
    realisations : iterable of int
        The chunk's realisations (one of :attr:`psng.sphere.maps.MapEntry.null_chunks`).
    output : str or pathlib.Path
        The Parquet file (:data:`psng.sphere.maps.MAP_SCHEMA`).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    pyarrow.Table
        The rows written.
    """
    import json
    from pathlib import Path

    from psng.io import write_table
    from psng.sky.counts import from_json_dict
    from psng.sky.spectra import read_cl

    setup = analysis_of(entry, files["keep"], files["scales"], beam["fwhm_arcmin"], files.get("window"), nthreads)
    rms = null_rms(
        entry, noise["noise_rms"], setup.nside, noise["pixel_arcmin"], files.get("rms"), files.get("hits"), noise["low_zone_fraction"]
    )
    cl_observed = observed_cl(read_cl(files["cl"]), setup.columns[0].kernel.window_l)
    counts = from_json_dict(json.loads(Path(files["counts"]).read_text()))
    realisations = [int(r) for r in realisations]
    table = simulate_null(
        entry, setup, cl_observed, rms, int(params["seed"]), realisations, counts=counts, frequency_ghz=beam["frequency_ghz"], log=print
    )
    write_table(table, output, map_provenance(params, entry, setup.nside, realisations), schema=MAP_SCHEMA)
    return table


def gaussianity_job(entry: MapEntry, map_file, null_files, significance: float, output) -> pd.DataFrame:
    """Rule map_gaussianity: :func:`psng.sphere.tables.gaussianity` of the map's rows against its null's, written as CSV.

    Parameters
    ----------
    entry : MapEntry
        The map (its flux limit: the training skies of the combined row).
    map_file : str or pathlib.Path
        The map's rows (rule map_statistics).
    null_files : list
        Its null's files (rule map_null).
    significance : float
        ``tests.significance``.
    output : str or pathlib.Path
        The CSV written.

    Returns
    -------
    pandas.DataFrame
        The table, the map's name first.
    """
    columns = ["case", "sky", "region", "component", "filter", "scale_offset_arcmin", *TEST_STATISTICS]
    table = gaussianity(
        pd.read_parquet(map_file, columns=columns), read_null(null_files, entry, columns), significance, entry.flux_limit_jy
    )
    table.insert(0, "map", entry.name)
    print(table.to_string())
    table.to_csv(output, index=False, float_format="%.6g")
    return table


def cumulants_job(entry: MapEntry, files: dict, null_files, beam: dict, pixel_arcmin: float, output) -> pd.DataFrame:
    """Rule map_cumulants: :meth:`psng.sphere.tables.CumulantFit.table` of the map against its null, written as CSV.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``rows`` (the map's, rule map_statistics), ``keep``, ``scales``, ``window`` (None for
        pixel_centres), ``counts``.
    null_files : list
        The null's files (rule map_null).
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    pixel_arcmin : float
        The paper's pixel (A_p of the K_ps).
    output : str or pathlib.Path
        The CSV written.

    Returns
    -------
    pandas.DataFrame
        The table, the map's name first.
    """
    import json
    from pathlib import Path

    from psng.sky.counts import from_json_dict
    from psng.sphere.jobs import read_window

    scales = read_scales(files["scales"])
    nside = int(round(np.sqrt(np.load(files["keep"], mmap_mode="r").size / 12)))
    lmax = lmax_of(nside)
    window_l = map_window(beam["fwhm_arcmin"], lmax, read_window(files["window"], lmax) if entry.pixel_averaged else None)
    kernels = {(c.filter, c.scale_arcmin): c.kernel for c in filter_columns(scales, entry.fit_offsets_arcmin, window_l)}
    null = read_null(null_files, entry)
    fit = CumulantFit.from_null(null, kernels, beam["frequency_ghz"], pixel_arcmin, entry.flux_limit_jy)
    window = "b_l w_l" if entry.pixel_averaged else "b_l"
    print(f"eq. 14 design: int K^m dOmega of {len(kernels)} kernels f_l W_l, W_l = {window} (nside {nside})")
    counts = from_json_dict(json.loads(Path(files["counts"]).read_text()))
    table = fit.table(pd.read_parquet(files["rows"]), null, counts)
    table.insert(0, "map", entry.name)
    print(table.to_string())
    table.to_csv(output, index=False, float_format="%.6g")
    return table
