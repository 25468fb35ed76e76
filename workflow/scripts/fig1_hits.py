"""Figure 1: log10 hits in ecliptic coordinates."""

import healpy as hp
import matplotlib
import numpy as np

from psng.outputs.io import log_to

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

log_to(snakemake.log[0])  # noqa: F821
hits = np.load(snakemake.input[0])  # noqa: F821
hp.mollview(np.log10(np.maximum(hits, 1)), title="log10 hits, simulated scan (ecliptic coordinates)", unit="log10 hits", cmap="viridis")
hp.graticule(dpar=30, dmer=60, alpha=0.4)
plt.savefig(snakemake.output[0], dpi=120, bbox_inches="tight")  # noqa: F821
