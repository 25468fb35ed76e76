"""The HEALPix pixel window of one nside, from the pixelisation (psng.sphere.healpix.pixel_window)."""

import time

import numpy as np

from psng.outputs.io import log_to
from psng.sphere.healpix import pixel_window

log_to(snakemake.log[0])  # noqa: F821
nside = int(snakemake.wildcards.nside)  # noqa: F821
t0 = time.perf_counter()
window = pixel_window(nside)
print(f"pixel window of nside {nside}, l = 0..{window.size - 1}, in {time.perf_counter() - t0:.1f} s")
print(f"w_l at l = nside, 2 nside, 3 nside - 1: {window[nside]:.6f} {window[2 * nside]:.6f} {window[-1]:.6f}")
header = f"HEALPix pixel window w_l, nside {nside}, l = 0..{window.size - 1} (psng.sphere.healpix.pixel_window)"
np.savetxt(snakemake.output[0], window, header=header)  # noqa: F821
