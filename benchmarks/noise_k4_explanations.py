"""The unfiltered noise K4 of Table 2: the exact K4 / sigma^4 of our scan's
hits, and two explanations of the paper's noise rows, tested with the scan of a finished run.

    python benchmarks/noise_k4_explanations.py --results RESULTS [--config config/config.yaml]
        [--channels 70GHz 100GHz] [--nsides 1024 2048] [--maps 40] [--cache DIR]

RESULTS is a finished run's ``results`` folder: its ``noise/<channel>_rms_pool.npz`` gives the
centres of each zone's pool of patches (rule rms_pool), ``tables/table2_component_cumulants.csv``
the run's own half-sky scatter of the noise K4 (printed beside the prediction, as a check of it).
For every centre the channel's scan samples (the config's scan, the run's streams) are counted

- ``grid``: in the 3' pixels of the patch (psng.sky.scanning.patch_hits: the workflow's pool);
- ``hp<nside>``: in the HEALPix pixels of ``nside`` under the patch, put on the 3' grid by
  nearest pixel (psng.sky.scanning.patch_hits_healpix: a map made at that nside, then
  projected as healpy's gnomview does).  Unobserved HEALPix pixels (no sample) are left out
  and counted.

Per variant, zone and channel, from each map's hit histogram (psng.sky.rms_pool.histogram_k4:
K4 = 3 Var(v), v = c^2 / N; K4 / sigma^4 = 3 Var(1/N) / E(1/N)^2; the sampling variance of a
256^2 patch's k4) with the zone's mean rms of ``instrument.<channel>.noise_rms``:

- ``pool``: a pool of the maps, each patch drawing one (the workflow's model): the half sky's
  mean K4 over the paper's, and its rms over half skies in % (psng.sky.rms_pool.half_sky_k4,
  84 high and 42 low patches: ``sets.fit``);
- ``pooled``: 3 Var(v) / E(v)^2 over all the pool's pixels at once (what a half sky's K4 would
  be if it were measured on its pixels together instead of patch by patch);
- ``single``: one representative region per zone (the paper's "two representative zones"),
  each map in turn, scaled to the zone's mean rms: its K4 over the paper's (min, median, max
  over the maps; how many of them lie within 3 of the paper's half-sky rms of its value), and
  its half-sky rms in % (median over the maps).

Nothing is fitted: Table 2 is only read for the ratios.  With ``--cache DIR`` the hit maps are
saved to DIR and read back on a rerun.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from psng.flatsky import FlatPatch
from psng.integrity import load_npz
from psng.labels import NOISE_ZONES, table2_noise_row
from psng.paper import read_paper_table
from psng.sky import rms_pool, scanning
from psng.sky.instrument import Channel

PAPER_TABLE2 = Path(__file__).resolve().parents[1] / "data" / "paper" / "table2_component_cumulants.csv"


def hits_of(variant: str, rings, centres, patch: FlatPatch, cache: Path | None, tag: str) -> np.ndarray:
    """The hit maps of one variant at the pool's centres (read from the cache when it has them)."""
    path = None if cache is None else cache / f"{tag}_{variant}.npy"
    if path is not None and path.exists():
        return np.load(path)
    t0 = time.perf_counter()
    if variant == "grid":
        maps = [scanning.patch_hits(rings, lon, lat, patch) for lon, lat in centres]
    else:
        maps = [scanning.patch_hits_healpix(rings, lon, lat, patch, int(variant[2:])) for lon, lat in centres]
    hits = np.stack(maps)
    print(f"  {tag} {variant}: {len(maps)} maps in {time.perf_counter() - t0:.0f} s")
    if path is not None:
        np.save(path, hits)
    return hits


def observed(histogram: np.ndarray) -> tuple[np.ndarray, int]:
    """The histogram without its unobserved pixels, and their number."""
    seen = histogram[1] > 0
    return histogram[:, seen], int(histogram[2, ~seen].sum())


def summarise(hits: np.ndarray, mean_rms: float, n_half: int, paper_k4: float, paper_rms: float) -> dict:
    histogram, unobserved = observed(rms_pool.hit_histogram(hits))
    pool = rms_pool.histogram_k4(histogram, mean_rms)
    k4, rms = rms_pool.half_sky_k4(pool["k4"], pool["k4_variance"], n_half)
    merged = histogram.copy()
    merged[0] = 0
    pooled = rms_pool.histogram_k4(merged, mean_rms)["k4_over_sigma4"][0]
    single = []
    for j in range(hits.shape[0]):
        one = histogram[:, histogram[0] == j].copy()
        one[0] = 0
        s = rms_pool.histogram_k4(one, mean_rms)
        single.append((s["k4"][0], np.sqrt(s["k4_variance"][0] / n_half)))
    single = np.asarray(single)
    ratio = single[:, 0] / paper_k4
    return {
        "unobserved": unobserved,
        "K4/s4 maps": pool["k4_over_sigma4"].mean(),
        "pool K4/paper": k4 / paper_k4,
        "pool rms %": 100 * rms / k4,
        "pooled K4/s4": pooled,
        "single min": ratio.min(),
        "single median": np.median(ratio),
        "single max": ratio.max(),
        "single near paper": int((np.abs(single[:, 0] - paper_k4) < 3 * np.hypot(paper_rms, single[:, 1])).sum()),
        "single rms %": 100 * np.median(single[:, 1] / single[:, 0]),
    }


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, required=True, help="a finished run's results folder")
    ap.add_argument("--config", type=Path, default=Path("config/config.yaml"))
    ap.add_argument("--channels", nargs="+", default=["70GHz", "100GHz"])
    ap.add_argument("--nsides", nargs="+", type=int, default=[1024, 2048])
    ap.add_argument("--maps", type=int, default=None, help="the first MAPS centres of each pool (default all)")
    ap.add_argument("--cache", type=Path, default=None)
    ap.add_argument("--paper", type=Path, default=PAPER_TABLE2)
    args = ap.parse_args(argv)
    cfg = yaml.safe_load(args.config.read_text())
    if args.cache is not None:
        args.cache.mkdir(parents=True, exist_ok=True)
    patch = FlatPatch(cfg["patch"]["npix"], cfg["patch"]["pixel_arcmin"])
    strategy = {k: cfg["noise"]["scanning"][k] for k in scanning.STRATEGY_KEYS}
    paper = read_paper_table(args.paper)
    run_table2 = pd.read_csv(args.results / "tables" / "table2_component_cumulants.csv")
    rows = []
    for name in args.channels:
        inst = cfg["instrument"][name]
        rings = scanning.channel_rings(name, cfg["seed"], strategy, inst["scan"])
        ref = Channel.from_config(name, inst).paper_rows(paper).set_index("component")
        _, pool = load_npz(args.results / "noise" / f"{name}_rms_pool.npz", {"channel": name})
        for zone in NOISE_ZONES:
            centres = pool[f"centres_{zone}"][: args.maps]
            row = ref.loc[table2_noise_row(zone)]
            run = run_table2[(run_table2.channel == name) & (run_table2.component == table2_noise_row(zone))]
            for variant in ["grid"] + [f"hp{n}" for n in args.nsides]:
                hits = hits_of(variant, rings, centres, patch, args.cache, f"{name}_{zone}_{len(centres)}")
                s = summarise(hits, inst["noise_rms"][zone], cfg["sets"]["fit"][zone], row.k4_mean, row.k4_rms)
                rows.append({"channel": name, "zone": zone, "variant": variant} | s)
            rows[-1 - len(args.nsides)]["run rms %"] = float(100 * run.k4_rms.iloc[0] / run.k4_mean.iloc[0]) if len(run) else np.nan
            scatter, ratio = 100 * row.k4_rms / row.k4_mean, row.k4_mean / inst["noise_rms"][zone] ** 4
            print(f"  paper {name} {zone}: K4 {row.k4_mean:.3g} +- {row.k4_rms:.2g} ({scatter:.1f} %), K4 / s4 {ratio:.3f} (s = mean rms)")
    table = pd.DataFrame(rows)
    with pd.option_context("display.width", 250, "display.max_columns", 30, "display.precision", 3):
        print(table.to_string(index=False))


if __name__ == "__main__":
    main()
