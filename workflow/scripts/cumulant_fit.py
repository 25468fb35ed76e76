"""The GLS cumulant fit of one channel (eqs 24-25): per-patch K3, K4 and their half-sky means,
and eq. 14's g^i, h^i against the simulated source maps (psng.analysis.cumulant_fit)."""

from psng.analysis.cumulant_fit import (
    design_against_sources,
    design_report,
    estimate_patches,
    fit_inputs,
    fit_inputs_report,
    half_sky_summary,
)
from psng.flatsky import FlatPatch
from psng.io import log_to, read_patches
from psng.outputs.common import save_table
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    p, w = snakemake.params, snakemake.wildcards
    channel = Channel.from_config(w.channel, p.instrument)
    pixel_rad = FlatPatch.from_config(p.patch).pixel_rad
    inputs = fit_inputs(read_patches(snakemake.input.null, expected=p.patch_plan), snakemake.input.scales, channel, pixel_rad)
    print(fit_inputs_report(w.channel, inputs))
    fit = read_patches(snakemake.input.fit, expected=p.patch_plan)
    patches = estimate_patches(fit, inputs)
    patches.to_parquet(snakemake.output.patches, index=False)
    summary, per_half = half_sky_summary(patches)
    per_half.to_parquet(snakemake.output.half_skies, index=False)
    print(summary.to_string())
    design = design_against_sources(fit, inputs)
    design.insert(0, "channel", w.channel)
    save_table(design, snakemake.output.design)
    print(design_report(design))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
