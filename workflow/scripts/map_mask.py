"""The kept pixels of a map: |b| >= b_min, the mask > 1/2, observed; its regions logged (rule
map_mask; psng.sphere.map_jobs.mask_job)."""

from psng.io import log_to
from psng.sphere.jobs import named_files
from psng.sphere.map_jobs import mask_job
from psng.sphere.maps import MapEntry


def main(snakemake):
    log_to(snakemake.log[0])
    sm = snakemake
    files = named_files(sm.input)
    mask_job(MapEntry.from_config(sm.wildcards.map_name, sm.params.entry), files["map"], files.get("mask"), sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
