"""Known answers through the whole spherical map chain: maps made with the
project at nside 1024 or 2048 from an exact power law, analysed by psng.sphere.maps (not Snakemake).

    OMP_NUM_THREADS=1 python benchmarks/sphere_map_known_answer.py [--nside 1024 2048] [--skies 10]
        [--sub-level 1] [--iterations 3] [--offsets -1 0 1] [--seed 25] [--threads 1] [--cache DIR]

With ``--cache DIR`` each sky's statistics rows are written to DIR as it finishes (one Parquet
file and one JSON file per sky, named by every argument that changes them) and read back on a
rerun, so a run at nside 2048 (long: each sky is several full-sky syntheses) can be stopped and resumed;
with ``--reverse`` a second process on the same cache makes the skies from the last one down, and
the two share the work.  The cache does not know the code: empty it after changing psng.

For each sky k = 0 ... skies - 1 (streams of psng.seeds, purpose ``known_answer``):

- a Gaussian sky G_k as the null draws one (psng.sphere.healpix.null_sky: the CMB a_lm of
  C_l b_l^2 w_l^2 at the pixel centres, CAMB's lensed C_l of config/config.yaml; white noise of
  the 70 GHz high-zone rms per HEALPix pixel, 3.51e-5 x 3' / pixel side);
- per power law dn/dS = A S^-alpha (A = 20 Jy^1.3 sr^-1, alpha = 2.3 from 1 mJy, and A = 30,
  alpha = 2.5 from 10 mJy; to S_lim = 1 Jy): Poisson sources at uniform random directions,
  exact positions, each pixel the mean over its area of the beam-convolved sky
  (psng.sphere.sources, ``pixel_averaged``, Richardson of the 4^k and 4^(k-1) sub-pixel means,
  k = ``--sub-level``), added to G_k: the map.

Every sky is processed as a user's map is (psng.sphere.maps.MapAnalysis: the kept sky
|b| >= 30 deg, the masked pixels filled with the kept mean, analysis with ``--iterations``
Jacobi steps, MHW1-3 at the sphere's optimal scales R_opt + ``--offsets``, statistics per
nside-4 region and over the kept sky).  The null of map k is the Gaussian skies other than G_k
(leave one out: skies - 1 null skies for each map), its fit psng.sphere.maps.CumulantFit with
the design of the map's own window b_l w_l.  Printed:

1. per law, K3, K4 (the paper's pixel K_ps, A_p = (3')^2), alpha and A: the mean over skies,
   the truth (eqs 30-31 of the power law; alpha and A its own), the error of the mean (rms over
   skies / sqrt(skies)) and the bias in those errors (the check: within 2), and the mean GLS
   error of one sky;
2. the design check: each map's K3, K4 less its own Gaussian sky's (the same fit) against its
   realised truth (the CMB, the noise and the sources' Poisson noise cancel: it tests the eq. 14
   design and the filtering to a few per mil);
3. the same checks with a design factor 20 % high (K3, K4 must fail, the design check too; A,
   1/1.2 low, fails where its error allows) and with the flux limit taken as 2 Jy for 1 Jy
   (alpha and A must fail);
4. the combined statistic (Table 1's discriminant, trained on half the null's regions against
   the first law's other maps, its threshold from the other half): the share of the Gaussian
   skies G_k (each against the others) that it does not detect (>= 90 % required), and the
   share of the first law's maps it detects;
5. the seconds spent making maps and processing them.
"""

from __future__ import annotations

import argparse
import os
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one thread unless --threads
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

#: The power laws: A (Jy^(alpha-1) sr^-1), alpha, and the faintest source S_min (Jy; up to
#: S_LIM_JY).  Below S_min the sources would add 1e-5 (1e-3) of K3 and less of K4: the truth of
#: K3, K4 is the counts' moment from S_min, that of alpha and A the law's own.
LAWS = {"A20_alpha2.3": (20.0, 2.3, 1e-3), "A30_alpha2.5": (30.0, 2.5, 1e-2)}
S_LIM_JY = 1.0
CHANNEL, B_MIN_DEG, REGION_NSIDE = "70GHz", 30.0, 4
QUANTITIES = ("k3", "k4", "alpha", "a")
#: The stream's purpose and the map name in its key.
PURPOSE, NAME = "known_answer", "known_answer"


def within(mean: float, truth: float, error: float, n_errors: float) -> bool:
    """|mean - truth| <= n_errors x error; False where any of them is NaN (never ``not |x| > tol``)."""
    return bool(np.isfinite(mean) and np.isfinite(truth) and np.isfinite(error) and abs(mean - truth) <= n_errors * error)


def run(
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
    nside : int
        The maps' resolution.
    skies : int
        Gaussian skies, and maps per law (>= 3: each map's null is the other skies).
    cl : numpy.ndarray, optional
        Lensed TT C_l to at least 3 nside - 1 (default: CAMB of config/config.yaml's cosmology).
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
    from psng.config.schema import DEFAULT_CONFIG, load, validate
    from psng.labels import CASE_GAUSSIAN, COMBINED, case_label
    from psng.seeds import stream
    from psng.sky.counts import power_law
    from psng.sky.spectra import camb_lensed_tt
    from psng.sphere.filters import channel_optimal_scales, map_window, white_noise_power
    from psng.sphere.healpix import null_sky, pixel_side_arcmin
    from psng.sphere.maps import (
        MAP_SET,
        NULL_SET,
        CumulantFit,
        MapAnalysis,
        gaussianity,
        map_regions,
        observed_cl,
        source_sky,
        statistics_rows,
    )
    from psng.sphere.montecarlo import filter_columns
    from psng.sphere.windows import pixel_window
    from psng.theory import source_pixel_cumulant
    from psng.units import arcmin_to_rad, flux_to_temperature_factor

    if skies < 3:
        raise ValueError(f"{skies} skies: each map's null is the other skies, and needs two or more")
    config = validate(load(DEFAULT_CONFIG))
    block = config["instrument"][CHANNEL]
    fwhm, freq = block["fwhm_arcmin"], block["frequency_ghz"]
    pixel_arcmin = config["patch"]["pixel_arcmin"]
    lmax = 3 * nside - 1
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--nside", type=int, nargs="+", default=[1024])
    parser.add_argument("--skies", type=int, default=10)
    parser.add_argument("--sub-level", type=int, default=1)
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--offsets", type=float, nargs="+", default=[-1.0, 0.0, 1.0])
    parser.add_argument("--seed", type=int, default=25)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--cache", default=None, help="a folder for each sky's rows: a stopped run resumes (module docstring)")
    parser.add_argument("--reverse", action="store_true", help="make the skies last first (a second process on the same --cache)")
    args = parser.parse_args(argv)
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    for nside in args.nside:
        t0 = time.perf_counter()
        result = run(
            nside,
            args.skies,
            sub_level=args.sub_level,
            iterations=args.iterations,
            offsets=args.offsets,
            seed=args.seed,
            nthreads=args.threads,
            log=lambda line: print(line, flush=True),
            cache=args.cache,
            reverse=args.reverse,
        )
        table = summary(result)
        print(
            f"\n== nside {nside}: {args.skies} skies per law, sub_level {args.sub_level}, {args.iterations} iterations, "
            f"offsets {args.offsets}"
        )
        print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        right = table[table["input"] == "right"]
        print(f"the check (each of K3, K4, alpha, A within 2 errors of the mean): {'passes' if right['within'].all() else 'FAILS'}")
        design = right[right["quantity"].isin(["k3", "k4"])]
        verdict = "passes" if design["design_within"].all() else "FAILS"
        print(f"the design check (K3, K4 less the own Gaussian sky, against the realised truth): {verdict}")
        for name, must in (("design_20pc", ("k3", "k4")), ("flux_limit_2jy", ("alpha", "a"))):
            cell = table[(table["input"] == name) & table["quantity"].isin(must)]
            print(f"wrong input {name}: {', '.join(must)} {'all fail' if not cell['within'].any() else 'NOT ALL FAIL'} the check")
        cell = table[(table["input"] == "design_20pc") & table["quantity"].isin(["k3", "k4"])]
        print(f"wrong input design_20pc: the design check {'fails' if not cell['design_within'].any() else 'DOES NOT FAIL'}")
        comb = result["combined"]
        first = next(iter(LAWS))
        print(
            f"combined statistic: Gaussian skies not detected {np.mean(~comb['gaussian_detected']):.0%} (>= 90 % required); "
            f"{first} maps detected {np.mean(comb[f'{first}_detected']):.0%}"
        )
        s = result["seconds"]
        print(f"seconds: making maps {s['make']:.0f}, processing {s['process']:.0f}, total {time.perf_counter() - t0:.0f} (one thread)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
