"""Source-only patches of one counts model and channel, cut at every reported flux limit: the
Monte Carlo that rules counts_check and table4 aggregate (psng.analysis.validation)."""

import json

import pyarrow as pa

from psng.analysis.validation import simulate_source_counts
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, write_table
from psng.sky.counts import from_json_dict
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
w, p = sm.wildcards, sm.params
channel = Channel.from_config(w.channel, p.instrument)
patch = FlatPatch.from_config(p.patch)
with open(sm.input.counts) as f:
    counts = from_json_dict(json.load(f))
rows = simulate_source_counts(counts, w.counts_model, channel, patch, p.seed, p.half_skies, p.patches_per_half_sky, p.flux_limits_jy)
print(f"{w.counts_model} {w.channel}: {rows.patch.nunique()} patches x {len(p.flux_limits_jy)} flux limits")
record = dict(sm.params.items()) | dict(counts_model=w.counts_model, channel=w.channel)
write_table(pa.Table.from_pandas(rows, preserve_index=False), sm.output[0], record, schema=None)
