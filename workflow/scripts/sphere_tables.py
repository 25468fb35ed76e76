"""Tables 1, 3 and 5 on the sphere from the full-sky Monte Carlo (rule sphere_tables)."""

from psng.io import log_to
from psng.outputs.common import save_table
from psng.sphere.jobs import tables_job


def main(snakemake):
    log_to(snakemake.log[0])
    tables = tables_job(dict(snakemake.input.items()), dict(snakemake.params.items()))
    save_table(tables["table1"], snakemake.output.table1)
    save_table(tables["table3"], snakemake.output.table3)
    save_table(tables["per_sky"], snakemake.output.per_sky)
    print(tables["table3"].to_string())


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
