# The report's inline pages: every table, check, the optimal scales and the summary as small
# HTML files (`snakemake --report` shows HTML inline, CSV and Markdown only as downloads).
# Built from the products themselves, so a change of style reruns nothing upstream.


rule report_pages:
    input:
        table1=rules.table1.output.md,
        bands=rules.table1.output.bands,
        table2=rules.table2.output.md,
        table3=rules.table3.output.md,
        table4=rules.table4.output.md,
        separation=rules.table4.output.separation,
        table5=rules.table5.output.md,
        eq14=rules.eq14_check.output[0],
        counts=rules.counts_check.output[0],
        noise=noise_check_file(),
        foregrounds=foreground_outputs(),
        recovery=expand(rules.powerlaw_check.output[0], channel=config["channels"]),
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        summary=rules.summary.output[0],
    output:
        table1=report(
            "results/report/table1_power.html",
            caption="../report/table1.rst",
            category="Tables",
            subcategory="Table 1: power of the tests",
        ),
        bands=report(
            "results/report/table1_daubechies_bands.html",
            caption="../report/table1_bands.rst",
            category="Tables",
            subcategory="Table 1: power of the tests",
        ),
        table2=report(
            "results/report/table2_component_cumulants.html",
            caption="../report/table2.rst",
            category="Tables",
            subcategory="Table 2: cumulants of each component",
        ),
        table3=report(
            "results/report/table3_cumulant_fit.html",
            caption="../report/table3.rst",
            category="Tables",
            subcategory="Table 3: cumulant fit",
        ),
        table4=report(
            "results/report/table4_counts_models.html",
            caption="../report/table4.rst",
            category="Tables",
            subcategory="Table 4: counts models",
        ),
        separation=report(
            "results/report/table4_model_separation.html",
            caption="../report/table4_separation.rst",
            category="Tables",
            subcategory="Table 4: counts models",
        ),
        table5=report(
            "results/report/table5_powerlaw_fit.html",
            caption="../report/table5.rst",
            category="Tables",
            subcategory="Table 5: power-law fit",
        ),
        eq14=report(
            "results/report/eq14_sources.html",
            caption="../report/eq14_sources.rst",
            category="Checks",
            subcategory="Source cumulants: eqs 13, 14, 27, 29",
        ),
        counts=report(
            "results/report/counts_models.html",
            caption="../report/counts_models.rst",
            category="Checks",
            subcategory="Counts models: eqs 27, 29",
        ),
        noise=report(
            "results/report/noise_k4.html",
            caption="../report/noise_k4.rst",
            category="Checks",
            subcategory="Noise K4",
        ),
        foregrounds=report(
            "results/report/foregrounds.html",
            caption="../report/foregrounds.rst",
            category="Checks",
            subcategory="Galactic foregrounds",
        ),
        recovery=report(
            "results/report/powerlaw_recovery.html",
            caption="../report/powerlaw_recovery.rst",
            category="Checks",
            subcategory="Known answer: power-law recovery",
        ),
        scales=report(
            "results/report/optimal_scales.html",
            caption="../report/scales.rst",
            category="Optimal scales",
        ),
        summary=report(
            "results/report/summary.html",
            caption="../report/summary.rst",
            category="Summary",
        ),
    log:
        "results/logs/report_pages.log",
    benchmark:
        "results/benchmarks/report_pages.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        noise_model=config["noise"]["model"],
    script:
        "../scripts/report_pages.py"
