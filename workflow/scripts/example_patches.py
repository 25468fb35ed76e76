"""One example patch per channel: each component as observed, the total, and the total after MHW2
(psng.simulation.examples)."""

from psng.flatsky import FlatPatch
from psng.io import log_to, save_figure
from psng.simulation.examples import example_patches_figure, example_skies


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    patch = FlatPatch.from_config(p.patch)
    skies = example_skies(snakemake.input, p.channels, p.instrument, p.noise_models, patch)
    fig = example_patches_figure(skies, patch, p.seed, p.flux_limit_jy)
    save_figure(fig, snakemake.output[0], dpi=110)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
