"""The section 3 tests on a map's regions, thresholds from its null, the combined statistic
trained on its training skies (gaussianity.csv; rule map_gaussianity; psng.sphere.map_jobs.gaussianity_job)."""

from psng.io import log_to
from psng.sphere.map_jobs import gaussianity_job
from psng.sphere.maps import MapEntry


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    gaussianity_job(entry, sm.input.rows, list(sm.input.null), p.significance, sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
