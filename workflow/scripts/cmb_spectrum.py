"""Lensed TT C_l from CAMB, to the corner of the patch's Fourier grid (rule cmb_spectrum)."""

from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.sky.spectra import patch_spectrum, write_cl


def main(snakemake):
    log_to(snakemake.log[0])
    params = snakemake.params
    cl, header = patch_spectrum(FlatPatch.from_config(params.patch), params.cosmology)
    write_cl(snakemake.output[0], cl, header=header)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
