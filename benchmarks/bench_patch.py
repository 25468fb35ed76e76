"""Cost of the Monte Carlo per patch and case, and the wall time of the test workflow.

    python benchmarks/bench_patch.py [--patches 60] [--no-workflow]

Prints, for each set of the paper-scale configuration (70 GHz, one flux limit), the
milliseconds per patch and case spent generating the sky, filtering and measuring
statistics, the number of maps filtered per patch (Fourier filters, and Daubechies DWTs of
the total map), and the projected core time of the
paper-scale grid; then runs `snakemake --cores 2 --configfile config/test.yaml` in a
scratch copy of the workflow and prints its wall time.  Single process, one core.
"""

from __future__ import annotations

import argparse
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def per_patch_costs(n_patches: int) -> dict:
    from dataclasses import replace

    import numpy as np

    from psng.config import cases_of, foreground_model_of, foregrounds_in, load, patch_counts, sky_inputs_of, validate
    from psng.flatsky import FlatPatch
    from psng.foregrounds import ForegroundPool, region_maps
    from psng.labels import SIM_SETS
    from psng.simulate import SimJob, products_for, simulate_chunk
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
            case = "gaussian" if flux is None else "500mJy"
            timings: dict = {}
            warm_up = SimJob(sim_set, case, "high", range(2))
            simulate_chunk(warm_up, channel, patch, job_sky, 0, daubechies=daubechies)
            t0 = time.perf_counter()
            simulate_chunk(
                SimJob(sim_set, case, "high", range(n_patches)), channel, patch, job_sky, 0, daubechies=daubechies, timings=timings
            )
            total = time.perf_counter() - t0
            products = products_for(sim_set, flux is not None, scales, fg is not None, daubechies, patch.npix)
            n_filtered = sum(p.in_fourier for p in products)
            n_dwt = len({p.filter for p in products if p.is_dwt})
            n_cases = len(cases_of(config, sim_set)) * sum(patch_counts(config, sim_set).values())
            results[(name, sim_set)] = dict(
                total_ms=1e3 * total / n_patches,
                n_filtered=n_filtered,
                n_dwt=n_dwt,
                n_rows=len(products),
                patch_cases=n_cases,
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
    args = parser.parse_args()
    results = per_patch_costs(args.patches)
    head = f"{'channel':8} {'set':9} {'maps':>4} {'dwts':>4} {'rows':>4} {'generate':>9} {'filter':>8} {'stats':>8} {'total':>8}"
    print(head + "  ms per patch and case")
    core_s = 0.0
    for (name, sim_set), r in results.items():
        print(
            f"{name:8} {sim_set:9} {r['n_filtered']:4d} {r['n_dwt']:4d} {r['n_rows']:4d} {r['generation_ms']:9.2f} "
            f"{r['filtering_ms']:8.2f} {r['statistics_ms']:8.2f} {r['total_ms']:8.2f}"
        )
        core_s += r["total_ms"] * r["patch_cases"] / 1e3
    print(
        f"paper-scale grid: {core_s:.0f} s of one core for the simulations ({core_s / 2:.0f} s on 2 cores, before Snakemake's per-job cost)"
    )
    if not args.no_workflow:
        print(f"snakemake --cores 2 on config/test.yaml: {workflow_wall_time():.1f} s wall")


if __name__ == "__main__":
    main()
