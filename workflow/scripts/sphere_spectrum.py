"""Lensed TT C_l from CAMB to 3 nside - 1 for the full-sky Monte Carlo (rule sphere_spectrum)."""

from psng.io import log_to
from psng.sky.spectra import write_cl
from psng.sphere.jobs import sphere_spectrum


def main(snakemake):
    log_to(snakemake.log[0])
    cl, header = sphere_spectrum(snakemake.params.cosmology, int(snakemake.wildcards.nside))
    write_cl(snakemake.output[0], cl, header=header)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
