"""Figure 2: power against flux limit, skewness and kurtosis, 70 and 100 GHz, for MHW1-3 and
the Daubechies wavelets (best band), with the paper's Table 1 as markers (psng.outputs.figure2)."""

import pandas as pd

from psng.io import log_to, save_figure
from psng.outputs.figure2 import figure2
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    fig = figure2(
        pd.read_parquet(snakemake.input.table),
        read_paper_table(snakemake.input.paper),
        p.instrument,
        list(p.channels),
        significance=p.tests["significance"],
        confidence=p.tests["confidence"],
    )
    save_figure(fig, snakemake.output)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
