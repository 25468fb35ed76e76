"""The source cumulants K3, K4 of a map (eqs 24-25) and its counts' alpha, A (eqs 32-34)."""

import json

import pandas as pd

from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.instrument import Channel
from psng.sphere.maps import MapEntry, effective_channel, fit_cumulants, read_null

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
patch = FlatPatch.from_config(p.patch)
channel = effective_channel(Channel.from_config(entry.channel, p.instrument), p.nside)
print(f"eq. 14 design with the effective beam FWHM {channel.fwhm_arcmin:.3f}' (nside {p.nside})")
with open(sm.input.scales) as f:
    scales = json.load(f)
on_map = pd.read_parquet(sm.input.patches)
null = read_null(sm.input.null, entry)
table = fit_cumulants(on_map, null, scales, channel, patch, entry.flux_limit_jy)
table.insert(0, "map", entry.name)
print(table.to_string())
table.to_csv(sm.output[0], index=False, float_format="%.6g")
