# results/summary.md: every comparison with the paper, generated from results/ (psng.summary).


rule summary:
    input:
        scales=expand("results/scales/{channel}.json", channel=config["channels"]),
        table1="results/tables/table1_power.csv",
        paper_table1="data/paper/table1_power.csv",
        table2="results/tables/table2_component_cumulants.csv",
        table3="results/tables/table3_cumulant_fit.csv",
        table5="results/tables/table5_powerlaw_fit.csv",
        recovery=expand(
            "results/checks/powerlaw_recovery_{channel}.csv",
            channel=config["channels"],
        ),
        checks=[
            f for f in noise_outputs() + foreground_outputs() if f.endswith(".csv")
        ]
        + ["results/checks/counts_models.csv"],
        eq14="results/checks/eq14_sources.csv",
        design=expand("results/fit/{channel}_design.csv", channel=config["channels"]),
        products=[
            "results/tables/table4_counts_models.csv",
            "results/figures/fig2_power.png",
            "results/figures/fig3_counts_powerlaw.png",
            "results/figures/example_patches.png",
        ],
    output:
        report(
            "results/summary.md", caption="../report/summary.rst", category="Summary"
        ),
    log:
        "results/logs/summary.log",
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
        instrument={
            ch: {
                k: config["instrument"][ch][k]
                for k in ("frequency_ghz", "fwhm_arcmin")
            }
            for ch in config["channels"]
        },
    script:
        "../scripts/summary.py"
