"""results/summary.md: every comparison with the paper, generated from results/ (psng.outputs.summary)."""

from psng.io import log_to
from psng.outputs.common import write_page
from psng.outputs.summary import read_benchmarks, summary_page


def main(snakemake):
    log_to(snakemake.log[0])
    p, inp = snakemake.params, snakemake.input
    text = summary_page(
        scales=inp.scales,
        table1=inp.table1,
        table1_explained=inp.table1_explained,
        paper_table1=inp.paper_table1,
        table2=inp.table2,
        table3=inp.table3,
        table5=inp.table5,
        recovery=inp.recovery,
        checks=inp.checks,
        eq14=inp.eq14,
        verify=inp.verify,
        design=inp.design,
        benchmarks=read_benchmarks(p.benchmark_dir),
        plan=p.patch_plan,
        seed=p.seed,
        counts_model=p.counts_model,
        foreground_model=p.foreground_model,
        noise_model=p.noise_model,
        estimator=p.estimator,
        instrument=p.instrument,
        models=p.models,
        half_skies=p.half_skies,
        half_sky_patches=p.half_sky_patches,
        pixel_arcmin=p.pixel_arcmin,
        confidence=p.confidence,
        background_files=p.background_files,
        sphere=inp.sphere,
    )
    write_page(snakemake.output[0], text)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
