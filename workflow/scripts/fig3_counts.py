"""Figure 3: each channel's counts model against the power laws fitted at one flux limit
(reporting.fit_flux_limit_jy; the paper's: 1 Jy), from the MHWF estimates and from the
source-only cumulants, 0.01-1 Jy (psng.outputs.tables.figure3)."""

import pandas as pd

from psng.io import log_to, save_figure
from psng.outputs.tables import figure3


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    fig = figure3(
        pd.read_parquet(snakemake.input.table5),
        dict(zip(p.channels, snakemake.input.counts, strict=True)),
        p.models,
        flux_limit_jy=p.flux_limit_jy,
        estimator=p.estimator,
    )
    save_figure(fig, snakemake.output)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
