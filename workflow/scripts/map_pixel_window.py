"""The HEALPix pixel window of one nside, from the pixelisation (rule pixel_window;
psng.sphere.windows.pixel_window_record)."""

import numpy as np

from psng.io import log_to
from psng.sphere.windows import pixel_window_record


def main(snakemake):
    log_to(snakemake.log[0])
    window, header = pixel_window_record(int(snakemake.wildcards.nside))
    np.savetxt(snakemake.output[0], window, header=header)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
