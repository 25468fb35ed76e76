"""The report's inline pages (rule report_pages): the tables, the checks, the optimal scales and
the summary as small self-contained HTML files (psng.outputs.report)."""

from psng.io import log_to
from psng.outputs.report import write_report_pages


def main(snakemake):
    log_to(snakemake.log[0])
    write_report_pages(dict(snakemake.input.items()), dict(snakemake.output.items()), snakemake.params.noise_model)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
