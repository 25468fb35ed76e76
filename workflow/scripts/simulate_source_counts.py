"""Source-only patches of one counts model and channel, cut at every reported flux limit: the
Monte Carlo that rules counts_check and table4 aggregate (psng.analysis.validation)."""

import json

import pyarrow as pa

from psng.analysis.validation import simulate_source_counts
from psng.flatsky import FlatPatch
from psng.io import log_to, write_table
from psng.simulation.jobs import job_record
from psng.sky.counts import from_json_dict
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    w, p = snakemake.wildcards, snakemake.params
    channel = Channel.from_config(w.channel, p.instrument)
    patch = FlatPatch.from_config(p.patch)
    with open(snakemake.input.counts) as f:
        counts = from_json_dict(json.load(f))
    rows = simulate_source_counts(counts, w.counts_model, channel, patch, p.seed, p.half_skies, p.patches_per_half_sky, p.flux_limits_jy)
    print(f"{w.counts_model} {w.channel}: {rows.patch.nunique()} patches x {len(p.flux_limits_jy)} flux limits")
    record = job_record(p, counts_model=w.counts_model, channel=w.channel)
    write_table(pa.Table.from_pandas(rows, preserve_index=False), snakemake.output[0], record, schema=None)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
