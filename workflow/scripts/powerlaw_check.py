"""Known answer: an exact power-law sky through the cumulant fit and eqs 32-34 (psng.analysis.recovery):
the rows of the channel's simulate_powerlaw jobs fitted with the gaussian set's C and D."""

import json

import pandas as pd

from psng.analysis.cumulant_fit import fit_inputs
from psng.analysis.recovery import judge_powerlaw
from psng.config.plan import patch_plan
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, read_patches
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p, w = sm.params, sm.wildcards
patch = FlatPatch.from_config(p.patch)
channel = Channel.from_config(w.channel, p.instrument)
with open(sm.input.scales) as f:
    scales = json.load(f)
inputs = fit_inputs(read_patches(sm.input.null, expected=patch_plan(sm.config)), scales, channel, patch.pixel_rad)
rows = read_patches(sm.input.rows)  # flux limits descending, zones high then low (the rule's order)
check = p.check
result = judge_powerlaw(
    rows, inputs, channel, patch, amplitude=check["amplitude"], alpha=check["alpha"], tolerance=check["tolerance_errors"]
)
with pd.option_context("display.width", 200):
    print(result.to_string())
result.to_csv(sm.output[0], index=False, float_format="%.6g")
