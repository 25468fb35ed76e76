"""Build one counts model for one channel and save its nodes (and fit quality) as JSON (rule
counts_model; psng.config.models.counts_model_record)."""

import json

from psng.config.models import counts_model_record
from psng.flatsky import FlatPatch
from psng.io import log_to


def main(snakemake):
    log_to(snakemake.log[0])
    p, w = snakemake.params, snakemake.wildcards
    record = counts_model_record(p.spec, w.counts_model, w.channel, p.frequency_ghz, FlatPatch.from_config(p.patch), p.flux_range)
    with open(snakemake.output[0], "w") as f:
        json.dump(record, f, indent=1)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
