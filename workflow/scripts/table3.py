"""Table 3: the MHWF estimates of K3, K4 next to the source-only K3_ps, K4_ps and the paper
(psng.analysis.cumulant_fit.fit_bias, psng.outputs.table3)."""

import pandas as pd

from psng.io import log_to
from psng.outputs.common import print_fallbacks, read_all, read_by_channel, save_table, write_page
from psng.outputs.table3 import table3_frame, table3_markdown
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    per_half = read_by_channel(p.channels, snakemake.input.half_skies)
    print_fallbacks(p.models)
    table = table3_frame(per_half, read_paper_table(snakemake.input.paper), p.instrument, p.estimator, p.models)
    save_table(table, snakemake.output.csv, snakemake.output.parquet)
    design = read_all(snakemake.input.design, pd.read_csv)
    text = table3_markdown(table, design, estimator=p.estimator, models=p.models, half_sky_patches=p.half_sky_patches)
    write_page(snakemake.output.md, text)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
