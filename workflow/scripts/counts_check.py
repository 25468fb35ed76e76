"""Every counts model against eqs 27 and 29 and the paper's K3_ps, K4_ps (Tables 3 and 4), from
the source-only patches of rule simulate_source_counts."""

import json

import pandas as pd

from psng.analysis.validation import counts_model_check
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.counts import from_json_dict
from psng.sky.counts_calibration import read_paper_cumulants
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
patch = FlatPatch.from_config(p.patch)

# the files, in the order of the rule's inputs: (model, channel) pairs, model-major; a channel
# has only the models that cover it (a cumulant_fit model needs the paper's rows at its frequency)
keys = [tuple(pair) for pair in p.pairs]
model_files = dict(zip(keys, sm.input.models, strict=True))
sim_files = dict(zip(keys, sm.input.source_counts, strict=True))
tables = []
for name in p.channels:
    channel = Channel.from_config(name, p.instrument[name])
    names = [model for model, ch in keys if ch == name]
    models = {}
    for model in names:
        with open(model_files[model, name]) as f:
            models[model] = from_json_dict(json.load(f))
    sims = pd.concat([pd.read_parquet(sim_files[model, name]) for model in names], ignore_index=True)
    paper = {  # no paper value (NaN) at a frequency the paper did not simulate
        "paper_table3": read_paper_cumulants(sm.input.paper[0], channel.frequency_ghz, missing_ok=True),
        "paper_table4": read_paper_cumulants(sm.input.paper[1], channel.frequency_ghz, missing_ok=True),
    }
    print(f"{name}: counts models {names}" + ("" if len(paper["paper_table3"]) else "; no paper value at this frequency"))
    tables.append(counts_model_check(sims, models, channel, patch, p.flux_limits_jy, paper))
result = pd.concat(tables, ignore_index=True)
with pd.option_context("display.width", 250, "display.max_columns", 30):
    print(result)
result.to_csv(sm.output[0], index=False, float_format="%.6g")
