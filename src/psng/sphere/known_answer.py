"""Known answers through the whole spherical map chain: maps from exact power laws, analysed as a user's map.

:func:`run` makes Gaussian skies and, per power law of :data:`LAWS`, maps of those skies plus
pixel-averaged Poisson sources, and fits each with :class:`psng.sphere.tables.CumulantFit` against
the other Gaussian skies as its null; :func:`summary` judges the means over maps against eqs
30-34 with :func:`psng.analysis.verify.within`.  benchmarks/sphere_map_known_answer.py runs it
from the command line; docs/models.md derives the checks.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pandas as pd

from psng.analysis.verify import within

__all__ = ["LAWS", "S_LIM_JY", "QUANTITIES", "run", "summary"]

#: The power laws: A (Jy^(alpha-1) sr^-1), alpha, and the faintest source S_min (Jy; up to
#: S_LIM_JY).  Below S_min the sources would add 1e-5 (1e-3) of K3 and less of K4: the truth of
#: K3, K4 is the counts' moment from S_min, that of alpha and A the law's own.
LAWS = {"A20_alpha2.3": (20.0, 2.3, 1e-3), "A30_alpha2.5": (30.0, 2.5, 1e-2)}
S_LIM_JY = 1.0
CHANNEL, B_MIN_DEG, REGION_NSIDE = "70GHz", 30.0, 4
QUANTITIES = ("k3", "k4", "alpha", "a")
#: The stream's purpose and the map name in its key.
PURPOSE, NAME = "known_answer", "known_answer"


def run(
    config: dict,
    nside: int,
    skies: int,
    *,
    cl=None,
    sub_level: int = 1,
    iterations: int = 3,
    offsets=(-1.0, 0.0, 1.0),
    seed: int = 25,
    nthreads: int = 1,
    log=print,
    cache: str | None = None,
    reverse: bool = False,
) -> dict:
    """Make and analyse the known-answer maps (module docstring).

    Parameters
    ----------
    config : dict
        The validated configuration (:func:`psng.config.schema.validate`): the 70 GHz
        channel's beam, frequency and high-zone noise, the patch's pixel, the cosmology.
    nside : int
        The maps' resolution.
    skies : int
        Gaussian skies, and maps per law (>= 3: each map's null is the other skies).
    cl : numpy.ndarray, optional
        Lensed TT C_l to at least 3 nside - 1 (default: CAMB of the config's cosmology).
    sub_level : int
        Sub-pixel level of the pixel averages.
    iterations : int
        Jacobi iterations of the analysis.
    offsets : sequence of float
        The fit's R - R_opt (arcmin), 0 among them.
    seed : int
        The master seed.
    nthreads : int
        Threads of ducc0.
    log : callable
        Progress lines.
    cache : str, optional
        A folder for each sky's rows (module docstring); None: nothing is kept.
    reverse : bool
        Make the skies last first (a second process on the same ``cache`` then shares the work:
        each reads the skies the other has finished); the results do not depend on the order.

    Returns
    -------
    dict
        ``per_sky`` (one row per law, sky and input: ``right``, ``design_20pc``, ``flux_limit_2jy``;
        the estimates, the realised truth), ``truth`` (law -> quantity -> value), ``combined``
        (per sky: Gaussian sky detected, first law's map detected), ``seconds`` (make, process),
        ``scales`` (R_opt), ``fit`` (a CumulantFit of sky 0's null, for its GLS errors).
    """
    from psng.labels import CASE_GAUSSIAN, COMBINED, case_label
    from psng.seeds import stream
    from psng.sky.counts import power_law
    from psng.sky.spectra import camb_lensed_tt
    from psng.sphere.filters import channel_optimal_scales, map_window, white_noise_power
    from psng.sphere.healpix import lmax_of, null_sky, pixel_side_arcmin
    from psng.sphere.maps import MAP_SET, NULL_SET, MapAnalysis, map_regions, statistics_rows
    from psng.sphere.montecarlo import filter_columns
    from psng.sphere.null import observed_cl, source_sky
    from psng.sphere.tables import CumulantFit, gaussianity
    from psng.sphere.windows import pixel_window
    from psng.theory import source_pixel_cumulant
    from psng.units import arcmin_to_rad, flux_to_temperature_factor

    if skies < 3:
        raise ValueError(f"{skies} skies: each map's null is the other skies, and needs two or more")
    block = config["instrument"][CHANNEL]
    fwhm, freq = block["fwhm_arcmin"], block["frequency_ghz"]
    pixel_arcmin = config["patch"]["pixel_arcmin"]
    lmax = lmax_of(nside)
    clock = {"make": 0.0, "process": 0.0}
    t0 = time.perf_counter()
    if cl is None:
        cl = camb_lensed_tt(config["cosmology"], lmax)
    window = map_window(fwhm, lmax, pixel_window(nside))
    rms = block["noise_rms"]["high"] * pixel_arcmin / pixel_side_arcmin(nside)
    scales = channel_optimal_scales(cl, fwhm, white_noise_power(rms, 4 * np.pi / (12 * nside**2)), lmax, pixel_window(nside))
    r_opt = {k: v["scale_arcmin"] for k, v in scales.items()}
    regions = map_regions(nside, B_MIN_DEG, REGION_NSIDE)
    analysis = MapAnalysis(regions, filter_columns(r_opt, offsets, window), iterations, nthreads)
    kernels = {(c.filter, c.scale_arcmin): c.kernel for c in analysis.columns}
    log(
        f"nside {nside}: R_opt {', '.join(f'{k} {v:.3f}' for k, v in r_opt.items())} arcmin; {len(analysis.columns)} columns; "
        f"{regions.n_regions} regions; setup {time.perf_counter() - t0:.1f} s"
    )
    g = float(flux_to_temperature_factor(freq))
    area = float(arcmin_to_rad(pixel_arcmin)) ** 2
    counts = {law: power_law(a, alpha, s_min, S_LIM_JY) for law, (a, alpha, s_min) in LAWS.items()}
    truth = {}
    for law, (a, alpha, _) in LAWS.items():
        truth[law] = {f"k{m}": source_pixel_cumulant(m, counts[law], S_LIM_JY, g, area) for m in (3, 4)} | {"alpha": alpha, "a": a}
    kept_sr = regions.n_kept * 4 * np.pi / (12 * nside**2)
    cl_obs = observed_cl(cl, window)
    by_sky = {}  # sky -> (Gaussian rows, law -> map rows, law -> realised truth)
    common = dict(map_name=NAME, channel=CHANNEL)
    for k in sorted(range(skies), reverse=reverse):
        cached = _read_sky(cache, _sky_name(nside, sub_level, iterations, offsets, seed, k))
        if cached is not None:
            by_sky[k] = cached
            log(f"sky {k}: read from {cache}")
            continue
        sky_maps, sky_realised = {}, {}  # law -> this sky's map rows, realised truth
        t = time.perf_counter()
        key = dict(seed=seed, purpose=PURPOSE, channel=CHANNEL, zone=NAME, patch=k)
        sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), cl_obs, nside, rms)
        clock["make"] += time.perf_counter() - t
        t = time.perf_counter()
        sky_gauss = statistics_rows(analysis.statistics(sky), analysis, sim_set=NULL_SET, case=CASE_GAUSSIAN, sky=k, **common)
        clock["process"] += time.perf_counter() - t
        for law in LAWS:
            t = time.perf_counter()
            sources, flux, colatitude = source_sky(
                stream(component=f"sources {law}", **key),
                counts[law],
                S_LIM_JY,
                freq,
                nside,
                fwhm_arcmin=fwhm,
                kind="pixel_averaged",
                sub_level=sub_level,
                nthreads=nthreads,
            )
            kept = np.abs(np.cos(colatitude)) >= np.sin(np.radians(B_MIN_DEG))
            sky_realised[law] = {f"k{m}": area ** (1 - m) * g**m * np.sum(flux[kept] ** m) / kept_sr for m in (3, 4)}
            clock["make"] += time.perf_counter() - t
            t = time.perf_counter()
            stats = analysis.statistics(sky + sources)
            sky_maps[law] = statistics_rows(stats, analysis, sim_set=MAP_SET, case=law, sky=k, **common)
            clock["process"] += time.perf_counter() - t
        by_sky[k] = (sky_gauss, sky_maps, sky_realised)
        _write_sky(cache, _sky_name(nside, sub_level, iterations, offsets, seed, k), *by_sky[k])
        log(f"sky {k}: made {clock['make']:.0f} s, processed {clock['process']:.0f} s so far")
    order = range(skies)  # the skies in order, whatever order they were made in
    gauss = pd.concat([by_sky[k][0].to_pandas() for k in order], ignore_index=True)
    maps = {law: pd.concat([by_sky[k][1][law].to_pandas() for k in order], ignore_index=True) for law in LAWS}
    realised = {law: [by_sky[k][2][law] for k in order] for law in LAWS}
    first = next(iter(LAWS))
    rows, combined = [], []
    for k in range(skies):
        null = gauss[gauss["sky"] != k]
        fits = {"right": CumulantFit.from_null(null, kernels, freq, pixel_arcmin, S_LIM_JY)}
        fits["design_20pc"] = CumulantFit.from_null(
            null, kernels, freq, pixel_arcmin, S_LIM_JY, design={m: 1.2 * d for m, d in fits["right"].design.items()}
        )
        fits["flux_limit_2jy"] = CumulantFit.from_null(null, kernels, freq, pixel_arcmin, 2.0 * S_LIM_JY)
        for law in LAWS:
            on_map = maps[law][maps[law]["sky"] == k]
            for name, fit in fits.items():
                est = fit.estimate(on_map).iloc[0]
                own = fit.estimate(gauss[gauss["sky"] == k]).iloc[0]  # the map's own Gaussian sky, the same fit
                rows.append(
                    {
                        "law": law,
                        "sky": k,
                        "input": name,
                        **{q: float(est[q]) for q in QUANTITIES},
                        **{f"{q}_realised": realised[law][k][q] for q in ("k3", "k4")},
                        **{f"{q}_own_gaussian": float(own[q]) for q in ("k3", "k4")},
                        **{
                            f"{q}_gls_error": float(e) for q, e in zip(("k3", "k4"), np.sqrt(np.diag(fit.estimate_covariance)), strict=True)
                        },
                    }
                )
        training = maps[first][maps[first]["sky"] != k].assign(case=case_label(S_LIM_JY))
        null_and_training = pd.concat([null, training], ignore_index=True)
        detected = {}
        for what, on_map in (("gaussian", gauss[gauss["sky"] == k]), (first, maps[first][maps[first]["sky"] == k])):
            table = gaussianity(on_map, null_and_training, 0.05, S_LIM_JY)
            detected[what] = bool(table.loc[table["filter"] == COMBINED, "detected"].iloc[0])
        combined.append({"sky": k, "gaussian_detected": detected["gaussian"], f"{first}_detected": detected[first]})
    return {"per_sky": pd.DataFrame(rows), "truth": truth, "combined": pd.DataFrame(combined), "seconds": clock, "scales": r_opt}


def _sky_name(nside: int, sub_level: int, iterations: int, offsets, seed: int, sky: int) -> str:
    """The cache's file stem of one sky: every argument that changes its rows."""
    return f"nside{nside}_sub{sub_level}_it{iterations}_off{'_'.join(f'{o:g}' for o in offsets)}_seed{seed}_sky{sky:03d}"


def _write_sky(cache: str | None, name: str, gauss_rows, map_rows: dict, realised: dict) -> None:
    """Write one sky's rows (the Gaussian sky's, each law's map's) and its realised truth to ``cache``."""
    if cache is None:
        return
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    os.makedirs(cache, exist_ok=True)
    tables = [gauss_rows.append_column("law", pa.array([""] * gauss_rows.num_rows))]
    tables += [t.append_column("law", pa.array([law] * t.num_rows)) for law, t in map_rows.items()]
    path = os.path.join(cache, name)
    pq.write_table(pa.concat_tables(tables), path + ".parquet.tmp")
    with open(path + ".json.tmp", "w") as f:
        json.dump({law: {q: float(v) for q, v in r.items()} for law, r in realised.items()}, f)
    os.replace(path + ".json.tmp", path + ".json")
    os.replace(path + ".parquet.tmp", path + ".parquet")  # last: a sky is cached only once both are whole


def _read_sky(cache: str | None, name: str):
    """One sky's rows from ``cache`` as (Gaussian rows, law -> map rows, law -> realised), or None."""
    if cache is None:
        return None
    path = os.path.join(cache, name)
    if not (os.path.exists(path + ".parquet") and os.path.exists(path + ".json")):
        return None
    import json

    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    table = pq.read_table(path + ".parquet")
    with open(path + ".json") as f:
        realised = json.load(f)
    if set(realised) != set(LAWS):
        raise ValueError(f"{path}.json holds the laws {sorted(realised)}, this run has {sorted(LAWS)}: empty the cache {cache}")
    rows = {law: table.filter(pc.equal(table["law"], law)).drop_columns(["law"]) for law in ["", *LAWS]}
    return rows.pop(""), rows, realised


def summary(result: dict, n_errors: float = 2.0) -> pd.DataFrame:
    """The checks, per input, law and quantity.

    ``mean`` over skies, ``truth``, ``rms``, ``error_of_mean`` (rms / sqrt(skies)),
    ``bias_in_errors`` and ``within`` (|mean - truth| <= ``n_errors`` errors; NaN: not): the
    check of item 4.  For K3, K4 also the *design* check, free of the sky's noise: each map's
    estimate less its own Gaussian sky's (the same fit: the CMB and noise cancel but for their
    cross terms with the sources) against its realised truth (its sources' sum of S^m over the
    kept sky: the Poisson noise cancels), as ``design_bias`` (relative), ``design_error``
    (relative error of the mean) and ``design_within`` (within ``n_errors`` of them); and the
    mean GLS error of one sky.
    """
    out = []
    for (name, law), cell in result["per_sky"].groupby(["input", "law"], sort=False):
        n = len(cell)
        for q in QUANTITIES:
            x = cell[q].to_numpy(dtype=float)
            mean, rms = float(np.mean(x)), float(np.std(x, ddof=1))
            err = rms / np.sqrt(n)
            truth = result["truth"][law][q]
            row = {
                "input": name,
                "law": law,
                "quantity": q,
                "skies": n,
                "mean": mean,
                "truth": truth,
                "rms": rms,
                "error_of_mean": err,
                "bias_in_errors": (mean - truth) / err,
                "within": within(mean, truth, err, n_errors),
            }
            if q in ("k3", "k4"):
                real = cell[f"{q}_realised"].to_numpy()
                ratio = (x - cell[f"{q}_own_gaussian"].to_numpy()) / real
                bias, error = float(np.mean(ratio) - 1.0), float(np.std(ratio, ddof=1) / np.sqrt(n))
                row |= {
                    "design_bias": bias,
                    "design_error": error,
                    "design_within": within(bias, 0.0, error, n_errors),
                    "gls_error_one_sky": float(cell[f"{q}_gls_error"].mean()),
                }
            out.append(row)
    return pd.DataFrame(out)
