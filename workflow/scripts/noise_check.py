"""Unfiltered noise K4 per zone against the paper's Table 2 noise rows, with the pool's hits per 3' pixel."""

import numpy as np
import pandas as pd

from psng.config.plan import patch_plan
from psng.labels import NOISE_ZONES, table2_noise_row
from psng.outputs.io import log_to, read_patches
from psng.sky.instrument import Channel
from psng.sky.scanning import pool_k4

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
paper = pd.read_csv(sm.input.paper, comment="#")
rows = read_patches(sm.input.patches, expected=patch_plan(sm.config), filters=[("component", "==", "noise"), ("filter", "==", "pixel")])
out = []
for name, pool_file in zip(p.channels, sm.input.pools, strict=True):
    paper_rows = Channel.from_config(name, p.instrument[name]).paper_rows(paper)
    with np.load(pool_file) as pools:
        for zone in NOISE_ZONES:
            rms = pools[zone].astype(np.float64)
            k4, k4_over_sigma4 = pool_k4(rms)
            quantiles = dict(zip(*pools[f"hit_quantiles_{zone}"], strict=True))  # hits per 3' pixel
            sims = rows[(rows.channel == name) & (rows.zone == zone)]
            ref = paper_rows[paper_rows.component == table2_noise_row(zone)]
            # no paper value (NaN) at a frequency the paper did not simulate
            k4_paper = float(ref.k4_mean.iloc[0]) if len(ref) else np.nan
            k3_paper = float(ref.k3_mean.iloc[0]) if len(ref) else np.nan
            out.append(
                dict(
                    channel=name,
                    zone=zone,
                    mean_rms=float(np.sqrt((rms**2).mean())),
                    k4_pool=float(k4.mean()),
                    k4_over_sigma4_pool=float(k4_over_sigma4.mean()),
                    hits_q05=float(quantiles[0.05]),
                    hits_q50=float(quantiles[0.5]),
                    hits_q95=float(quantiles[0.95]),
                    zero_hit_pixels=int(pools[f"zero_hits_{zone}"]),
                    k4_sim_mean=float(sims.k4.mean()),
                    k4_sim_sem=float(sims.k4.std(ddof=1) / np.sqrt(len(sims))),
                    k4_paper=k4_paper,
                    ratio_to_paper=float(sims.k4.mean()) / k4_paper,
                    k3_sim_mean=float(sims.k3.mean()),
                    k3_paper=k3_paper,
                )
            )
result = pd.DataFrame(out)
print(result.to_string())
result.to_csv(sm.output[0], index=False, float_format="%.6g")
