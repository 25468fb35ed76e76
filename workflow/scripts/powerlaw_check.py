"""Known answer: an exact power-law sky through the cumulant fit and eqs 32-34 (psng.analysis.recovery):
the rows of the channel's simulate_powerlaw jobs fitted with the gaussian set's C and D."""

from psng.analysis.cumulant_fit import fit_inputs
from psng.analysis.recovery import judge_powerlaw, recovery_report
from psng.flatsky import FlatPatch
from psng.io import log_to, read_patches
from psng.outputs.common import save_table
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    p, w = snakemake.params, snakemake.wildcards
    patch = FlatPatch.from_config(p.patch)
    channel = Channel.from_config(w.channel, p.instrument)
    null = read_patches(snakemake.input.null, expected=p.patch_plan)
    inputs = fit_inputs(null, snakemake.input.scales, channel, patch.pixel_rad)
    rows = read_patches(snakemake.input.rows)  # flux limits descending, zones high then low (the rule's order)
    check = p.check
    result = judge_powerlaw(
        rows, inputs, channel, patch, amplitude=check["amplitude"], alpha=check["alpha"], tolerance=check["tolerance_errors"]
    )
    print(recovery_report(result))
    save_table(result, snakemake.output[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
