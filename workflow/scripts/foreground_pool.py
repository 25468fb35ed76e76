"""The Galactic-foreground region maps of one channel (psng.sky.foregrounds): the literature
model as configured, or (paper_table2) with the channel's calibrated contrast and amplitude
(psng.sky.foreground_calibration.model_pool); with the channel, the job's configuration and every
array's SHA-256 (psng.integrity)."""

from psng.config.models import region_fields_of
from psng.flatsky import FlatPatch
from psng.integrity import job_identity
from psng.io import log_to
from psng.sky.foreground_calibration import model_pool


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    fields = region_fields_of(p.sky, FlatPatch.from_config(p.patch), p.seed)
    pool = model_pool(fields, p.frequency_ghz, p.model, snakemake.input.calibration)
    pool.save(snakemake.output[0], job_identity(p, channel=snakemake.wildcards.channel))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
