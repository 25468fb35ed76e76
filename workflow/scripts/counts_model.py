"""Build one counts model for one channel and save its nodes (and fit quality) as JSON."""

import json

from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.counts import to_json_dict
from psng.sky.counts_calibration import build_model

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p, w = sm.params, sm.wildcards
pixel_area_sr = FlatPatch.from_config(p.patch).pixel_area_sr
counts, info = build_model(p.spec, w.counts_model, p.frequency_ghz, pixel_area_sr, p.flux_range["s_min_jy"], p.flux_range["s_max_jy"])
if "chi2" in info:
    print(f"{w.counts_model} {w.channel}: log-parabola {info['params']}, chi2 = {info['chi2']:.1f} for {info['dof']} dof")
    for row in info["comparison"]:
        print(f"  S_lim {row['flux_limit_jy']:.1f} Jy: K3 model/paper {row['ratio_k3']:.3f}, K4 model/paper {row['ratio_k4']:.3f}")
with open(sm.output[0], "w") as f:
    json.dump({**to_json_dict(counts), "model": info}, f, indent=1)
