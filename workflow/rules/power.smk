# Section 3: the power of the skewness and kurtosis tests (Table 1, Figure 2).


rule table1:
    input:
        null=patch_files([SET_GAUSSIAN]),
        power=patch_files([SET_POWER]),
        fit=patch_files([SET_FIT]),
        paper=paper_table("table1"),
    output:
        csv=report(
            "results/tables/table1_power.csv",
            caption="../report/table1.rst",
            category="Tables",
            subcategory="Table 1: power of the tests",
        ),
        parquet="results/tables/table1_power.parquet",
        md="results/tables/table1_power.md",
        bands=report(
            "results/tables/table1_daubechies_bands.csv",
            caption="../report/table1_bands.rst",
            category="Tables",
            subcategory="Table 1: power of the tests",
        ),
    log:
        "results/logs/table1.log",
    benchmark:
        "results/benchmarks/table1.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch_plan=patch_plan_of([SET_GAUSSIAN, SET_POWER, SET_FIT]),
        tests=config["tests"],
        half_sky_patches=plan.half_sky_patches(config),
        null_zones=plan.patch_counts(config, SET_GAUSSIAN),
        instrument=instruments(BEAM),
        models=channel_models(),
    script:
        "../scripts/table1.py"


# Table 1 explained: each MHW cell's power predicted from the filtered source
# cumulants (eqs 12-14, 18-23) on the nosources backgrounds, with our K_ps and with the paper's.


rule table1_explained:
    input:
        table1=rules.table1.output.parquet,
        power=patch_files([SET_POWER]),
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        paper_table1=paper_table("table1"),
        paper_table3=paper_table("table3"),
    output:
        csv=report(
            "results/tables/table1_explained.csv",
            caption="../report/table1_explained.rst",
            category="Tables",
            subcategory="Table 1: power of the tests",
        ),
        parquet="results/tables/table1_explained.parquet",
    log:
        "results/logs/table1_explained.log",
    benchmark:
        "results/benchmarks/table1_explained.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch_plan=patch_plan_of([SET_POWER]),
        instrument=instruments(BEAM),
        pixel_arcmin=config["patch"]["pixel_arcmin"],
    script:
        "../scripts/table1_explained.py"


rule fig2:
    input:
        table=rules.table1.output.parquet,
        paper=paper_table("table1"),
    output:
        report(
            "results/figures/fig2_power.png",
            caption="../report/fig2.rst",
            category="Figures",
        ),
        "results/figures/fig2_power.pdf",
    log:
        "results/logs/fig2.log",
    benchmark:
        "results/benchmarks/fig2.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM),
        tests={k: config["tests"][k] for k in ("significance", "confidence")},
    script:
        "../scripts/fig2_power.py"
