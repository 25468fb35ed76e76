"""One full sky of one channel, every case (rule sphere_sky; psng.sphere.montecarlo)."""

from psng.io import log_to
from psng.sphere.jobs import named_files, sky_job


def main(snakemake):
    log_to(snakemake.log[0])
    w = snakemake.wildcards
    sky_job(
        named_files(snakemake.input), dict(snakemake.params.items(), channel=w.channel, nside=int(w.nside)), int(w.sky), snakemake.output[0]
    )


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
