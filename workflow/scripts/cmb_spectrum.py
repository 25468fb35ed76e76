"""Lensed TT C_l from CAMB, to the corner of the patch's Fourier grid."""

import math
import time

from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.spectra import camb_lensed_tt, write_cl

log_to(snakemake.log[0])  # noqa: F821
params = snakemake.params  # noqa: F821
patch = FlatPatch.from_config(params.patch)
lmax = math.ceil(patch.ell_max) + 10
t0 = time.perf_counter()
cl = camb_lensed_tt(params.cosmology, lmax)
print(f"CAMB lensed TT to l = {lmax} in {time.perf_counter() - t0:.1f} s; cosmology {params.cosmology}")
write_cl(snakemake.output[0], cl, header=f"lensed TT C_l, (Delta T / T)^2, CAMB; cosmology {params.cosmology}")  # noqa: F821
