"""Table 2: K3 and K4 of each simulated component, mean and rms over the half skies, beside the
paper's (psng.analysis.cumulant_fit.component_cumulants, psng.outputs.table2)."""

from psng.analysis.cumulant_fit import COMPONENT_COLUMNS, COMPONENT_ROWS
from psng.io import log_to, read_patches
from psng.outputs.common import save_table, write_page
from psng.outputs.table2 import table2_frame, table2_markdown
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    rows = read_patches(snakemake.input.fit, expected=p.patch_plan, columns=list(COMPONENT_COLUMNS), filters=COMPONENT_ROWS)
    table = table2_frame(rows, read_paper_table(snakemake.input.paper), p.instrument, p.flux_limits_jy)
    save_table(table, snakemake.output.csv, snakemake.output.parquet)
    write_page(snakemake.output.md, table2_markdown(table))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
