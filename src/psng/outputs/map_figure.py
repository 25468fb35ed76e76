"""The figure of a user's map (rule map_figure): its regions on a Mollweide view, the tests' threshold marked.

The model: ``docs/models.md``, "A user's HEALPix map".
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from psng.sphere.regions import WHOLE_SKY

__all__ = ["map_figure"]


def map_figure(name: str, rows_file, gaussianity_file, path) -> None:
    """A map's regions on a Mollweide view, coloured by MHW2 kurtosis at R_opt.

    The regions above the null's threshold (:func:`psng.sphere.tables.gaussianity`) are marked; the kept sky
    outside the regions is grey.  Written to ``path`` (120 dpi).

    Parameters
    ----------
    name : str
        The map's name (``maps.<name>``).
    rows_file : str or pathlib.Path
        Its rows (rule map_statistics, Parquet).
    gaussianity_file : str or pathlib.Path
        Its tests (rule map_gaussianity, CSV).
    path : str or pathlib.Path
        The figure's file.
    """
    import healpy as hp
    import matplotlib.pyplot as plt

    rows = pd.read_parquet(rows_file, filters=[("filter", "==", "mhw2"), ("scale_offset_arcmin", "==", 0.0)])
    regions = rows[rows["region"] != WHOLE_SKY]
    tests = pd.read_csv(gaussianity_file)
    cut = float(tests[(tests["filter"] == "mhw2") & (tests.statistic == "kurtosis")].threshold.iloc[0])
    region_nside = int(rows["nside"].iloc[0]) // int(round(np.sqrt(regions["n_pixels"].iloc[0])))  # (nside / region_nside)^2 pixels
    view = np.full(12 * region_nside**2, hp.UNSEEN)
    view[regions["region"].to_numpy()] = regions["kurtosis"].to_numpy()
    hp.mollview(
        view, nest=True, title=f"map {name}: MHW2 kurtosis per region (null 95 % threshold {cut:.3f})", unit="kurtosis", cmap="viridis"
    )
    above = regions[regions["kurtosis"] > cut]
    lon, lat = hp.pix2ang(region_nside, above["region"].to_numpy(), nest=True, lonlat=True)
    hp.projscatter(lon, lat, lonlat=True, marker="x", color="red", s=40, label="above threshold")
    hp.graticule()
    plt.legend(loc="lower right")
    plt.savefig(path, dpi=120, bbox_inches="tight")
    plt.close("all")
    print(f"{len(regions)} regions, {len(above)} above the MHW2 kurtosis threshold {cut:.4g}")
