"""Figure 1: log10 hits in ecliptic coordinates (rule fig1; psng.sky.scanning.hits_figure)."""

import matplotlib

from psng.integrity import load_npy
from psng.io import log_to
from psng.sky.scanning import hits_figure


def main(snakemake):
    log_to(snakemake.log[0])
    matplotlib.use("Agg")
    hits_figure(load_npy(snakemake.input.hits, snakemake.input.digest), snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
