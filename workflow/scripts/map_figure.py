"""A map's kept patches on a Mollweide view, coloured by MHW2 kurtosis, those above the null's
threshold marked."""

import matplotlib

matplotlib.use("Agg")
import healpy as hp  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from psng.flatsky import FlatPatch  # noqa: E402
from psng.outputs.io import log_to  # noqa: E402
from psng.sphere.healpix import tile_pixels  # noqa: E402

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
name = sm.wildcards.map_name
patch = FlatPatch.from_config(sm.params.patch)
rows = pd.read_parquet(sm.input.patches, filters=[("filter", "==", "mhw2"), ("scale_offset_arcmin", "==", 0.0)])
tests = pd.read_csv(sm.input.gaussianity)
cut = float(tests[(tests["filter"] == "mhw2") & (tests.statistic == "kurtosis")].threshold.iloc[0])
nside = 128
view = np.full(hp.nside2npix(nside), hp.UNSEEN)
pixels = tile_pixels(rows.lon_deg, rows.lat_deg, patch, nside)
for pix, value in zip(pixels, rows["kurtosis"], strict=True):
    view[np.unique(pix)] = value
hp.mollview(view, title=f"map {name}: MHW2 kurtosis per patch (null 95 % threshold {cut:.3f})", unit="kurtosis", cmap="viridis")
above = rows[rows["kurtosis"] > cut]
hp.projscatter(above.lon_deg.to_numpy(), above.lat_deg.to_numpy(), lonlat=True, marker="x", color="red", s=30, label="above threshold")
hp.graticule()
plt.legend(loc="lower right")
plt.savefig(sm.output[0], dpi=120, bbox_inches="tight")
print(f"{len(rows)} patches, {len(above)} above the MHW2 kurtosis threshold {cut:.4g}")
