"""Gaussian full skies processed like a map (its null), each with its training sky (+ sources of
the channel's counts model below the map's flux limit) (rule map_null; psng.sphere.map_jobs.null_job)."""

from psng.io import log_to
from psng.sphere.jobs import named_files
from psng.sphere.map_jobs import null_job
from psng.sphere.maps import MapEntry


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    null_job(entry, named_files(sm.input), p.beam, p.noise, dict(p.items()), p.realisations, sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
