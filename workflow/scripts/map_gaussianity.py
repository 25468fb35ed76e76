"""The section 3 tests on a map's patches, thresholds from its null (gaussianity.csv)."""

import pandas as pd

from psng.analysis.power_table import TEST_COLUMNS
from psng.config.plan import patch_plan
from psng.outputs.io import log_to, read_patches
from psng.sphere.maps import MapEntry, gaussianity, read_null, train_combined

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
entry = MapEntry.from_config(sm.wildcards.map_name, sm.params.entry)
cols = [*TEST_COLUMNS, "flux_limit_jy"]  # the flux limit: the fit-set case the combined statistic is trained on
on_map = pd.read_parquet(sm.input.patches, columns=cols)
null = read_null(sm.input.null, entry, columns=cols)
flat = {
    name: read_patches(files, expected=patch_plan(sm.config), columns=cols, filters=[("component", "==", "total")])
    for name, files in (("null", sm.input.flat_null), ("fit", sm.input.flat_fit))
}
fisher, trained_at = train_combined(flat["null"], flat["fit"], entry.flux_limit_jy)
table = gaussianity(on_map, null, sm.params.significance, (fisher, trained_at))
table.insert(0, "map", entry.name)
print(table.to_string())
table.to_csv(sm.output[0], index=False, float_format="%.6g")
