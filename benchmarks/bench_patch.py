"""Cost of the Monte Carlo per patch and case, against the FFT floor, and the wall time of the
test workflow.

    python benchmarks/bench_patch.py [--patches 60] [--jobs 2] [--no-workflow] [--dtype float64] [--kernel numpy]

Prints, for each channel and set of the paper-scale configuration (one flux limit), the
milliseconds per patch and case spent generating the sky, filtering and measuring
statistics, for a job that draws its whole sky and, in the sets whose flux limits share their
CMB, noise and foregrounds (config share_background), for a flux limit's job that reads them
from the set's background job plus its share of that job, the number of maps filtered per patch (Fourier filters, and Daubechies DWTs of
the total map), and the FFT floor of that work: the real 2-D transforms the job does per
patch (psng.simulation.products.fft_count), each timed here with ducc0 on the patch's size and in the
simulation's precision, and the ratio of the job's cost to it; that floor plus the Daubechies
DWTs of the case (PyWavelets' wavedec2 alone, timed likewise), and the ratio to it; then the projected core time
of the paper-scale grid, and the fixed cost of a simulation job (a fresh interpreter's start, the job's imports and
exit) times the grid's simulation jobs; then it runs `snakemake --cores 2 --configfile config/test.yaml` in
a scratch copy of the workflow and prints its wall time.  Each process is single-threaded (the
BLAS too, as Snakemake runs a one-thread job); ``--jobs 2`` times two processes side by side,
as ``snakemake --cores 2`` runs two jobs, and prints their mean: the maps do not fit in a core's
cache, so two jobs that share the memory bus cost more per patch than one alone.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one thread, as in a workflow job
    os.environ.setdefault(_var, "1")


def transform_ms(npix: int, dtype, repeat: int = 7, number: int = 50) -> dict:
    """Milliseconds per real 2-D FFT of an npix x npix map with ducc0 (one thread, the best
    of ``repeat`` loops of ``number``), forward (r2c) and inverse (c2r), as psng.flatsky does them."""
    import ducc0
    import numpy as np

    x = np.random.default_rng(0).standard_normal((npix, npix)).astype(dtype)
    k = ducc0.fft.r2c(x, axes=(-2, -1), forward=True)
    out_k, out_x = np.empty_like(k), np.empty_like(x)
    best = {}
    for name, call in (
        ("forward", lambda: ducc0.fft.r2c(x, axes=(-2, -1), forward=True, out=out_k)),
        ("inverse", lambda: ducc0.fft.c2r(k, axes=(-2, -1), lastsize=npix, forward=False, inorm=2, out=out_x)),
    ):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            for _ in range(number):
                call()
            times.append((time.perf_counter() - t0) / number)
        best[name] = 1e3 * min(times)
    return best


def dwt_ms(npix: int, dtype, wavelets, repeat: int = 7, number: int = 50) -> dict:
    """Milliseconds per periodic 2-D DWT of an npix x npix map with PyWavelets (``wavedec2`` to
    the levels psng.simulation.products.dwt_levels takes, one thread, the best of ``repeat`` loops of
    ``number``), per wavelet: the Daubechies rows' transforms, as the FFT floor is the Fourier rows'."""
    import numpy as np
    import pywt

    from psng.simulation.products import dwt_levels

    x = np.random.default_rng(0).standard_normal((npix, npix)).astype(dtype)
    best = {}
    for wavelet in wavelets:
        level = dwt_levels(npix, wavelet)
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            for _ in range(number):
                pywt.wavedec2(x, wavelet, mode="periodization", level=level)
            times.append((time.perf_counter() - t0) / number)
        best[wavelet] = 1e3 * min(times)
    return best


def per_patch_costs(n_patches: int, dtype: str | None = None, kernel: str | None = None) -> dict:
    from dataclasses import replace

    import numpy as np

    import psng.filters.statistics
    import psng.simulation.simulate

    if dtype:  # the same simulation in another precision, for comparison
        psng.simulation.simulate.MAP_DTYPE = getattr(np, dtype)
    if kernel == "numpy":  # the moments by the numpy kernel, for comparison
        psng.filters.statistics._compiled = None
    elif kernel == "compiled" and psng.filters.statistics._compiled is None:
        raise SystemExit("--kernel compiled: psng.filters._moments was not built (no C compiler at install)")
    from psng.config.models import foreground_model_of, sky_inputs_of
    from psng.config.plan import cases_of, foregrounds_in, patch_counts, shares_background
    from psng.config.schema import load, validate
    from psng.flatsky import FlatPatch
    from psng.labels import CASE_GAUSSIAN, SIM_SETS, case_label
    from psng.simulation.background import BackgroundFiles
    from psng.simulation.inputs import SimJob
    from psng.simulation.products import fft_count, products_for
    from psng.simulation.simulate import simulate_background, simulate_chunk
    from psng.sky.foregrounds import ForegroundPool, region_maps
    from psng.sky.spectra import camb_lensed_tt

    config = validate(load(REPO / "config" / "config.yaml"))
    patch = FlatPatch.from_config(config["patch"])
    cl = camb_lensed_tt(config["cosmology"], math.ceil(patch.ell_max) + 10)
    components, regions = foreground_model_of(config["foregrounds"])
    daubechies = config["daubechies"]
    n_patch_of = {s: sum(patch_counts(config, s).values()) for s in SIM_SETS}
    results = {}
    scratch = tempfile.TemporaryDirectory()
    for name in config["channels"]:
        channel, sky = sky_inputs_of(config, name, cl, root=REPO)
        maps = region_maps(components, regions, channel.frequency_ghz, patch, 0, realisations=1, box_factor=1)
        pool = ForegroundPool(maps, np.array([r.weight for r in regions]))
        for sim_set in SIM_SETS:
            flux = None if sim_set == "gaussian" else 0.5
            fg = pool if foregrounds_in(config, sim_set) else None
            job_sky = replace(sky, foregrounds=fg)
            case = CASE_GAUSSIAN if flux is None else case_label(flux)
            cases = cases_of(config, sim_set)
            n_shared = sum(shares_background(config, sim_set, c) for c in cases)
            products = products_for(sim_set, flux is not None, sky.scales, fg is not None, daubechies, patch.npix)
            ffts = fft_count(products)
            warm_up = SimJob(sim_set, case, "high", range(2))
            simulate_chunk(warm_up, channel, patch, job_sky, 0, daubechies=daubechies)
            fft_ms = transform_ms(patch.npix, psng.simulation.simulate.MAP_DTYPE)  # the floor, just before (a noisy machine drifts)
            floor = ffts["forward"] * fft_ms["forward"] + ffts["inverse"] * fft_ms["inverse"]
            floor_case = ffts["forward_per_case"] * fft_ms["forward"] + ffts["inverse_per_case"] * fft_ms["inverse"]
            dwt_floor = sum(
                dwt_ms(patch.npix, psng.simulation.simulate.MAP_DTYPE, sorted({p.filter for p in products if p.is_dwt})).values()
            )
            common = dict(
                n_filtered=sum(p.in_fourier for p in products), n_dwt=len({p.filter for p in products if p.is_dwt}), n_rows=len(products)
            )
            job = SimJob(sim_set, case, "high", range(n_patches))
            # a job that draws its whole sky (the gaussian set, nosources, share_background false)
            timings: dict = {}
            t0 = time.perf_counter()
            simulate_chunk(job, channel, patch, job_sky, 0, daubechies=daubechies, timings=timings)
            total = time.perf_counter() - t0
            drawn_cases = (len(cases) - n_shared) * n_patch_of[sim_set]
            results[(name, sim_set, "drawn")] = dict(
                common,
                total_ms=1e3 * total / n_patches,
                patch_cases=drawn_cases,
                n_fft=ffts["forward"] + ffts["inverse"],
                floor_ms=floor,
                dwt_floor_ms=dwt_floor,
                **{k + "_ms": 1e3 * v / n_patches for k, v in timings.items()},
            )
            if not n_shared:
                continue
            # a flux limit's job that reads the set's background, and that background's share
            files = [Path(scratch.name) / f"{name}_{sim_set}.{ext}" for ext in ("spectra.npy", "rows.npz")]
            bg_timings: dict = {}
            t0 = time.perf_counter()
            simulate_background(SimJob(sim_set, None, "high", range(n_patches)), channel, patch, job_sky, 0, *files, timings=bg_timings)
            bg = time.perf_counter() - t0
            timings = {}
            t0 = time.perf_counter()
            simulate_chunk(job, channel, patch, job_sky, 0, daubechies=daubechies, timings=timings, background=BackgroundFiles(*files))
            case_s = time.perf_counter() - t0
            stages = {k: timings.get(k, 0.0) + bg_timings.get(k, 0.0) / n_shared for k in set(timings) | set(bg_timings)}
            results[(name, sim_set, "shared")] = dict(
                common,
                total_ms=1e3 * (case_s + bg / n_shared) / n_patches,
                background_ms=1e3 * bg / n_patches,
                patch_cases=n_shared * n_patch_of[sim_set],
                n_fft=ffts["forward_per_case"] + ffts["inverse_per_case"],
                floor_ms=floor_case + (floor - floor_case) / n_shared,
                dwt_floor_ms=dwt_floor,  # the DWTs are of the total: every case does its own
                **{k + "_ms": 1e3 * v / n_patches for k, v in stages.items()},
            )
    scratch.cleanup()
    return results


#: What a simulation job imports before its first patch: Snakemake's script preamble unpickles the
#: job's ``snakemake`` object (snakemake.script), then workflow/scripts/simulate_chunk.py's imports.
JOB_IMPORTS = "import pickle, snakemake.script, psng.io, psng.simulation.simulate, pywt"


def job_start_s(repeat: int = 5) -> float:
    """Seconds a fresh single-threaded interpreter takes to start, import :data:`JOB_IMPORTS` and
    exit (the best of ``repeat``): the fixed cost of every simulation job, which the per-patch
    figures leave out."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", JOB_IMPORTS], check=True, cwd=REPO)
        best = min(best, time.perf_counter() - t0)
    return best


def simulation_jobs() -> int:
    """The paper-scale configuration's simulate_chunk jobs (its patch plan) and simulate_background
    jobs (one per set, channel, zone and chunk whose flux limits share their background)."""
    from psng.config.plan import patch_plan, shares_background
    from psng.config.schema import load, validate

    config = validate(load(REPO / "config" / "config.yaml"))
    plan = patch_plan(config).values()
    backgrounds = {
        (j["sim_set"], j["channel"], j["zone"], tuple(j["patches"])) for j in plan if shares_background(config, j["sim_set"], j["case"])
    }
    return len(plan) + len(backgrounds)


def workflow_wall_time() -> float:
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for name in ("Snakefile", "workflow", "config", "data", "profiles", "envs"):
            src = REPO / name
            (shutil.copytree if src.is_dir() else shutil.copy)(src, work / name)
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "snakemake", "--cores", "2", "--configfile", "config/test.yaml", "--quiet"], cwd=work, check=True
        )
        return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--patches", type=int, default=60)
    parser.add_argument("--no-workflow", action="store_true")
    parser.add_argument("--dtype", choices=["float32", "float64"], help="the maps' precision (default: psng.simulation.simulate.MAP_DTYPE)")
    parser.add_argument("--jobs", type=int, default=1, help="processes timed side by side (their mean is printed)")
    parser.add_argument("--kernel", choices=["compiled", "numpy"], help="the moments' kernel (default: psng.filters.statistics.KERNEL)")
    args = parser.parse_args()
    import numpy as np

    import psng.simulation.simulate

    MAP_DTYPE = getattr(np, args.dtype) if args.dtype else psng.simulation.simulate.MAP_DTYPE
    if args.jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(args.jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
            runs = list(pool.map(per_patch_costs, [args.patches] * args.jobs, [args.dtype] * args.jobs, [args.kernel] * args.jobs))
        results = {
            key: {k: v if isinstance(v, int) else sum(r[key][k] for r in runs) / len(runs) for k, v in runs[0][key].items()}
            for key in runs[0]
        }
    else:
        results = per_patch_costs(args.patches, args.dtype, args.kernel)
    import psng.filters.statistics

    kernel = args.kernel or psng.filters.statistics.KERNEL
    print(f"{args.jobs} process(es) side by side, each single-threaded; their mean; moments kernel: {kernel}")
    print(f"ms per patch and case; FFT floor: the job's real 2-D FFTs per patch (ffts) with ducc0 in {MAP_DTYPE.__name__}, one thread.")
    print("sky 'drawn': the job draws the whole sky (gaussian set, nosources, share_background false); 'shared': a flux")
    print("limit's job reads the CMB, noise and foregrounds from the set's background job (its ffts), and is charged its")
    print("share of that job (background: ms per patch of it, over the set's flux limits; the floor likewise)")
    head = f"{'channel':8} {'set':9} {'sky':6} {'maps':>4} {'dwts':>4} {'rows':>4} {'generate':>9} {'filter':>8} {'stats':>8} {'total':>8}"
    print("floor+dwt: the FFT floor plus the case's Daubechies DWTs by PyWavelets alone (wavedec2, hot loop), and the ratio to it")
    print(head + f" {'ffts':>4} {'floor':>7} {'ratio':>6} {'floor+dwt':>9} {'ratio':>6} {'background':>10}")
    core_s = 0.0
    for (name, sim_set, sky), r in results.items():
        background = f"{r['background_ms']:10.2f}" if "background_ms" in r else f"{'':10}"
        stages = " ".join(f"{r.get(k + '_ms', 0.0):{w}.2f}" for k, w in (("generation", 9), ("filtering", 8), ("statistics", 8)))
        print(
            f"{name:8} {sim_set:9} {sky:6} {r['n_filtered']:4d} {r['n_dwt']:4d} {r['n_rows']:4d} {stages} {r['total_ms']:8.2f} "
            f"{r['n_fft']:4d} {r['floor_ms']:7.2f} {r['total_ms'] / r['floor_ms']:6.2f} "
            f"{r['floor_ms'] + r['dwt_floor_ms']:9.2f} {r['total_ms'] / (r['floor_ms'] + r['dwt_floor_ms']):6.2f} {background}"
        )
        core_s += r["total_ms"] * r["patch_cases"] / 1e3
    print(
        f"paper-scale grid: {core_s:.0f} s of one core for the simulations ({core_s / 2:.0f} s on 2 cores, before Snakemake's per-job cost)"
    )
    start, n_jobs = job_start_s(), simulation_jobs()
    print(
        f"a simulation job's fixed cost (a fresh interpreter: start, {JOB_IMPORTS!r}, exit; best of 5): {start:.2f} s; "
        f"x {n_jobs} jobs (simulate_chunk and simulate_background) = {start * n_jobs:.0f} s of one core more "
        "(the jobs' reading of their inputs and writing, and Snakemake's own cost, besides)"
    )
    if not args.no_workflow:
        print(f"snakemake --cores 2 on config/test.yaml: {workflow_wall_time():.1f} s wall")


if __name__ == "__main__":
    main()
