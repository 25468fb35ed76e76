"""The statistics of a map's patches (the fit set's rows of the observed map; rule map_patches;
psng.sphere.maps.map_patch_rows)."""

from psng.flatsky import FlatPatch
from psng.io import log_to, write_table
from psng.sphere.maps import MAP_SCHEMA, MapEntry, map_patch_rows, map_provenance


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    table, nside = map_patch_rows(
        entry, sm.input.map, FlatPatch.from_config(p.patch), sm.input.scales, p.daubechies, sm.input.tiling, sm.input.keep
    )
    write_table(table, sm.output[0], map_provenance(dict(p.items()), entry, nside), schema=MAP_SCHEMA)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
