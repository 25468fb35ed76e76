# results/summary.md: every comparison with the paper, generated from results/ (psng.outputs.summary).


rule summary:
    input:
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        table1=rules.table1.output.csv,
        table1_explained=rules.table1_explained.output.csv,
        paper_table1=paper_table("table1"),
        table2=rules.table2.output.csv,
        table3=rules.table3.output.csv,
        table5=rules.table5.output.csv,
        recovery=expand(rules.powerlaw_check.output[0], channel=config["channels"]),
        checks=noise_check_file()
        + foreground_outputs()
        + [rules.counts_check.output[0]],
        eq14=rules.eq14_check.output[0],
        verify=rules.verify_report.output[0],
        design=expand(rules.cumulant_fit.output.design, channel=config["channels"]),
        sphere=sphere_section(),
        products=[
            rules.table4.output.csv,
            rules.fig2.output[0],
            rules.fig3.output[0],
            rules.example_patches.output[0],
        ],
    output:
        report(
            "results/summary.md", caption="../report/summary.rst", category="Summary"
        ),
    log:
        "results/logs/summary.log",
    benchmark:
        "results/benchmarks/summary.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        benchmark_dir="results/benchmarks",
        seed=config["seed"],
        counts_model=config["source_counts"]["model"],
        foreground_model=(
            config["foregrounds"]["model"]
            if config["foregrounds"]["enabled"]
            else "none"
        ),
        noise_model=config["noise"]["model"],
        estimator=config["cumulant_fit"]["estimator"],
        instrument=instruments(BEAM),
        models=channel_models(),
        patch_plan=patch_plan_of(SIM_SETS),
        background_files=plan.background_plan(config),
        half_skies=config["sets"][SET_FIT]["half_skies"],
        half_sky_patches=plan.half_sky_patches(config),
        pixel_arcmin=config["patch"]["pixel_arcmin"],
        confidence=config["tests"]["confidence"],
    script:
        "../scripts/summary.py"
