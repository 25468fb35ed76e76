"""`snakemake verify`: print one line per check and per failed cell of results/checks/verify.csv, and
fail the job if a cell failed (psng.analysis.verify)."""

import sys

import pandas as pd

from psng.analysis.verify import failures, report_lines


def main(snakemake):
    table = pd.read_csv(snakemake.input[0])
    text = "\n".join(report_lines(table))
    print(text, file=sys.stderr)
    with open(snakemake.log[0], "w") as log:
        print(text, file=log)
    if failures(table):
        raise SystemExit(f"verify: cells outside their tolerance ({snakemake.input[0]}; one line each above)")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
