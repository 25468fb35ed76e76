# Section 4: the point-source cumulants (Tables 2-4), the power-law fit (Table 5, Figure 3)
# and the known-answer check of the whole chain.


rule cumulant_fit:
    input:
        null=lambda w: channel_patch_files(SET_GAUSSIAN, w.channel),
        fit=lambda w: channel_patch_files(SET_FIT, w.channel),
        scales=rules.optimal_scales.output[0],
    output:
        patches="results/fit/{channel}_patches.parquet",
        half_skies="results/fit/{channel}_half_skies.parquet",
        design="results/fit/{channel}_design.csv",
    log:
        "results/logs/cumulant_fit/{channel}.log",
    benchmark:
        "results/benchmarks/cumulant_fit/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch_plan=lambda w: patch_plan_of([SET_GAUSSIAN, SET_FIT], w.channel),
        instrument=lambda w: instrument(w.channel, BEAM),
        patch=patch_geometry(),
    script:
        "../scripts/cumulant_fit.py"


rule table2:
    input:
        fit=patch_files([SET_FIT]),
        paper=paper_table("table2"),
    output:
        csv=report(
            "results/tables/table2_component_cumulants.csv",
            caption="../report/table2.rst",
            category="Tables",
            subcategory="Table 2: cumulants of each component",
        ),
        parquet="results/tables/table2_component_cumulants.parquet",
        md="results/tables/table2_component_cumulants.md",
    log:
        "results/logs/table2.log",
    benchmark:
        "results/benchmarks/table2.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch_plan=patch_plan_of([SET_FIT]),
        instrument=instruments(BEAM),
        flux_limits_jy=config["reporting"]["flux_limits_jy"],
    script:
        "../scripts/table2.py"


rule table3:
    input:
        half_skies=expand(
            rules.cumulant_fit.output.half_skies, channel=config["channels"]
        ),
        design=expand(rules.cumulant_fit.output.design, channel=config["channels"]),
        paper=paper_table("table3"),
    output:
        csv=report(
            "results/tables/table3_cumulant_fit.csv",
            caption="../report/table3.rst",
            category="Tables",
            subcategory="Table 3: cumulant fit",
        ),
        parquet="results/tables/table3_cumulant_fit.parquet",
        md="results/tables/table3_cumulant_fit.md",
    log:
        "results/logs/table3.log",
    benchmark:
        "results/benchmarks/table3.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM),
        estimator=config["cumulant_fit"]["estimator"],
        models=channel_models(),
        half_sky_patches=plan.half_sky_patches(config),
    script:
        "../scripts/table3.py"


rule table4:
    input:
        # every counts model of every channel it covers (counts_pairs, common.smk)
        source_counts=pair_files(rules.simulate_source_counts.output[0]),
        half_skies=expand(
            rules.cumulant_fit.output.half_skies, channel=config["channels"]
        ),
        paper3=paper_table("table3"),
        paper4=paper_table("table4"),
    output:
        csv=report(
            "results/tables/table4_counts_models.csv",
            caption="../report/table4.rst",
            category="Tables",
            subcategory="Table 4: counts models",
        ),
        parquet="results/tables/table4_counts_models.parquet",
        md="results/tables/table4_counts_models.md",
        separation=report(
            "results/tables/table4_model_separation.csv",
            caption="../report/table4_separation.rst",
            category="Tables",
            subcategory="Table 4: counts models",
        ),
    log:
        "results/logs/table4.log",
    benchmark:
        "results/benchmarks/table4.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        pairs=[list(pair) for pair in counts_pairs()],
        simulated={ch: m["counts_model"] for ch, m in channel_models().items()},
        instrument=instruments(BEAM),
        half_skies=config["sets"][SET_FIT]["half_skies"],
        patches_per_half_sky=plan.half_sky_patches(config),
        flux_limits_jy=config["flux_limits_jy"],
        separation_flux_limits_jy=config["reporting"]["separation_flux_limits_jy"],
        estimator=config["cumulant_fit"]["estimator"],
    script:
        "../scripts/table4.py"


rule table5:
    input:
        half_skies=expand(
            rules.cumulant_fit.output.half_skies, channel=config["channels"]
        ),
        paper=paper_table("table5"),
    output:
        csv=report(
            "results/tables/table5_powerlaw_fit.csv",
            caption="../report/table5.rst",
            category="Tables",
            subcategory="Table 5: power-law fit",
        ),
        parquet="results/tables/table5_powerlaw_fit.parquet",
        md="results/tables/table5_powerlaw_fit.md",
        half_skies="results/fit/powerlaw_half_skies.parquet",
    log:
        "results/logs/table5.log",
    benchmark:
        "results/benchmarks/table5.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM),
        patch=patch_geometry(),
        estimator=config["cumulant_fit"]["estimator"],
    script:
        "../scripts/table5.py"


rule fig3:
    input:
        table5=rules.table5.output.parquet,
        # the paper's figure: the De Zotti counts (reporting.fig3_counts_model); ours: the counts simulated
        reference=[
            counts_file(ch, config["reporting"]["fig3_counts_model"])
            for ch in config["channels"]
        ],
        simulated=[counts_file(ch) for ch in config["channels"]],
    output:
        report(
            "results/figures/fig3_counts_powerlaw.png",
            caption="../report/fig3.rst",
            category="Figures",
        ),
        "results/figures/fig3_counts_powerlaw.pdf",
    log:
        "results/logs/fig3.log",
    benchmark:
        "results/benchmarks/fig3.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        flux_limit_jy=config["reporting"]["fit_flux_limit_jy"],
        estimator=config["cumulant_fit"]["estimator"],
    script:
        "../scripts/fig3_counts.py"


rule powerlaw_check:
    input:
        null=lambda w: channel_patch_files(SET_GAUSSIAN, w.channel),
        scales=rules.optimal_scales.output[0],
        # the rows of its simulate_powerlaw jobs: flux limits descending, zones high then low
        rows=lambda w: expand(
            rules.simulate_powerlaw.output[0],
            channel=w.channel,
            case=[
                case_label(flux)
                for flux in sorted(
                    config["powerlaw_check"]["flux_limits_jy"], reverse=True
                )
            ],
            zone=NOISE_ZONES,
        ),
    output:
        report(
            "results/checks/powerlaw_recovery_{channel}.csv",
            caption="../report/powerlaw_recovery.rst",
            category="Checks",
            subcategory="Known answer: power-law recovery",
        ),
    log:
        "results/logs/powerlaw_check/{channel}.log",
    benchmark:
        "results/benchmarks/powerlaw_check/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch_plan=lambda w: patch_plan_of([SET_GAUSSIAN], w.channel),
        patch=patch_geometry(),
        instrument=lambda w: instrument(w.channel, BEAM),
        check={
            k: config["powerlaw_check"][k]
            for k in ("amplitude", "alpha", "tolerance_errors")
        },
    script:
        "../scripts/powerlaw_check.py"
