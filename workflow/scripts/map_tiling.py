"""The tiling of a map's kept sky: patch centres, the fraction of each patch kept, and the
pixels analysed (|b| cut, the user's mask, the map's observed pixels)."""

import numpy as np

from psng.flatsky import FlatPatch
from psng.labels import ConfigError
from psng.outputs.io import log_to
from psng.sphere.healpix import nside_of, read_map
from psng.sphere.maps import MapEntry, tile_map

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
entry = MapEntry.from_config(sm.wildcards.map_name, sm.params.entry)
sky = read_map(sm.input.map)
tiling, keep = tile_map(entry, sky, read_map(sm.input.mask) if entry.mask else None, FlatPatch.from_config(sm.params.patch))
used = int(tiling.used.sum())
print(f"map {entry.name}: nside {nside_of(sky)}, {keep.mean():.4f} of the sky kept")
print(
    f"{len(tiling)} tiles at |b| >= {entry.b_min_deg}, {used} used, {len(tiling) - used} dropped (over {entry.max_masked_fraction} masked)"
)
if used < 2:
    raise ConfigError(
        f"config key 'maps.{entry.name}.max_masked_fraction': {entry.max_masked_fraction}: only {used} of {len(tiling)} patches "
        "have so few masked pixels (check the mask, b_min_deg, or raise max_masked_fraction)"
    )
tiling.to_parquet(sm.output.tiling, index=False)
np.save(sm.output.keep, keep)
