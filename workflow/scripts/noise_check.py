"""Unfiltered noise K4 per zone against the paper's Table 2 noise rows, with the pool's hits
per 3' pixel (rule noise_check; psng.analysis.validation.noise_check)."""

from psng.analysis.validation import NOISE_ROWS, noise_check
from psng.io import log_to, read_patches
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    rows = read_patches(sm.input.patches, expected=p.patch_plan, filters=NOISE_ROWS)
    result = noise_check(p.channels, p.instrument, sm.input.pools, rows, read_paper_table(sm.input.paper))
    print(result.to_string())
    result.to_csv(sm.output[0], index=False, float_format="%.6g")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
