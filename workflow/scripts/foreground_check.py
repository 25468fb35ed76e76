"""Galactic-foreground K3 and K4 after the beam against the paper's Table 2 foreground rows
(for model paper_table2 the pool expectation is fitted to them: K4 and |K3|, not the sign).

Two estimates per channel (psng.sky.foreground_calibration.pool_check): the expectation over
patches from the pool itself (each region map convolved with the beam, weighted by its
probability), and the fit set's foreground rows (mean over the patches of each half sky; mean
and rms over the half skies, as in Table 2).
"""

from psng.flatsky import FlatPatch
from psng.io import log_to, read_patches
from psng.paper import read_paper_table
from psng.sky.foreground_calibration import FOREGROUND_ROWS, foreground_check


def main(snakemake):
    log_to(snakemake.log[0])
    sm, p = snakemake, snakemake.params
    rows = read_patches(sm.input.patches, expected=p.patch_plan, filters=FOREGROUND_ROWS)
    paper = read_paper_table(sm.input.paper)
    result = foreground_check(p.channels, p.instrument, p.models, sm.input.pools, rows, paper, FlatPatch.from_config(p.patch))
    print(result.to_string())
    result.to_csv(sm.output[0], index=False, float_format="%.6g")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
