"""Hit map of the scanning strategy (ecliptic HEALPix, RING)."""

import time

import numpy as np

from psng.outputs.io import log_to
from psng.sky.scanning import ScanStrategy, hit_map

log_to(snakemake.log[0])  # noqa: F821
cfg = dict(snakemake.params.scanning)  # noqa: F821
nside = cfg.pop("nside")
t0 = time.perf_counter()
hits = hit_map(ScanStrategy(**cfg), nside)
print(f"nside {nside}: {hits.sum():.3g} samples, mean {hits.mean():.1f} hits per pixel, min {hits.min():.0f}, max {hits.max():.0f}")
print(f"{time.perf_counter() - t0:.1f} s")
np.save(snakemake.output[0], hits)  # noqa: F821
