"""The paper_table2 foreground calibration of one channel (psng.sky.foreground_calibration):
contrast and amplitude factor fitted to the paper's Table 2 foreground K3, K4 after the beam."""

import json

from psng.config.models import region_fields_of
from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.sky.foreground_calibration import channel_calibration
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    patch = FlatPatch.from_config(p.patch)
    channel = Channel.from_config(sm.wildcards.channel, p.beam)
    record = channel_calibration(region_fields_of(p.sky, patch, p.seed), channel, patch, sm.input.target, p.calibration)
    with open(sm.output[0], "w") as f:
        json.dump(record, f, indent=1)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
