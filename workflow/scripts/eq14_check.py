"""Source-only cumulants of the fit set against eqs 13, 14, 27 and 29."""

import json

import pandas as pd

from psng.analysis.validation import source_cumulant_check
from psng.config.plan import patch_plan
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, read_patches
from psng.sky import counts as counts_models
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
patch = FlatPatch.from_config(sm.params.patch)
rows = read_patches(sm.input.patches, expected=patch_plan(sm.config), filters=[("component", "==", "sources")])
tables = []
for name, counts_file in zip(sm.params.channels, sm.input.counts, strict=True):
    channel = Channel.from_config(name, sm.params.instrument[name])
    with open(counts_file) as f:
        counts = counts_models.from_json_dict(json.load(f))
    tables.append(source_cumulant_check(rows[rows.channel == name], channel, counts, patch))
result = pd.concat(tables, ignore_index=True)
with pd.option_context("display.width", 200, "display.max_rows", 500):
    print(result)
result.to_csv(sm.output[0], index=False, float_format="%.6g")
