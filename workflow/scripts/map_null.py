"""Gaussian full skies processed like a map (its null): CMB at the map's nside with beam and
pixel window, noise per HEALPix pixel, the map's tiling, mask and projection."""

import json

import numpy as np
import pandas as pd

from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, write_table
from psng.sky.instrument import Channel
from psng.sky.spectra import read_cl
from psng.sphere.healpix import nside_of, read_map, zone_rms_map
from psng.sphere.maps import MAP_SCHEMA, MapEntry, null_observed_cl, simulate_null

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
channel = Channel.from_config(entry.channel, p.instrument)
patch = FlatPatch.from_config(p.patch)
realisations = entry.null_chunks[int(sm.wildcards.chunk)]
with open(sm.input.scales) as f:
    scales = json.load(f)
keep = np.load(sm.input.keep)
nside = nside_of(keep)
if entry.rms:
    rms = np.nan_to_num(read_map(sm.input.rms, entry.units), nan=0.0)
    print(f"noise: the rms map {entry.rms}")
else:
    rms = zone_rms_map(np.load(sm.input.hits), p.low_zone_fraction, channel.noise_rms, nside, patch.pixel_arcmin)
    print(f"noise: the {channel.name} zones, rms per HEALPix pixel {np.unique(rms)}")
cl_obs = null_observed_cl(read_cl(sm.input.cl), channel.fwhm_arcmin, np.loadtxt(sm.input.window), nside)
table = simulate_null(
    entry, channel, patch, scales, p.daubechies, pd.read_parquet(sm.input.tiling), keep, cl_obs, rms, p.seed, realisations, log=print
)
write_table(
    table, sm.output[0], dict(p.items()) | {"map": entry.name, "nside": nside, "realisations": list(realisations)}, schema=MAP_SCHEMA
)
