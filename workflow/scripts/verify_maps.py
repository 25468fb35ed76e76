"""results/checks/verify_maps.csv: the map chain's known-answer cells against their tolerance (psng.analysis.verify)."""

import pandas as pd

from psng.analysis.verify import verify_maps
from psng.io import log_to
from psng.outputs.common import read_all, save_table


def main(snakemake):
    log_to(snakemake.log[0])
    table = verify_maps(read_all(snakemake.input, pd.read_csv), snakemake.params.tolerance)
    save_table(table, snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
