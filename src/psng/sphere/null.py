"""The null of a user's map and its training skies: Gaussian full skies made and processed as the map.

Each null sky is the CMB of the map's window and the map's noise, masked, filled and filtered
as the map (:class:`psng.sphere.maps.MapAnalysis`); its training sky adds Poisson sources below
the map's flux limit.  The model: ``docs/models.md``, "A user's HEALPix map" (the null).
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pyarrow as pa

from psng.labels import CASE_GAUSSIAN, case_label
from psng.sphere.filters import synthesis
from psng.sphere.maps import NULL_SET, SAMPLINGS, MapAnalysis, MapEntry, statistics_rows
from psng.sphere.sources import point_source_alm, source_map, uniform_directions
from psng.units import flux_to_temperature_factor

__all__ = ["observed_cl", "source_sky", "simulate_null", "read_null", "null_rms"]


def observed_cl(cl: np.ndarray, window_l: np.ndarray) -> np.ndarray:
    """C_l W_l^2 of the CMB as the map saw it, l = 0 ... the window's lmax ((Delta T / T)^2 sr).

    Parameters
    ----------
    cl : numpy.ndarray
        CMB C_l, l = 0 ... at least the window's lmax ((Delta T / T)^2 sr).
    window_l : numpy.ndarray
        W_l = b_l w_l (or b_l), :func:`psng.sphere.filters.map_window`.

    Returns
    -------
    numpy.ndarray
        C_l W_l^2.

    Raises
    ------
    ValueError
        If the C_l stop before the window's lmax.
    """
    lmax = window_l.size - 1
    if cl.size < lmax + 1:
        raise ValueError(f"C_l tabulated to l = {cl.size - 1}, the map's lmax is {lmax}")
    return np.asarray(cl[: lmax + 1], dtype=float) * np.asarray(window_l, dtype=float) ** 2


def source_sky(
    rng: np.random.Generator,
    counts,
    flux_limit_jy: float,
    frequency_ghz: float,
    nside: int,
    *,
    window_l: np.ndarray | None = None,
    fwhm_arcmin: float | None = None,
    kind: str = "window",
    sub_level: int = 2,
    nthreads: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """A full-sky map of Poisson sources of ``counts`` below the flux limit, their fluxes and colatitudes.

    The fluxes are drawn over the whole sphere (:meth:`psng.sky.counts.SourceCounts.sample`), then
    a uniform direction for each (:func:`psng.sphere.sources.uniform_directions`), both from
    ``rng``; those at or above ``flux_limit_jy`` are dropped.  A source of flux S is g S delta on
    the sky (eq. 28), at its exact position.

    Parameters
    ----------
    rng : numpy.random.Generator
        The sources' stream.
    counts : psng.sky.counts.SourceCounts
        dn/dS (Jy^-1 sr^-1), between its S_min and S_max.
    flux_limit_jy : float
        S_lim (Jy).
    frequency_ghz : float
        The channel's frequency (g of eq. 28).
    nside : int
        The map's resolution.
    window_l : numpy.ndarray, optional
        ``kind="window"``: W_l of the map; the map is the synthesis at pixel centres of the
        sources' a_lm times W_l, l <= its lmax (the null's way: C_l W_l^2 is its CMB's).
    fwhm_arcmin : float, optional
        ``kind`` ``pixel_averaged`` or ``pixel_centres``: the Gaussian beam, and the map made by
        :func:`psng.sphere.sources.source_map` (pixel means of the beam-convolved sky, Richardson
        of ``sub_level``; or its values at the pixel centres).
    kind : str, optional
        ``window`` (default), ``pixel_averaged`` or ``pixel_centres``.
    sub_level : int, optional
        The sub-pixel level of ``pixel_averaged`` (default 2).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    sky : numpy.ndarray
        The map (Delta T / T), RING.
    flux : numpy.ndarray
        The fluxes of the sources in it (Jy).
    colatitude : numpy.ndarray
        Their colatitudes (rad; Galactic: |cos| = sin |b|).

    Raises
    ------
    ValueError
        If ``kind`` is unknown or lacks its window or beam.
    """
    flux = counts.sample(rng, 4.0 * np.pi)
    theta, phi = uniform_directions(rng, flux.size)
    below = flux < flux_limit_jy
    flux, theta, phi = flux[below], theta[below], phi[below]
    amplitude = float(flux_to_temperature_factor(frequency_ghz)) * flux
    if kind == "window":
        if window_l is None:
            raise ValueError("kind 'window' needs the map's window_l")
        import healpy as hp

        lmax = window_l.size - 1
        alm = hp.almxfl(point_source_alm(theta, phi, amplitude, lmax, nthreads), window_l)
        return synthesis(alm, nside, lmax, nthreads), flux, theta
    if kind not in SAMPLINGS or fwhm_arcmin is None:
        raise ValueError(f"kind {kind!r}: 'window' (with window_l) or one of {SAMPLINGS} (with fwhm_arcmin)")
    return source_map(theta, phi, amplitude, nside, fwhm_arcmin, kind, sub_level=sub_level, nthreads=nthreads), flux, theta


def simulate_null(
    entry: MapEntry,
    analysis: MapAnalysis,
    cl_observed: np.ndarray,
    rms: np.ndarray,
    seed: int,
    realisations,
    *,
    counts=None,
    frequency_ghz: float | None = None,
    log=None,
) -> pa.Table:
    """The null rows of ``realisations`` (module docstring): Gaussian full skies, and their training skies.

    Realisation r draws from ``stream(seed, map_null, channel, cmb | noise | sources, map name,
    r)`` (:func:`psng.seeds.stream`): the CMB a_lm of ``cl_observed`` at the pixel centres plus
    white noise of ``rms`` (:func:`psng.sphere.healpix.null_sky`), case ``gaussian``; with
    ``counts``, that sky plus the sources of :func:`source_sky` (``kind="window"``) below the
    entry's flux limit, case :func:`psng.labels.case_label` of it.  Both are processed by
    ``analysis``, as the map.

    Parameters
    ----------
    entry : MapEntry
        The map (name, channel, flux limit).
    analysis : MapAnalysis
        The map's processing.
    cl_observed : numpy.ndarray
        C_l W_l^2 to the analysis' lmax (:func:`observed_cl`).
    rms : numpy.ndarray
        Noise rms per pixel (Delta T / T, RING), :func:`null_rms`.
    seed : int
        The workflow's seed.
    realisations : iterable of int
        The skies drawn.
    counts : psng.sky.counts.SourceCounts, optional
        The channel's counts model (None: no training skies).
    frequency_ghz : float, optional
        The channel's frequency, with ``counts``.
    log : callable, optional
        Called with a line per realisation.

    Returns
    -------
    pyarrow.Table
        The rows (:data:`psng.sphere.maps.MAP_SCHEMA`, ``sim_set`` :data:`psng.sphere.maps.NULL_SET`), realisation after realisation.
    """
    from psng.seeds import stream
    from psng.sphere.healpix import null_sky

    tables = []
    common = dict(map_name=entry.name, channel=entry.channel, sim_set=NULL_SET)
    for r in realisations:
        t0 = time.perf_counter()
        key = dict(seed=seed, purpose=NULL_SET, channel=entry.channel, zone=entry.name, patch=int(r))
        sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), cl_observed, analysis.nside, rms)
        tables.append(statistics_rows(analysis.statistics(sky), analysis, case=CASE_GAUSSIAN, sky=int(r), **common))
        line = f"realisation {r}: gaussian"
        if counts is not None:
            sources, flux, _ = source_sky(
                stream(component="sources", **key),
                counts,
                entry.flux_limit_jy,
                frequency_ghz,
                analysis.nside,
                window_l=analysis.columns[0].kernel.window_l,
                nthreads=analysis.nthreads,
            )
            sky += sources
            rows = statistics_rows(
                analysis.statistics(sky),
                analysis,
                case=case_label(entry.flux_limit_jy),
                sky=int(r),
                flux_limit_jy=entry.flux_limit_jy,
                n_sources=int(flux.size),
                **common,
            )
            tables.append(rows)
            line += f" and + {flux.size} sources below {entry.flux_limit_jy} Jy"
        if log is not None:
            log(f"{line} in {time.perf_counter() - t0:.1f} s")
    return pa.concat_tables(tables)


def read_null(files, entry: MapEntry, columns=None) -> pd.DataFrame:
    """The null rows of a map from its job files, each checked to hold its chunk's realisations.

    A file that does not hold the realisations of a chunk (or holds a realisation twice) is
    refused: the error names the file.

    Parameters
    ----------
    files : iterable of str or pathlib.Path
        The map's null job files (Parquet, :data:`psng.sphere.maps.MAP_SCHEMA`).
    entry : MapEntry
        The map (its name and :attr:`psng.sphere.maps.MapEntry.null_chunks`).
    columns : sequence of str, optional
        The columns read (with ``sky`` and ``map``; default all).

    Returns
    -------
    pandas.DataFrame
        The rows of every file, in the order of ``files``.

    Raises
    ------
    ValueError
        If a file is unreadable, is not a null chunk of the map, repeats a realisation, or a
        realisation is missing.
    """
    import pyarrow.parquet as pq

    frames, seen = [], {}
    null_chunks = entry.null_chunks
    for path in files:
        path = str(path)
        try:
            table = pq.read_table(path, columns=columns if columns is None else sorted(set(columns) | {"sky", "map"}))
        except (pa.ArrowException, OSError) as err:
            raise ValueError(f"{path}: not a readable Parquet file ({err}): delete it and rerun") from None
        held = sorted(set(table.column("sky").to_pylist()))
        names = set(table.column("map").to_pylist())
        if names != {entry.name} or not any(held == list(c) for c in null_chunks):
            raise ValueError(
                f"{path}: holds realisations {held} of map(s) {sorted(names)}, not a null chunk of map {entry.name!r} "
                f"({[list(c) for c in null_chunks]}): delete it and rerun"
            )
        for r in held:
            if r in seen:
                raise ValueError(f"{path}: realisation {r} is also in {seen[r]}: delete the file that does not belong and rerun")
            seen[r] = path
        frames.append(table.to_pandas())
    missing = sorted(set(range(entry.null_realisations)) - set(seen))
    if missing:
        raise ValueError(f"map {entry.name!r}: null realisations {missing} missing from the files read")
    return pd.concat(frames, ignore_index=True)


def null_rms(
    entry: MapEntry, noise_rms: dict, nside: int, pixel_arcmin: float, rms_file=None, hits_file=None, low_zone_fraction=None
) -> np.ndarray:
    """The noise rms per HEALPix pixel of a map's null, logged.

    The map's rms map where the entry gives one (unobserved pixels 0), else the channel's two
    noise zones (:func:`psng.sphere.healpix.zone_rms_map` of the coarse hit map ``hits_file``).

    Parameters
    ----------
    entry : MapEntry
        The map.
    noise_rms : dict
        The channel's rms per zone per ``pixel_arcmin`` pixel (Delta T / T), ``instrument.<channel>.noise_rms``.
    nside : int
        The map's nside.
    pixel_arcmin : float
        The pixel ``noise_rms`` is given for (arcmin).
    rms_file : str or pathlib.Path, optional
        The entry's rms map (in ``entry.units``).
    hits_file : str or pathlib.Path, optional
        The coarse hit map (rule hit_map), where the entry gives no rms map.
    low_zone_fraction : float, optional
        ``noise.scanning.low_zone_fraction``, with ``hits_file``.

    Returns
    -------
    numpy.ndarray
        rms per pixel (Delta T / T, RING).
    """
    from psng.sphere.fitsio import read_map
    from psng.sphere.healpix import zone_rms_map

    if entry.rms:
        rms = np.nan_to_num(read_map(rms_file, entry.units), nan=0.0)
        print(f"noise: the rms map {entry.rms}")
    else:
        rms = zone_rms_map(np.load(hits_file), low_zone_fraction, noise_rms, nside, pixel_arcmin)
        print(f"noise: the {entry.channel} zones, rms per HEALPix pixel {np.unique(rms)}")
    return rms
