"""Figure 3: the power laws fitted at one flux limit (reporting.fit_flux_limit_jy; the paper's:
1 Jy), from the MHWF estimates and from the source-only cumulants, 0.1-1 Jy, against the
paper's counts (reporting.fig3_counts_model: De Zotti) and against the counts the run simulated
(psng.outputs.figure3)."""

import pandas as pd

from psng.io import log_to, save_figure
from psng.outputs.figure3 import figure3


def main(snakemake):
    log_to(snakemake.log[0])
    p, i = snakemake.params, snakemake.input
    fig = figure3(
        pd.read_parquet(i.table5),
        dict(zip(p.channels, i.reference, strict=True)),
        dict(zip(p.channels, i.simulated, strict=True)),
        flux_limit_jy=p.flux_limit_jy,
        estimator=p.estimator,
    )
    save_figure(fig, snakemake.output)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
