"""The statistics of a map's patches (the fit set's rows of the observed map)."""

import json
import time

import numpy as np
import pandas as pd

from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, write_table
from psng.sphere.healpix import nside_of, read_map
from psng.sphere.maps import MAP_SCHEMA, MapEntry, map_rows

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
entry = MapEntry.from_config(sm.wildcards.map_name, sm.params.entry)
with open(sm.input.scales) as f:
    scales = json.load(f)
sky = read_map(sm.input.map, entry.units)
nside = nside_of(sky)
t0 = time.perf_counter()
table = map_rows(
    entry,
    sky,
    FlatPatch.from_config(sm.params.patch),
    scales,
    sm.params.daubechies,
    pd.read_parquet(sm.input.tiling),
    np.load(sm.input.keep),
)
print(f"{len(set(table.column('tile').to_pylist()))} patches of map {entry.name} (nside {nside}) in {time.perf_counter() - t0:.1f} s")
write_table(table, sm.output[0], dict(sm.params.items()) | {"map": entry.name, "nside": nside}, schema=MAP_SCHEMA)
