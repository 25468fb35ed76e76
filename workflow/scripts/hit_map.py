"""Hit map of the scanning strategy (ecliptic HEALPix, RING; rule hit_map)."""

import numpy as np

from psng.io import log_to
from psng.sky.scanning import coarse_hit_map


def main(snakemake):
    log_to(snakemake.log[0])
    np.save(snakemake.output[0], coarse_hit_map(snakemake.params.scanning))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
