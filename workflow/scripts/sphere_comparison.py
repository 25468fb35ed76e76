"""The flat-vs-sphere section of results/summary.md (rule sphere_comparison; psng.outputs.sphere)."""

import pandas as pd

from psng.io import log_to
from psng.outputs.sphere import comparison_section
from psng.outputs.tables import write_page


def main(snakemake):
    log_to(snakemake.log[0])
    inp, p = snakemake.input, snakemake.params
    text = comparison_section(
        pd.read_csv(inp.sphere_table1),
        pd.read_csv(inp.sphere_table3),
        pd.read_csv(inp.table1),
        pd.read_csv(inp.table3),
        pd.read_csv(inp.table5),
        p.sphere,
        p.estimator,
    )
    write_page(snakemake.output[0], text)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
