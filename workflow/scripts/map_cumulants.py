"""The source cumulants K3, K4 of a map (eqs 24-25) and its counts' alpha, A (eqs 32-34; rule
map_cumulants; psng.sphere.maps.map_cumulants)."""

import pandas as pd

from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.sky.instrument import Channel
from psng.sphere.maps import MapEntry, map_cumulants, read_null, read_scales


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    channel = Channel.from_config(entry.channel, p.instrument)
    on_map = pd.read_parquet(sm.input.patches)
    null = read_null(sm.input.null, entry)
    table = map_cumulants(entry, on_map, null, read_scales(sm.input.scales), channel, FlatPatch.from_config(p.patch), p.nside)
    print(table.to_string())
    table.to_csv(sm.output[0], index=False, float_format="%.6g")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
