"""Table 1: the power of the skewness and kurtosis tests (tidy CSV and Parquet, and a
paper-layout Markdown with the paper's values beside ours; psng.outputs.table1)."""

from psng.analysis.power_table import TEST_COLUMNS, TEST_ROWS, headline, power_table
from psng.io import log_to, read_patches
from psng.outputs.common import print_fallbacks, save_table, write_page
from psng.outputs.table1 import daubechies_bands, table1_frame, table1_markdown
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    tests = p.tests
    read = dict(expected=p.patch_plan, columns=list(TEST_COLUMNS), filters=TEST_ROWS)
    table = power_table(
        read_patches(snakemake.input.null, **read),
        read_patches(snakemake.input.power, **read),
        read_patches(snakemake.input.fit, **read) if snakemake.input.fit else None,
        significance=tests["significance"],
        per_zone=tests["per_zone_thresholds"],
        confidence=tests["confidence"],
        interval=tests["interval"],
        half_sky_patches=p.half_sky_patches,
        half_sky_rule=tests["half_sky_rule"],
        detection_probability=tests["half_sky_detection_probability"],
    )
    head = table1_frame(headline(table), p.models)
    print_fallbacks(p.models)
    save_table(head, snakemake.output.csv, snakemake.output.parquet)
    save_table(daubechies_bands(table), snakemake.output.bands)
    text = table1_markdown(
        head,
        read_paper_table(snakemake.input.paper),
        p.instrument,
        tests=tests,
        half_sky_patches=p.half_sky_patches,
        null_zones=p.null_zones,
        models=p.models,
    )
    write_page(snakemake.output.md, text)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
