"""The statistics of a map on the sphere: per filter column, its regions and its whole kept sky
(rule map_statistics; psng.sphere.map_jobs.map_job)."""

from psng.io import log_to
from psng.sphere.jobs import named_files
from psng.sphere.map_jobs import map_job
from psng.sphere.maps import MapEntry


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    map_job(MapEntry.from_config(sm.wildcards.map_name, p.entry), named_files(sm.input), p.beam, dict(p.items()), sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
