"""The channel's noise rms per pixel of a full-sky map from its own scan (rule sphere_noise)."""

from psng.io import log_to
from psng.sphere.jobs import noise_job


def main(snakemake):
    log_to(snakemake.log[0])
    w = snakemake.wildcards
    noise_job(snakemake.input.hits, snakemake.params.noise, w.channel, int(w.nside), snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
