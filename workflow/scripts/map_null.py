"""Gaussian full skies processed like a map (its null): CMB at the map's nside with beam and
pixel window, noise per HEALPix pixel, the map's tiling, mask and projection (rule map_null;
psng.sphere.maps.simulate_null)."""

import numpy as np
import pandas as pd

from psng.flatsky import FlatPatch
from psng.io import log_to, write_table
from psng.sky.instrument import Channel
from psng.sky.spectra import read_cl
from psng.sphere.healpix import nside_of
from psng.sphere.maps import MAP_SCHEMA, MapEntry, map_provenance, null_observed_cl, null_rms, read_scales, simulate_null


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    channel = Channel.from_config(entry.channel, p.instrument)
    patch = FlatPatch.from_config(p.patch)
    realisations = entry.null_chunks[int(sm.wildcards.chunk)]
    keep = np.load(sm.input.keep)
    nside = nside_of(keep)
    rms = null_rms(entry, channel, nside, patch, sm.input.get("rms"), sm.input.get("hits"), p.low_zone_fraction)
    cl_obs = null_observed_cl(read_cl(sm.input.cl), channel.fwhm_arcmin, np.loadtxt(sm.input.window), nside)
    tiling = pd.read_parquet(sm.input.tiling)
    table = simulate_null(
        entry, channel, patch, read_scales(sm.input.scales), p.daubechies, tiling, keep, cl_obs, rms, p.seed, realisations, log=print
    )
    write_table(table, sm.output[0], map_provenance(dict(p.items()), entry, nside, realisations), schema=MAP_SCHEMA)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
