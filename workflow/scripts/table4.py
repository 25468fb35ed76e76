"""Table 4: K3_ps, K4_ps of every counts model (source-only pixel maps of rule
simulate_source_counts, mean +- rms over half skies), and how well one half sky's MHWF
estimates tell each pair of models apart (psng.analysis.validation, psng.outputs.table4)."""

from psng.io import log_to
from psng.outputs.common import read_by_channel, save_table, write_page
from psng.outputs.table4 import SEPARATION_FLOAT_FORMAT, table4_frames, table4_markdown
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    # the source-only files in the order of the rule's inputs: (model, channel) pairs, model-major
    table, separation = table4_frames(
        p.pairs,
        snakemake.input.source_counts,
        read_by_channel(p.channels, snakemake.input.half_skies),
        read_paper_table(snakemake.input.paper3),
        read_paper_table(snakemake.input.paper4),
        p.instrument,
        simulated=p.simulated,
        flux_limits=p.flux_limits_jy,
        estimator=p.estimator,
    )
    save_table(table, snakemake.output.csv, snakemake.output.parquet)
    save_table(separation, snakemake.output.separation, float_format=SEPARATION_FLOAT_FORMAT)
    text = table4_markdown(
        table,
        separation,
        simulated=p.simulated,
        half_skies=p.half_skies,
        half_sky_patches=p.patches_per_half_sky,
        estimator=p.estimator,
        separation_flux_limits=p.separation_flux_limits_jy,
    )
    write_page(snakemake.output.md, text)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
