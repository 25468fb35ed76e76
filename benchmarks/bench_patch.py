"""Cost of the Monte Carlo per patch and case, against the FFT floor, and the wall time of the
test workflow.

    python benchmarks/bench_patch.py [--patches 60] [--jobs 2] [--no-workflow] [--dtype float64] [--kernel numpy]

Prints, for each channel and set of the paper-scale configuration (one flux limit), the
milliseconds per patch and case spent generating the sky, filtering and measuring
statistics, the number of maps filtered per patch (Fourier filters, and Daubechies DWTs of
the total map), and the FFT floor of that work: the real 2-D transforms the job does per
patch (psng.simulate.fft_count), each timed here with ducc0 on the patch's size and in the
simulation's precision, and the ratio of the job's cost to it; then the projected core time
of the paper-scale grid; then it runs `snakemake --cores 2 --configfile config/test.yaml` in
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


def per_patch_costs(n_patches: int, dtype: str | None = None, kernel: str | None = None) -> dict:
    from dataclasses import replace

    import numpy as np

    import psng.simulate
    import psng.statistics

    if dtype:  # the same simulation in another precision, for comparison
        psng.simulate.MAP_DTYPE = getattr(np, dtype)
    if kernel == "numpy":  # the moments by the numpy kernel, for comparison
        psng.statistics._compiled = None
    elif kernel == "compiled" and psng.statistics._compiled is None:
        raise SystemExit("--kernel compiled: psng._moments was not built (no C compiler at install)")
    from psng.config import cases_of, foreground_model_of, foregrounds_in, load, patch_counts, sky_inputs_of, validate
    from psng.flatsky import FlatPatch
    from psng.foregrounds import ForegroundPool, region_maps
    from psng.labels import CASE_GAUSSIAN, SIM_SETS, case_label
    from psng.simulate import SimJob, fft_count, products_for, simulate_chunk
    from psng.spectra import camb_lensed_tt

    config = validate(load(REPO / "config" / "config.yaml"))
    patch = FlatPatch.from_config(config["patch"])
    cl = camb_lensed_tt(config["cosmology"], math.ceil(patch.ell_max) + 10)
    components, regions = foreground_model_of(config)
    daubechies = config["daubechies"]
    results = {}
    for name in config["channels"]:
        channel, sky = sky_inputs_of(config, name, cl, root=REPO)
        maps = region_maps(components, regions, channel.frequency_ghz, patch, 0, realisations=1, box_factor=1)
        pool = ForegroundPool(maps, np.array([r.weight for r in regions]))
        scales = sky.scales
        for sim_set in SIM_SETS:
            flux = None if sim_set == "gaussian" else 0.5
            fg = pool if foregrounds_in(config, sim_set) else None
            job_sky = replace(sky, foregrounds=fg)
            case = CASE_GAUSSIAN if flux is None else case_label(flux)
            timings: dict = {}
            warm_up = SimJob(sim_set, case, "high", range(2))
            simulate_chunk(warm_up, channel, patch, job_sky, 0, daubechies=daubechies)
            fft_ms = transform_ms(patch.npix, psng.simulate.MAP_DTYPE)  # the floor, just before (a noisy machine drifts)
            t0 = time.perf_counter()
            simulate_chunk(
                SimJob(sim_set, case, "high", range(n_patches)), channel, patch, job_sky, 0, daubechies=daubechies, timings=timings
            )
            total = time.perf_counter() - t0
            products = products_for(sim_set, flux is not None, scales, fg is not None, daubechies, patch.npix)
            n_filtered = sum(p.in_fourier for p in products)
            n_dwt = len({p.filter for p in products if p.is_dwt})
            n_cases = len(cases_of(config, sim_set)) * sum(patch_counts(config, sim_set).values())
            ffts = fft_count(products)
            floor = ffts["forward"] * fft_ms["forward"] + ffts["inverse"] * fft_ms["inverse"]
            floor_case = ffts["forward_per_case"] * fft_ms["forward"] + ffts["inverse_per_case"] * fft_ms["inverse"]
            results[(name, sim_set)] = dict(
                total_ms=1e3 * total / n_patches,
                n_filtered=n_filtered,
                n_dwt=n_dwt,
                n_rows=len(products),
                patch_cases=n_cases,
                n_fft=ffts["forward"] + ffts["inverse"],
                floor_ms=floor,
                floor_case_ms=floor_case,
                **{k + "_ms": 1e3 * v / n_patches for k, v in timings.items()},
            )
    return results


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
    parser.add_argument("--dtype", choices=["float32", "float64"], help="the maps' precision (default: psng.simulate.MAP_DTYPE)")
    parser.add_argument("--jobs", type=int, default=1, help="processes timed side by side (their mean is printed)")
    parser.add_argument("--kernel", choices=["compiled", "numpy"], help="the moments' kernel (default: psng.statistics.KERNEL)")
    args = parser.parse_args()
    import numpy as np

    import psng.simulate

    MAP_DTYPE = getattr(np, args.dtype) if args.dtype else psng.simulate.MAP_DTYPE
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
    import psng.statistics

    kernel = args.kernel or psng.statistics.KERNEL
    print(f"{args.jobs} process(es) side by side, each single-threaded; their mean; moments kernel: {kernel}")
    print(f"ms per patch and case; FFT floor: the job's real 2-D FFTs per patch (ffts) with ducc0 in {MAP_DTYPE.__name__}, one thread;")
    print("floor/case: only those that depend on the case (sources and total), the rest being the same in every case of a set")
    head = f"{'channel':8} {'set':9} {'maps':>4} {'dwts':>4} {'rows':>4} {'generate':>9} {'filter':>8} {'stats':>8} {'total':>8}"
    print(head + f" {'ffts':>4} {'floor':>7} {'ratio':>6} {'floor/case':>10}")
    core_s = 0.0
    for (name, sim_set), r in results.items():
        print(
            f"{name:8} {sim_set:9} {r['n_filtered']:4d} {r['n_dwt']:4d} {r['n_rows']:4d} {r['generation_ms']:9.2f} "
            f"{r['filtering_ms']:8.2f} {r['statistics_ms']:8.2f} {r['total_ms']:8.2f} {r['n_fft']:4d} {r['floor_ms']:7.2f} "
            f"{r['total_ms'] / r['floor_ms']:6.2f} {r['floor_case_ms']:10.2f}"
        )
        core_s += r["total_ms"] * r["patch_cases"] / 1e3
    print(
        f"paper-scale grid: {core_s:.0f} s of one core for the simulations ({core_s / 2:.0f} s on 2 cores, before Snakemake's per-job cost)"
    )
    if not args.no_workflow:
        print(f"snakemake --cores 2 on config/test.yaml: {workflow_wall_time():.1f} s wall")


if __name__ == "__main__":
    main()
