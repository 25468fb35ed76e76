# results/summary.md: every comparison with the paper, generated from results/ (psng.outputs.summary).


rule summary:
    input:
        **summary_inputs(),
        sphere=[],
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


# `snakemake sphere`: results/sphere/summary.md, the same page with the flat-vs-sphere section
# (rule sphere_comparison) at its end; results/summary.md never has it.
use rule summary as sphere_summary with:
    input:
        **summary_inputs(),
        sphere=[rules.sphere_comparison.output[0]],
    output:
        "results/sphere/summary.md",
    log:
        "results/logs/sphere/summary.log",
    benchmark:
        "results/benchmarks/sphere/summary.tsv"
