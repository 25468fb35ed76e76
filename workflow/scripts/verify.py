"""`snakemake verify`: print one line per check and per failed cell of results/checks/verify.csv (and of
verify_sphere.csv, verify_maps.csv where they are inputs), and fail the job if a cell failed (psng.analysis.verify)."""

import sys

import pandas as pd

from psng.analysis.verify import failures, report_lines
from psng.outputs.common import read_all


def main(snakemake):
    table = read_all(snakemake.input, pd.read_csv)
    text = "\n".join(report_lines(table))
    print(text, file=sys.stderr)
    with open(snakemake.log[0], "w") as log:
        print(text, file=log)
    if failures(table):
        raise SystemExit("verify: cells outside their tolerance (results/checks/verify*.csv; one line each above)")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
