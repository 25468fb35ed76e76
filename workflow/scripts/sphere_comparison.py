"""The flat-vs-sphere section of results/sphere/summary.md (rule sphere_comparison; psng.outputs.sphere.comparison_job)."""

from psng.io import log_to
from psng.outputs.common import write_page
from psng.outputs.sphere import comparison_job


def main(snakemake):
    log_to(snakemake.log[0])
    write_page(snakemake.output[0], comparison_job(dict(snakemake.input.items()), dict(snakemake.params.items())))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
