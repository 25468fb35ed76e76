"""Table 1 explained: each MHW cell's power predicted from the filtered source cumulants, with our
K_ps and with the paper's Table 3 K_ps (psng.analysis.power_prediction)."""

import pandas as pd

from psng.analysis.power_prediction import PREDICTION_COLUMNS, PREDICTION_ROWS, explain_power, source_designs
from psng.io import log_to, read_patches
from psng.outputs.common import channels_of, save_table
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p, inp = snakemake.params, snakemake.input
    channels = channels_of(p.instrument)
    designs = source_designs(inp.scales, channels, p.pixel_arcmin)
    rows = read_patches(inp.power, expected=p.patch_plan, columns=PREDICTION_COLUMNS, filters=PREDICTION_ROWS)
    table = explain_power(
        pd.read_parquet(inp.table1),
        rows,
        designs,
        read_paper_table(inp.paper_table1),
        read_paper_table(inp.paper_table3),
        channels,
    )
    save_table(table, snakemake.output.csv, snakemake.output.parquet)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
