"""The GLS cumulant fit of one channel (eqs 24-25): per-patch K3, K4 and their half-sky means,
and eq. 14's g^i, h^i against the simulated source maps."""

import json

import numpy as np

from psng.analysis.cumulant_fit import design_against_sources, estimate_patches, fit_inputs, half_sky_summary
from psng.config.plan import patch_plan
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, read_patches
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
w = sm.wildcards
patch = FlatPatch.from_config(p.patch)
channel = Channel.from_config(w.channel, p.instrument)
with open(sm.input.scales) as f:
    scales = json.load(f)
plan = patch_plan(sm.config)
null = read_patches(sm.input.null, expected=plan)
fit = read_patches(sm.input.fit, expected=plan)
inputs = fit_inputs(null, scales, channel, patch.pixel_rad)
print(f"{w.channel}: gaussian patches per zone {inputs.n_null}; fit columns {inputs.columns}")
for (zone, m), cov in sorted(inputs.covariance.items()):
    error = 1 / np.sqrt(inputs.design[m] @ np.linalg.solve(cov, inputs.design[m]))
    print(f"  {zone} K{m}: covariance condition number {np.linalg.cond(cov):.3g}, GLS error {error:.3g}")
patches = estimate_patches(fit, inputs)
patches.to_parquet(sm.output.patches, index=False)
summary, per_half = half_sky_summary(patches)
per_half.to_parquet(sm.output.half_skies, index=False)
print(summary.to_string())

design = design_against_sources(fit, inputs)
design.insert(0, "channel", w.channel)
design.to_csv(sm.output.design, index=False, float_format="%.6g")
print(f"design vs simulation: ratio {design.ratio.min():.4f} - {design.ratio.max():.4f}")
