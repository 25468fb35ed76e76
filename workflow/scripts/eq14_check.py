"""Source-only cumulants of the fit set against eqs 13, 14, 27 and 29 (rule eq14_check;
psng.analysis.validation.source_cumulant_checks)."""

import pandas as pd

from psng.analysis.validation import SOURCE_ROWS, source_cumulant_checks
from psng.flatsky import FlatPatch
from psng.io import log_to, read_patches


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    rows = read_patches(sm.input.patches, expected=p.patch_plan, filters=SOURCE_ROWS)
    result = source_cumulant_checks(rows, p.channels, p.instrument, sm.input.counts, FlatPatch.from_config(p.patch))
    with pd.option_context("display.width", 200, "display.max_rows", 500):
        print(result)
    result.to_csv(sm.output[0], index=False, float_format="%.6g")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
