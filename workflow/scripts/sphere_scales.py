"""Optimal scales of MHW1-3 on the sphere for a channel's map (eqs 6-7; rule sphere_scales)."""

from psng.io import log_to
from psng.sphere.jobs import named_files, scales_job


def main(snakemake):
    log_to(snakemake.log[0])
    w, p = snakemake.wildcards, snakemake.params
    scales_job(named_files(snakemake.input), p.beam, w.channel, int(w.nside), p.noise, snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
