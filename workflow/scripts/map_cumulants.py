"""The source cumulants K3, K4 of a map from its whole kept sky (eqs 24-25) and its counts'
alpha, A (eqs 32-34) (cumulants.csv; rule map_cumulants; psng.sphere.map_jobs.cumulants_job)."""

from psng.io import log_to
from psng.sphere.jobs import named_files
from psng.sphere.map_jobs import cumulants_job
from psng.sphere.maps import MapEntry


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    cumulants_job(entry, named_files(sm.input), list(sm.input.null), p.beam, p.pixel_arcmin, sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
