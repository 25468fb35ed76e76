"""Optimal scales of MHW1-3 for one channel (maximum of the amplification, eqs 6-7; rule
optimal_scales; psng.config.models.scales_record)."""

import json

from psng.config.models import scales_record
from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.sky.spectra import read_cl


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    result = scales_record(FlatPatch.from_config(p.patch), read_cl(snakemake.input.cl), snakemake.wildcards.channel, p.instrument, p.scales)
    print(json.dumps(result, indent=2))
    with open(snakemake.output[0], "w") as f:
        json.dump(result, f, indent=2)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
