"""Hit map of the scanning strategy (ecliptic HEALPix, RING; rule hit_map), with a JSON file of
the job's configuration and the map's SHA-256 beside it (psng.integrity.save_npy)."""

from psng.integrity import job_identity, save_npy
from psng.io import log_to
from psng.sky.scanning import coarse_hit_map


def main(snakemake):
    log_to(snakemake.log[0])
    p, out = snakemake.params, snakemake.output
    save_npy(out.hits, out.digest, job_identity(p), coarse_hit_map(p.scanning))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
