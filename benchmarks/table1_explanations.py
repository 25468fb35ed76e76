"""What else could make our Table 1 differ from the paper's: each candidate
recomputed from a finished run's per-patch rows, scored against the paper's Table 1.

    PYTHONPATH=src python benchmarks/table1_explanations.py --results RESULTS

RESULTS is a finished run of config/config.yaml (its ``patches/``, ``tables/table1_power.parquet``,
``tables/table1_explained.parquet``, ``scales/``).  For each channel and statistic, over the MHW
cells with sources (0.1-1 Jy, MHW1-3), it prints the mean of ours - paper (points) and chi^2 per
cell, the error of each cell being both Monte Carlos' binomial errors, sqrt(p (1 - p) / 1000)
for the paper's and sqrt(p (1 - p) / n) for ours, of the candidates:

- ``as run``: the run's Table 1 (zones mixed 2:1 as the gaussian set holds them, pooled thresholds);
- ``paper K_ps``: the prediction with our sources scaled to the paper's Table 3 K_ps
  (``power_pred_paper_kps`` of rule table1_explained);
- ``per-zone thresholds``: each zone's own 95 % quantile of the gaussian set;
- ``high zone only``, ``low zone only``: the power within one zone (pooled thresholds);
- ``thresholds from nosources``: the 95 % quantiles of the power set's ``nosources`` case (the null
  with foregrounds) instead of the gaussian set's;
- ``noise x 1.2``: every patch's filtered noise variance scaled by 1.44 (a noise 20 % above ours),
  from the gaussian set's noise and total rows plus the sources' eq. 14 cumulants
  (psng.analysis.power_prediction), thresholds recomputed from that null.

Nothing is fitted: each candidate is a fixed change, and the scores say which moves our table
towards the paper's.
"""

from __future__ import annotations

import argparse
import glob
import os

import numpy as np
import pandas as pd


def _read(results: str, pattern: str, filters) -> pd.DataFrame:
    from psng.analysis.power_prediction import PREDICTION_COLUMNS

    files = sorted(glob.glob(os.path.join(results, "patches", pattern)))
    return pd.read_parquet(files, columns=PREDICTION_COLUMNS, filters=filters)


def candidates(results: str, channels) -> pd.DataFrame:
    """One row per channel, candidate, flux limit, filter and statistic: ``power`` and ``n``."""
    from psng.analysis.power_prediction import PREDICTION_ROWS, predicted_statistic, source_designs
    from psng.labels import CASE_NOSOURCES, MHW_FILTERS, TEST_STATISTICS, case_flux_limit

    table1 = pd.read_parquet(os.path.join(results, "tables", "table1_power.parquet"))
    explained = pd.read_parquet(os.path.join(results, "tables", "table1_explained.parquet"))
    designs = source_designs([os.path.join(results, "scales", f"{c.name}.json") for c in channels], channels, 3.0)
    mhw = [("component", "in", ["total", "noise"]), ("scale_offset_arcmin", "==", 0.0)]
    out = []
    for channel in channels:
        null = _read(results, f"gaussian/{channel.name}/*/*/*.parquet", mhw)
        power = _read(results, f"power/{channel.name}/*/*/*.parquet", PREDICTION_ROWS)
        for f in MHW_FILTERS:
            g = null[(null["component"] == "total") & (null["filter"] == f)].set_index(["zone", "patch"]).sort_index()
            gn = null[(null["component"] == "noise") & (null["filter"] == f)].set_index(["zone", "patch"]).loc[g.index]
            zg = g.index.get_level_values("zone").to_numpy()
            scaled = {m: g[f"k{m}"].to_numpy() + (1.2**m - 1.0) * gn[f"k{m}"].to_numpy() for m in (2, 3, 4)}
            scaled = {f"k{m}": v for m, v in scaled.items()}
            tot = power[(power["component"] == "total") & (power["filter"] == f)]
            nos = tot[tot["case"] == CASE_NOSOURCES]
            for s in TEST_STATISTICS:
                pooled = np.quantile(g[s], 0.95)
                per_zone = {z: np.quantile(g[s][zg == z], 0.95) for z in np.unique(zg)}
                from_nos = np.quantile(nos[s], 0.95)
                zero = {k: np.zeros(len(g)) for k in ("k2", "k3", "k4")}
                noisy_null = predicted_statistic(s, scaled, zero, designs[channel.name][f])
                noisy_thr = np.quantile(noisy_null, 0.95)
                for case in sorted({c for c in tot["case"].unique() if case_flux_limit(c) is not None}, key=case_flux_limit):
                    flux = case_flux_limit(case)
                    x = tot[tot["case"] == case]
                    zx = x["zone"].to_numpy()
                    v = x[s].to_numpy()
                    row = dict(channel=channel.name, flux_limit_jy=flux, filter=f, statistic=s)
                    cell = table1[(table1["channel"] == channel.name) & (table1["case"] == case) & (table1["filter"] == f)]
                    cell = cell[cell["statistic"] == s].iloc[0]
                    ex = explained[(explained["channel"] == channel.name) & (explained["case"] == case) & (explained["filter"] == f)]
                    ex = ex[ex["statistic"] == s].iloc[0]
                    src = power[(power["case"] == case) & (power["component"] == "sources")].set_index(["zone", "patch"])
                    common = g.index.intersection(src.index)
                    pos = g.index.get_indexer(common)
                    noisy = predicted_statistic(s, {k: a[pos] for k, a in scaled.items()}, src.loc[common], designs[channel.name][f])
                    cands = {
                        "as run": (cell["power"], len(v)),
                        "paper K_ps": (ex["power_pred_paper_kps"], len(v)),
                        "per-zone thresholds": (np.mean(v > np.array([per_zone[z] for z in zx])), len(v)),
                        "high zone only": (np.mean(v[zx == "high"] > pooled), int(np.sum(zx == "high"))),
                        "low zone only": (np.mean(v[zx == "low"] > pooled), int(np.sum(zx == "low"))),
                        "thresholds from nosources": (np.mean(v > from_nos), len(v)),
                        "noise x 1.2": (np.mean(noisy > noisy_thr), len(noisy)),
                    }
                    out += [row | dict(candidate=k, power=float(p), n=n) for k, (p, n) in cands.items()]
    return pd.DataFrame(out)


def scores(table: pd.DataFrame, paper: pd.DataFrame, channels) -> pd.DataFrame:
    """Per channel, statistic and candidate: cells, mean ours - paper (points), chi^2 per cell."""
    rows = []
    for channel in channels:
        ref = channel.paper_rows(paper)
        for (stat, cand), block in table[table["channel"] == channel.name].groupby(["statistic", "candidate"], sort=False):
            d, chi = [], []
            for x in block.itertuples():
                r = ref[np.isclose(ref["flux_limit_jy"], x.flux_limit_jy)]
                if r.empty:
                    continue
                p = float(r.iloc[0][f"{stat[0]}_{x.filter}"]) / 100
                var = max(p * (1 - p), 1e-3) / 1000 + max(x.power * (1 - x.power), 1e-3) / x.n
                d.append(100 * (x.power - p))
                chi.append((x.power - p) ** 2 / var)
            rows.append(
                dict(channel=channel.name, statistic=stat, candidate=cand, cells=len(d))
                | dict(mean_diff_pct=np.mean(d), chi2_per_cell=np.mean(chi))
            )
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    from psng.config.schema import DEFAULT_CONFIG, load, validate
    from psng.outputs.common import channels_of
    from psng.paper import read_paper_table

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", default="results")
    parser.add_argument("--paper", default="data/paper/table1_power.csv")
    args = parser.parse_args(argv)
    config = validate(load(DEFAULT_CONFIG))
    channels = channels_of({c: config["instrument"][c] for c in config["channels"]})
    table = candidates(args.results, channels)
    pd.set_option("display.width", 200)
    print(scores(table, read_paper_table(args.paper), channels).to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
