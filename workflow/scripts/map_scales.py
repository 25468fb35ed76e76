"""The optimal scales of MHW1-3 on the sphere for a map: its beam, window and noise (eqs 6-7;
rule map_scales; psng.sphere.map_jobs.scales_job)."""

from psng.io import log_to
from psng.sphere.jobs import named_files
from psng.sphere.map_jobs import scales_job
from psng.sphere.maps import MapEntry


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    scales_job(MapEntry.from_config(sm.wildcards.map_name, p.entry), named_files(sm.input), p.beam, p.noise, sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
