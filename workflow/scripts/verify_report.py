"""results/checks/verify.csv: every check's cells against their tolerance (psng.analysis.verify)."""

import pandas as pd

from psng.analysis.verify import verify_table
from psng.io import log_to
from psng.outputs.common import read_all, save_table


def main(snakemake):
    log_to(snakemake.log[0])
    p, inp = snakemake.params, snakemake.input
    table = verify_table(
        recovery=read_all(inp.recovery, pd.read_csv),
        counts=pd.read_csv(inp.counts),
        eq14=pd.read_csv(inp.eq14),
        noise=pd.read_csv(inp.noise[0]) if inp.noise else None,
        foregrounds=pd.read_csv(inp.foregrounds[0]) if inp.foregrounds else None,
        known_answer_tolerance=p.known_answer_tolerance,
        tolerance=p.tolerance,
    )
    save_table(table, snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
