"""The section 3 tests on a map's patches, thresholds from its null (gaussianity.csv; rule
map_gaussianity; psng.sphere.maps.map_gaussianity)."""

import pandas as pd

from psng.io import log_to, read_patches
from psng.sphere.maps import GAUSSIANITY_COLUMNS, TOTAL_ROWS, MapEntry, map_gaussianity, read_null


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    entry = MapEntry.from_config(sm.wildcards.map_name, p.entry)
    cols = GAUSSIANITY_COLUMNS
    on_map = pd.read_parquet(sm.input.patches, columns=cols)
    null = read_null(sm.input.null, entry, columns=cols)
    flat_null = read_patches(sm.input.flat_null, expected=p.patch_plan, columns=cols, filters=TOTAL_ROWS)
    flat_fit = read_patches(sm.input.flat_fit, expected=p.patch_plan, columns=cols, filters=TOTAL_ROWS)
    table = map_gaussianity(entry, on_map, null, flat_null, flat_fit, p.significance)
    print(table.to_string())
    table.to_csv(sm.output[0], index=False, float_format="%.6g")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
