"""Table 5: slope and amplitude of dn/dS = A S^-alpha per half sky (eqs 32-34), from the MHWF
estimates and from the source-only cumulants (psng.analysis.cumulant_fit.powerlaw_half_skies,
psng.outputs.table5)."""

from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.outputs.common import read_by_channel, save_table, write_page
from psng.outputs.table5 import table5_frames, table5_markdown
from psng.paper import read_paper_table


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    table, half_skies = table5_frames(
        read_by_channel(p.channels, snakemake.input.half_skies),
        read_paper_table(snakemake.input.paper),
        p.instrument,
        FlatPatch.from_config(p.patch).pixel_area_sr,
        p.estimator,
    )
    save_table(table, snakemake.output.csv, snakemake.output.parquet)
    half_skies.to_parquet(snakemake.output.half_skies, index=False)
    write_page(snakemake.output.md, table5_markdown(table, estimator=p.estimator))


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
