"""The MHW family on the sphere (psng.sphere.filters), measured: optimal scales on the sphere
beside the flat ones, the eq. 14 factors on the sphere and their quadrature's convergence, the
filtered cumulants of simulated source-only maps against the prediction, and the cost of one
filtering.

    python benchmarks/sphere_filters.py [--nside 1024 2048] [--channels 70GHz 100GHz]
        [--realisations 4 2] [--sources 200000] [--sub-level 2 1] [--threads 1] [--cl FILE]
        [--kinds pixel_averaged pixel_centres binned] [--scales-only | --timing-only | --no-timing]

A full run at both resolutions:
    python benchmarks/sphere_filters.py --nside 1024 --realisations 4 --sub-level 2
    python benchmarks/sphere_filters.py --nside 2048 --realisations 2 --sub-level 1 --kinds pixel_averaged pixel_centres
(each takes tens of minutes on one core: the transforms dominate; the run prints its own timings).

For each nside and channel of config/config.yaml:

1. the optimal scales of MHW1-3 (eqs 6-7) on the sphere, the background C_l b_l^2 w_l^2 + N_l
   (N_l = sigma^2 x (3')^2: the zones' rms per 3' pixel mixed as scales.noise_zone_weights; the
   same N_l for any pixel of the same depth), l <= 3 nside - 1, beside the flat optimal scales
   of the same channel (psng.filters.wavelets.channel_optimal_scales, the 3' patch);
2. int K^m dOmega (m = 2, 3, 4) by Gauss-Legendre in cos theta at (m lmax + 1) / 2 nodes and at
   fewer and more nodes, and by the trapezoid rule on a uniform theta grid (convergence);
3. source-only maps: ``--realisations`` skies of ``--sources`` sources of one flux (1 Jy) at
   uniform random directions (exact positions: their a_lm by ducc0's non-uniform transform, to
   the l where the beam falls to 1e-8), beam in harmonic space, then the map made two ways:
   (a) pixel-averaged: the mean of the beam-convolved sky over each pixel, Richardson from the
   sky at the 4^k and 4^(k-1) sub-pixel centres (k = ``--sub-level``; the k - 1 version is printed
   too: their difference bounds the error of the averaging); (b) at pixel centres: the
   beam-convolved sky sampled at the pixel centres.  Each map filtered (analysis with 3 Jacobi
   iterations, f_l, synthesis) by MHW1-3 at the sphere's optimal scales; the sample K2, K3, K4
   over the whole sky / (N / 4 pi) g^m int K^m dOmega, with the kernel f_l b_l w_l for (a) and
   f_l b_l for (b) (and the other one, "wrong kernel", to show what the pixel window does), the
   mean over skies +- the error of that mean.  Beside them: the "exact field" of the same
   sources (their a_lm x k_l, synthesised at pixel centres; its K_m is (N / 4 pi) int K^m dOmega
   in expectation), and each map's K_m / the exact field's (paired on the same sources, so
   nearly free of the sampling noise of the sky: it isolates the map making and filtering).
   (c) "binned" (each flux in the pixel that holds it, then the beam in harmonic space) is
   printed beside;
4. the seconds of one filtering (one kernel: analysis, f_l, synthesis) with ducc0 (this module)
   and with healpy (map2alm iter=3, almxfl, alm2map), one thread.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # one thread unless --threads
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
KINDS = ("pixel_averaged", "pixel_centres", "binned")


def spectrum(config: dict, lmax: int, path: str | None):
    """C_l to lmax: from ``path`` (psng.sky.spectra.write_cl format) where given and long enough,
    else from CAMB."""
    from psng.sky.spectra import camb_lensed_tt, read_cl

    if path:
        cl = read_cl(path)
        if cl.size > lmax:
            return cl[: lmax + 1]
        print(f"# {path} stops at l = {cl.size - 1} < {lmax}: CAMB")
    t0 = time.perf_counter()
    cl = camb_lensed_tt(config["cosmology"], lmax)
    print(f"# CAMB lensed TT to l = {lmax}: {time.perf_counter() - t0:.1f} s")
    return cl


def noise_power(config: dict, channel: str) -> float:
    """N_l (sr) of the channel's zones mixed as the flat optimal scales mix them."""
    from psng.filters.wavelets import mixed_noise_variance
    from psng.sphere.filters import white_noise_power
    from psng.units import arcmin_to_rad

    inst = config["instrument"][channel]
    variance = mixed_noise_variance(inst["noise_rms"], config["scales"]["noise_zone_weights"])
    return white_noise_power(np.sqrt(variance), float(arcmin_to_rad(config["patch"]["pixel_arcmin"])) ** 2)


def flat_scales(config: dict, channel: str, cl) -> dict:
    from psng.filters.wavelets import beam_sigma_arcmin, channel_optimal_scales, mixed_noise_variance
    from psng.flatsky import FlatPatch

    inst = config["instrument"][channel]
    patch = FlatPatch.from_config(config["patch"])
    variance = mixed_noise_variance(inst["noise_rms"], config["scales"]["noise_zone_weights"])
    return channel_optimal_scales(patch, cl, beam_sigma_arcmin(inst["fwhm_arcmin"]), variance, [0.0], decimals=3)


def convergence(kernel) -> None:
    """int K^m dOmega by Gauss-Legendre at several node counts and by a uniform theta grid."""
    lmax = kernel.lmax
    ell = np.arange(lmax + 1)
    power = (2 * ell + 1) * kernel.k_l**2
    width = 1.0 / np.sqrt(np.sum(ell * (ell + 1) * power) / np.sum(power))  # 1 / rms multipole of the kernel, radians
    print(f"#   int K^m dOmega, MHW{kernel.n} R = {kernel.scale_arcmin:.3f}': relative to Gauss-Legendre at (m lmax + 1) / 2 nodes")
    for m in (2, 3, 4):
        exact = kernel.cumulant_factor(m)
        n0 = (m * lmax) // 2 + 1
        gl = {f: kernel.cumulant_factor(m, int(n0 * f)) / exact - 1 for f in (0.5, 0.8, 0.95, 1.5, 2.0)}
        row = "  ".join(f"GL x{f}: {v:+.1e}" for f, v in gl.items())
        grid = []
        for per_width in (8, 16, 32):
            theta = np.linspace(0.0, 60 * width, int(60 * per_width) + 1)
            values = kernel.profile(theta) ** m * np.sin(theta)
            grid.append(2 * np.pi * np.trapezoid(values, theta))
        # the trapezoid's error is h^2 (f'(0) - f'(end)) / 12 + O(h^4) (Euler-Maclaurin): Richardson of the two finest
        grid = [v / exact - 1 for v in (*grid, (4 * grid[2] - grid[1]) / 3)]
        parseval = (np.sum((2 * np.arange(lmax + 1) + 1) / (4 * np.pi) * kernel.k_l**2) / exact - 1) if m == 2 else None
        extra = f"  Parseval: {parseval:+.1e}" if parseval is not None else ""
        print(
            f"#   m={m}: {exact:.6e} sr^{1 - m}; {row};  uniform theta (0..60 w, w = {np.degrees(width) * 60:.2f}'), "
            f"8/16/32 points per w: {grid[0]:+.1e} {grid[1]:+.1e} {grid[2]:+.1e}, Richardson {grid[3]:+.1e}{extra}"
        )


def jackknife(y: np.ndarray, region: np.ndarray, n_regions: int) -> tuple[np.ndarray, np.ndarray]:
    """K2, K3, K4 of the map ``y`` over the whole sky (as psng.filters.statistics.cumulants) and
    their delete-one jackknife errors over ``n_regions`` regions (``region``: each pixel's;
    regions much larger than the kernel are nearly independent, so one map gives its own error)."""
    sums = np.array([np.bincount(region, weights=y**p, minlength=n_regions) for p in range(5)])  # (power, region)

    def cumulant_set(s):
        mean = s[1] / s[0]
        mu2 = s[2] / s[0] - mean**2
        mu3 = s[3] / s[0] - 3 * mean * s[2] / s[0] + 2 * mean**3
        mu4 = s[4] / s[0] - 4 * mean * s[3] / s[0] + 6 * mean**2 * s[2] / s[0] - 3 * mean**4
        return np.array([mu2, mu3, mu4 - 3 * mu2**2])

    total = sums.sum(axis=1)
    leave_out = cumulant_set(total[:, None] - sums)  # (m, region)
    error = np.sqrt((n_regions - 1) / n_regions * np.sum((leave_out - leave_out.mean(axis=1, keepdims=True)) ** 2, axis=1))
    return cumulant_set(total), error


def right_kernel(kind: str) -> str:
    """The window a map kind's prediction uses: with the pixel window for pixel-averaged maps."""
    return "with w_l" if kind.startswith("pixel_averaged") else "no w_l"


def time_filtering(nside: int, kernel, nthreads: int) -> dict:
    """Wall and CPU seconds of one filtering of a map by ``kernel``, with this module (ducc0)
    and with healpy, the best of two."""
    import healpy as hp

    from psng.sphere.filters import filter_map

    sky = np.random.default_rng(0).standard_normal(12 * nside * nside)
    calls = {
        "ducc0": lambda: filter_map(sky, kernel, nthreads=nthreads),
        "healpy": lambda: hp.alm2map(hp.almxfl(hp.map2alm(sky, lmax=kernel.lmax, iter=3), kernel.filter_l), nside, lmax=kernel.lmax),
    }
    out = {}
    for name, call in calls.items():
        best = (np.inf, np.inf)
        for _ in range(2):
            w0, c0 = time.perf_counter(), time.process_time()
            call()
            best = min(best, (time.perf_counter() - w0, time.process_time() - c0))
        out[name] = best
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--nside", type=int, nargs="+", default=[1024, 2048])
    parser.add_argument("--channels", nargs="+", default=["70GHz", "100GHz"])
    parser.add_argument("--realisations", type=int, nargs="+", default=[4, 2], help="skies per nside (one value: all)")
    parser.add_argument("--sources", type=int, default=200_000)
    parser.add_argument("--sub-level", type=int, nargs="+", default=[2, 1], help="sub-pixel level per nside (one value: all)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=2025)
    parser.add_argument("--cl", default=None, help="C_l file (default: CAMB)")
    parser.add_argument("--no-timing", action="store_true")
    parser.add_argument("--scales-only", action="store_true", help="optimal scales and quadrature only (no maps)")
    parser.add_argument("--timing-only", action="store_true", help="optimal scales, quadrature and the timing (no maps)")
    parser.add_argument("--kinds", nargs="+", default=["pixel_averaged", "pixel_centres", "binned"], help="map kinds to make")
    args = parser.parse_args()

    import healpy as hp

    from psng.config.schema import load, validate
    from psng.filters.statistics import cumulants
    from psng.labels import MHW_ORDERS, mhw_label
    from psng.sphere.filters import SphereKernel, channel_optimal_scales, filter_map, map_window, resize_alm, synthesis
    from psng.sphere.healpix import lmax_of, pixel_side_arcmin
    from psng.sphere.sources import beam_lmax, point_source_alm, richardson, source_map, subpixel_means, uniform_directions
    from psng.sphere.windows import beam_window, pixel_window
    from psng.units import flux_to_temperature_factor

    def per_nside(values, i):
        return values[i] if len(values) > 1 else values[0]

    config = validate(load(REPO / "config" / "config.yaml"))
    cl = spectrum(config, max(lmax_of(max(args.nside)), 5200), args.cl)
    print(f"# load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; ducc0 threads {args.threads}")
    for i, nside in enumerate(args.nside):
        lmax = lmax_of(nside)
        n_sky, sub_level = per_nside(args.realisations, i), per_nside(args.sub_level, i)
        t0 = time.perf_counter()
        pw = pixel_window(nside)
        region_nside = 4  # 192 regions of 14.7 deg for the jackknife
        n_regions = 12 * region_nside**2
        import ducc0

        region = ducc0.healpix.Healpix_Base(nside, "RING").ring2nest(np.arange(12 * nside * nside)) >> (
            2 * int(np.log2(nside // region_nside))
        )
        print(
            f"\n## nside {nside} (pixel side {pixel_side_arcmin(nside):.3f}', lmax {lmax}); "
            f"pixel window in {time.perf_counter() - t0:.1f} s"
        )
        for channel in args.channels:
            inst = config["instrument"][channel]
            fwhm = inst["fwhm_arcmin"]
            g = float(flux_to_temperature_factor(inst["frequency_ghz"]))
            sphere = channel_optimal_scales(cl, fwhm, noise_power(config, channel), lmax, pw)
            flat = flat_scales(config, channel, cl)
            print(f"\n### {channel}: FWHM {fwhm}', optimal scales R (arcmin), R / gamma and lambda (eq. 6)")
            print("# filter  sphere: R  R/gamma  lambda   | flat 3' patch: R  R/gamma  lambda  | R sphere / flat")
            for n in MHW_ORDERS:
                s, f = sphere[mhw_label(n)], flat[mhw_label(n)]
                print(
                    f"  MHW{n}   {s['scale_arcmin']:7.3f} {s['r_over_gamma']:7.4f} {s['amplification']:7.4f}   |   "
                    f"{f['scale_arcmin']:7.3f} {f['r_over_gamma']:7.4f} {f['amplification']:7.4f}     | "
                    f"{s['scale_arcmin'] / f['scale_arcmin']:.4f}"
                )
            windows = {"with w_l": map_window(fwhm, lmax, pw), "no w_l": map_window(fwhm, lmax)}
            kernels = {(n, w): SphereKernel.mhw(n, sphere[mhw_label(n)]["scale_arcmin"], windows[w]) for n in MHW_ORDERS for w in windows}
            convergence(kernels[(2, "with w_l")])
            if args.scales_only or args.timing_only:
                continue
            factors = {key: {m: k.cumulant_factor(m) for m in (2, 3, 4)} for key, k in kernels.items()}
            rng = np.random.default_rng([args.seed, nside, int(inst["frequency_ghz"])])
            ratios: dict = {}
            paired: dict = {}
            jackknife_errors: dict = {}
            t_make = t_filter = t_exact = 0.0
            for _ in range(n_sky):
                theta, phi = uniform_directions(rng, args.sources)
                amplitude = np.full(args.sources, g * 1.0)  # one flux, 1 Jy
                t0 = time.perf_counter()
                lsky = beam_lmax(fwhm)
                alm = hp.almxfl(point_source_alm(theta, phi, amplitude, lsky, args.threads), beam_window(fwhm, lsky))
                means = subpixel_means(alm, nside, lsky, tuple(range(sub_level + 1)), args.threads)
                maps = {}
                if "pixel_averaged" in args.kinds:
                    maps["pixel_averaged"] = richardson(means[sub_level], means[sub_level - 1])
                    if sub_level >= 2:  # the averaging one level coarser: the difference bounds its error
                        maps[f"pixel_averaged k={sub_level - 1}"] = richardson(means[sub_level - 1], means[sub_level - 2])
                if "pixel_centres" in args.kinds:
                    maps["pixel_centres"] = means[0]
                if "binned" in args.kinds:
                    maps["binned"] = source_map(theta, phi, amplitude, nside, fwhm, "binned", nthreads=args.threads)
                t_make += time.perf_counter() - t0
                flux_moment = {m: args.sources * (g * 1.0) ** m / (4 * np.pi) for m in (2, 3, 4)}
                # the exact filtered field of these sources through each kernel, at pixel centres
                truncated = resize_alm(alm, lmax)
                exact = {}
                t0 = time.perf_counter()
                for (n, w), kernel in kernels.items():
                    field = synthesis(
                        hp.almxfl(truncated, kernel.filter_l * (pw[: lmax + 1] if w == "with w_l" else 1.0)), nside, lmax, args.threads
                    )
                    exact[(n, w)], jk_error = cumulants(field.reshape(1, -1))[:3], jackknife(field, region, n_regions)[1]
                    for m, value, err in zip((2, 3, 4), exact[(n, w)], jk_error, strict=True):
                        ratios.setdefault(("exact field", n, w, m), []).append(value / (flux_moment[m] * factors[(n, w)][m]))
                        jackknife_errors.setdefault(("exact field", n, w, m), []).append(err / value)
                t_exact += time.perf_counter() - t0
                for kind, sky in maps.items():
                    t0 = time.perf_counter()
                    filtered = filter_map(sky, [kernels[(n, "with w_l")] for n in MHW_ORDERS], nthreads=args.threads)
                    t_filter += time.perf_counter() - t0
                    for j, n in enumerate(MHW_ORDERS):
                        (k2, k3, k4), jk_error = cumulants(filtered[j].reshape(1, -1))[:3], jackknife(filtered[j], region, n_regions)[1]
                        for w in windows:
                            for m, value, err in zip((2, 3, 4), (k2, k3, k4), jk_error, strict=True):
                                ratios.setdefault((kind, n, w, m), []).append(value / (flux_moment[m] * factors[(n, w)][m]))
                                jackknife_errors.setdefault((kind, n, w, m), []).append(err / value)
                        right = right_kernel(kind)
                        for i_m, (m, value) in enumerate(zip((2, 3, 4), (k2, k3, k4), strict=True)):
                            paired.setdefault((kind, n, m), []).append(value / exact[(n, right)][i_m])
            print(
                f"#   {n_sky} skies x {args.sources} sources of 1 Jy (g = {g:.4e} sr/Jy); sky l <= {beam_lmax(fwhm)}; "
                f"making maps {t_make / n_sky:.0f} s, filtering {t_filter / n_sky:.0f} s, exact fields {t_exact / n_sky:.0f} s per sky"
            )
            print(
                "# map kind                 kernel    filter   K2/pred                     K3/pred                     K4/pred"
                "   (mean over skies +- its error from their scatter [from the jackknife of each sky])"
            )
            for kind in ("exact field", *maps):
                right = right_kernel(kind)
                for w in (right, *(x for x in windows if x != right)):
                    for n in MHW_ORDERS:
                        cells = []
                        for m in (2, 3, 4):
                            v = np.array(ratios[(kind, n, w, m)])
                            err = v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else float("nan")
                            jk = v.mean() * np.sqrt(np.sum(np.square(jackknife_errors[(kind, n, w, m)]))) / v.size
                            cells.append(f"{v.mean():.4f} +- {err:.4f} [{jk:.4f}]")
                        tag = "" if w == right else "  (wrong kernel)"
                        if kind == "exact field":
                            tag = "  (its own kernel)"
                        print(f"  {kind:24s} {w:8s}  MHW{n}   " + "   ".join(cells) + tag)
            print("# paired: the map's K_m / the exact field's of the same sources through the map's kernel (mean, scatter over skies)")
            for kind in maps:
                for n in MHW_ORDERS:
                    cells = []
                    for m in (2, 3, 4):
                        v = np.array(paired[(kind, n, m)])
                        cells.append(f"{v.mean():.5f} ({v.std(ddof=1) if v.size > 1 else float('nan'):.5f})")
                    print(f"  {kind:24s} {right_kernel(kind):8s}  MHW{n}   " + "   ".join(cells))
        if args.timing_only or not (args.no_timing or args.scales_only):
            kernel = kernels[(2, "with w_l")]
            t = time_filtering(nside, kernel, args.threads)
            print(
                f"\n# one filtering at nside {nside} (analysis iter 3 + f_l + synthesis, lmax {lmax}, {args.threads} thread), "
                f"wall / CPU seconds, best of 2: ducc0 {t['ducc0'][0]:.2f} / {t['ducc0'][1]:.2f}, "
                f"healpy {t['healpy'][0]:.2f} / {t['healpy'][1]:.2f} (load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)"
            )


if __name__ == "__main__":
    main()
