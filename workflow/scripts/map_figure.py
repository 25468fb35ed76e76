"""A map's regions on a Mollweide view, coloured by MHW2 kurtosis, those above the null's
threshold marked (rule map_figure; psng.outputs.map_figure.map_figure)."""

import matplotlib

from psng.io import log_to
from psng.outputs.map_figure import map_figure


def main(snakemake):
    log_to(snakemake.log[0])
    matplotlib.use("Agg")
    sm = snakemake
    map_figure(sm.wildcards.map_name, sm.input.rows, sm.input.gaussianity, sm.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
