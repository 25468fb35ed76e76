"""Every counts model against eqs 27 and 29 and the paper's K3_ps, K4_ps (Tables 3 and 4), from
the source-only patches of rule simulate_source_counts (rule counts_check;
psng.analysis.validation.counts_check)."""

import pandas as pd

from psng.analysis.validation import counts_check
from psng.flatsky import FlatPatch
from psng.io import log_to


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    result = counts_check(
        p.channels,
        p.instrument,
        p.pairs,
        sm.input.models,
        sm.input.source_counts,
        sm.input.table3,
        sm.input.table4,
        FlatPatch.from_config(p.patch),
        p.flux_limits_jy,
    )
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(result)
    result.to_csv(sm.output[0], index=False, float_format="%.6g")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
