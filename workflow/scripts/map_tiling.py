"""The tiling of a map's kept sky: patch centres, the fraction of each patch kept, and the
pixels analysed (|b| cut, the user's mask, the map's observed pixels; rule map_tiling;
psng.sphere.maps.tile_map_files)."""

import numpy as np

from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.sphere.maps import MapEntry, tile_map_files


def main(snakemake):
    log_to(snakemake.log[0])
    sm = snakemake
    entry = MapEntry.from_config(sm.wildcards.map_name, sm.params.entry)
    tiling, keep = tile_map_files(entry, sm.input.map, sm.input.get("mask"), FlatPatch.from_config(sm.params.patch))
    tiling.to_parquet(sm.output.tiling, index=False)
    np.save(sm.output.keep, keep)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
