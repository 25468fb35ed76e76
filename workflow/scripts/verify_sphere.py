"""results/checks/verify_sphere.csv: the sphere's known-answer cells against their tolerance (psng.analysis.verify)."""

import pandas as pd

from psng.analysis.verify import verify_sphere
from psng.io import log_to
from psng.outputs.common import save_table


def main(snakemake):
    log_to(snakemake.log[0])
    table = verify_sphere(pd.read_csv(snakemake.input[0]), snakemake.params.tolerance)
    save_table(table, snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
