"""Speed and memory of the full-sky Monte Carlo (psng.sphere.montecarlo), beside its floor.

    python benchmarks/sphere_montecarlo.py [--nside 1024 2048] [--channel 100GHz] [--threads 1]
        [--no-foregrounds] [--config config/config.yaml]

For each nside: one job of rule sphere_sky (one channel, one sky, every case: gaussian,
nosources and each flux limit of the config), timed by its own clock (generate / transforms /
statistics) and by the wall clock, with the process's peak resident memory after it.  Then,
in the same process and sitting, the floor: the spherical harmonic transforms that job needs
(one analysis with the config's Jacobi iterations per pixel map it analyses — the noise, and
the foregrounds —, one non-uniform transform for the faint sources, and one synthesis per
filter and per filtered a_lm, on the kept sky's rings as the job makes them — the full-sky
synthesis is printed beside), each timed with ducc0.sht (this project's) and with healpy
(map2alm / alm2map, full sky), the faster of the two taken: floor = n_analysis x t_analysis +
n_synthesis x t_synthesis + t_nonuniform, in wall time and in CPU time (on a shared machine
the CPU times are the steadier: the ratio of the two CPU times is printed beside).  The ratio job / floor is the overhead of everything
else (generation, bright sources, statistics, rows); the goal is <= 1.5 on one core.

Inputs are the workflow's where they exist (results/sphere/..., results/counts/...), else
made here: C_l by CAMB, the pixel window of psng.sphere.healpix, the channel's zones as a
uniform rms per zone (psng.sphere.healpix.zone_rms_map on the coarse hit map if
results/noise/hits.npy exists, else the high zone's rms everywhere: the cost does not depend
on the rms), the paper_fit counts (else the De Zotti table).  Run on a quiet machine; compare
only numbers from one sitting.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def peak_rss_mib() -> float:
    """The process's peak resident memory so far (MiB; Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def best_of(fn, repeat: int = 2) -> tuple[float, float]:
    """The least wall time and the least CPU time of ``repeat`` calls (s): on a shared machine
    the CPU time is the steadier of the two."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu)


def inputs(config: dict, channel: str, nside: int):
    """C_l, pixel window, rms map, low zone and counts for the job (module docstring)."""
    from psng.sky.counts import from_json_dict, from_table
    from psng.sky.spectra import camb_lensed_tt, read_cl
    from psng.sphere.healpix import lmax_of, pixel_side_arcmin, zone_rms_map
    from psng.sphere.windows import pixel_window

    lmax = lmax_of(nside)
    spectrum = REPO / f"results/sphere/spectra/cmb_lensed_tt_nside{nside}.txt"
    cl = read_cl(spectrum) if spectrum.exists() else camb_lensed_tt(config["cosmology"], lmax)
    window_file = REPO / f"results/maps/pixel_window/nside{nside}.txt"
    if window_file.exists():
        window = np.loadtxt(window_file)
        window = window[:, -1] if window.ndim == 2 else window
    else:
        window = pixel_window(nside)
    inst = config["instrument"][channel]
    hits = REPO / "results/noise/hits.npy"
    if hits.exists():
        scan = config["noise"]["scanning"]
        rms = zone_rms_map(np.load(hits), scan["low_zone_fraction"], inst["noise_rms"], nside, config["patch"]["pixel_arcmin"])
        low = rms < rms.max()
    else:
        rms = np.full(12 * nside * nside, inst["noise_rms"]["high"] * config["patch"]["pixel_arcmin"] / pixel_side_arcmin(nside))
        low = None
    counts_file = REPO / f"results/counts/paper_fit/{channel}.json"
    if counts_file.exists():
        counts = from_json_dict(json.loads(counts_file.read_text()))
    else:
        freq = int(round(inst["frequency_ghz"]))
        sc = config["source_counts"]
        counts = from_table(REPO / f"data/source_counts/dezotti2005/radio_counts_{freq}GHz.txt", sc["s_min_jy"], sc["s_max_jy"])
    return cl, window[: lmax + 1], rms.astype(np.float32), low, counts  # float32, as the jobs hold it


def run(config: dict, channel: str, nside: int, threads: int, foregrounds: bool, floor: bool = True) -> dict:
    """One sky job and its floor, measured (module docstring)."""
    import healpy as hp

    from psng.sky.instrument import Channel
    from psng.sphere.filters import analysis, map_window, synthesis
    from psng.sphere.healpix import lmax_of
    from psng.sphere.jobs import noise_power_of
    from psng.sphere.montecarlo import SphereSky, filter_columns, simulate_sky
    from psng.sphere.regions import Regions
    from psng.sphere.sources import point_source_alm, uniform_directions

    lmax = lmax_of(nside)
    inst = config["instrument"][channel]
    sph = config["sphere"]
    t0 = time.perf_counter()
    cl, window, rms, low, counts = inputs(config, channel, nside)
    print(f"# inputs for {channel} at nside {nside}: {time.perf_counter() - t0:.1f} s")
    from psng.sphere.filters import channel_optimal_scales

    scales = channel_optimal_scales(cl, inst["fwhm_arcmin"], noise_power_of(rms), lmax, window)
    w_l = map_window(inst["fwhm_arcmin"], lmax, window)
    columns = filter_columns({k: v["scale_arcmin"] for k, v in scales.items()}, sph["fit_offsets_arcmin"], w_l)
    fg = None
    if foregrounds:
        from psng.sky.foreground_calibration import model_calibration
        from psng.sphere.foregrounds import sky_foregrounds

        calib = REPO / f"results/foregrounds/{channel}_calibration.json"
        record = model_calibration("paper_table2", [calib]) if calib.exists() else None  # the cost does not depend on it
        fg = sky_foregrounds(
            config["foregrounds"], inst["frequency_ghz"], record, config["patch"], nside, lmax, sph["b_min_deg"], config["seed"], threads
        )
    job = SphereSky(
        channel=Channel(channel, inst["frequency_ghz"], inst["fwhm_arcmin"]),
        nside=nside,
        cl=cl,
        pixel_window=window,
        rms=rms,
        regions=Regions.build(nside, sph["b_min_deg"], sph["region_nside"], low),
        columns=columns,
        counts=counts,
        flux_limits_jy=tuple(config["flux_limits_jy"]),
        foregrounds=fg,
        iterations=int(sph["iterations"]),
        nthreads=threads,
    )
    clock: dict = {}
    cpu0, t0 = time.process_time(), time.perf_counter()
    table = simulate_sky(job, int(config["seed"]), 0, clock)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    rss = peak_rss_mib()
    cases = len(config["flux_limits_jy"]) + 2
    if not floor:
        return {"channel": channel, "nside": nside, "threads": threads, "wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss, **clock}
    # the floor: the transforms the job needs
    n_filtered = 2 + (1 if fg is not None else 0) + 1  # cmb, noise, (foregrounds,) faint sources
    n_synth = len(columns) * n_filtered
    n_analysis = 1 + (1 if fg is not None else 0)
    rng = np.random.default_rng(1)
    alm = hp.synalm(cl[: lmax + 1], lmax=lmax)
    sky = synthesis(alm, nside, lmax, threads)
    # a job synthesises its filtered maps on the kept sky's rings alone (Regions.kept_rings), the
    # floor likewise: ducc0 on those rings, against healpy's full-sky alm2map (it has no ring subset)
    rings = job.regions.kept_rings[0]
    t_synth = {"ducc0": best_of(lambda: synthesis(alm, nside, lmax, threads, rings=rings))}
    t_synth["ducc0_full_sky"] = best_of(lambda: synthesis(alm, nside, lmax, threads))
    t_analysis = {"ducc0": best_of(lambda: analysis(sky, lmax, job.iterations, threads), 1)}
    t_synth["healpy"] = best_of(lambda: hp.alm2map(alm, nside, lmax=lmax))
    t_analysis["healpy"] = best_of(lambda: hp.map2alm(sky, lmax=lmax, iter=job.iterations), 1)
    n_faint = int(counts.expected_number(4 * np.pi, min(config["flux_limits_jy"])))
    theta, phi = uniform_directions(rng, n_faint)
    t_nu = best_of(lambda: point_source_alm(theta, phi, np.ones(n_faint), lmax, threads), 1)
    fastest = {}
    for what, times in (("synthesis", t_synth), ("analysis", t_analysis)):
        fastest[what] = min((k for k in times if k != "ducc0_full_sky"), key=lambda k: times[k][0])  # by wall time
    floor = n_analysis * t_analysis[fastest["analysis"]][0] + n_synth * t_synth[fastest["synthesis"]][0] + t_nu[0]
    floor_cpu = n_analysis * t_analysis[fastest["analysis"]][1] + n_synth * t_synth[fastest["synthesis"]][1] + t_nu[1]
    out = {
        "channel": channel,
        "nside": nside,
        "threads": threads,
        "foregrounds": fg is not None,
        "cases": cases,
        "columns": len(columns),
        "rows": table.num_rows,
        "wall_s": wall,
        "cpu_s": cpu,
        "per_case_s": wall / cases,
        "generate_s": clock["generate"],
        "transforms_s": clock["transforms"],
        "statistics_s": clock["statistics"],
        "peak_rss_mib": rss,
        "t_synthesis_ducc0_s": t_synth["ducc0"][0],
        "t_synthesis_healpy_s": t_synth["healpy"][0],
        "t_synthesis_ducc0_full_sky_s": t_synth["ducc0_full_sky"][0],
        "t_analysis_ducc0_s": t_analysis["ducc0"][0],
        "t_analysis_healpy_s": t_analysis["healpy"][0],
        "t_nonuniform_s": t_nu[0],
        "fastest": fastest,
        "n_analysis": n_analysis,
        "n_synthesis": n_synth,
        "floor_s": floor,
        "floor_cpu_s": floor_cpu,
        "ratio_to_floor": wall / floor,
        "cpu_ratio_to_floor": cpu / floor_cpu,
    }
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nside", type=int, nargs="+", default=[1024, 2048])
    parser.add_argument("--channel", default="100GHz")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--no-foregrounds", action="store_true")
    parser.add_argument("--config", default=str(REPO / "config/config.yaml"))
    parser.add_argument("--no-floor", action="store_true", help="the job alone: its time and peak memory")
    args = parser.parse_args(argv)
    from psng.config.schema import load, validate

    config = validate(load(args.config))  # the schema's defaults filled in, as the workflow's
    for nside in args.nside:
        result = run(config, args.channel, nside, args.threads, not args.no_foregrounds, not args.no_floor)
        print(json.dumps(result, indent=1))
        if args.no_floor:
            continue
        print(
            f"nside {nside} {args.channel}, {args.threads} thread(s): {result['wall_s']:.1f} s per sky "
            f"({result['per_case_s']:.1f} s per case of {result['cases']}; generate {result['generate_s']:.1f}, "
            f"transforms {result['transforms_s']:.1f}, statistics {result['statistics_s']:.1f}); floor "
            f"{result['floor_s']:.1f} s ({result['n_analysis']} analyses, {result['n_synthesis']} syntheses, 1 non-uniform): "
            f"ratio {result['ratio_to_floor']:.2f} (CPU time: {result['cpu_s']:.1f} s against {result['floor_cpu_s']:.1f} s, "
            f"{result['cpu_ratio_to_floor']:.2f}); peak memory {result['peak_rss_mib']:.0f} MiB"
        )


if __name__ == "__main__":
    main()
