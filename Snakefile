# Argueso et al. (2006), "Statistical analysis of undetected point sources in CMB maps":
# the Monte Carlo of sections 3 and 4 as a workflow.  See README.md.
from snakemake.utils import min_version

min_version("8.0")


configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/spectra.smk"
include: "workflow/rules/counts.smk"
include: "workflow/rules/noise.smk"
include: "workflow/rules/foregrounds.smk"
include: "workflow/rules/simulation.smk"
include: "workflow/rules/checks.smk"
include: "workflow/rules/power.smk"
include: "workflow/rules/cumulants.smk"
include: "workflow/rules/sphere.smk"
include: "workflow/rules/verify.smk"
include: "workflow/rules/summary.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/maps.smk"


# Aggregate targets: `snakemake --cores 2 tables` (figures, checks) builds every table (figure,
# check) and what it needs; `all` is these, the Monte Carlo, the summary and the report pages.
# `snakemake --cores 2 verify` (workflow/rules/verify.smk) also fails where a check does.


rule tables:
    input:
        rules.table1.output,
        rules.table1_explained.output,
        rules.table2.output,
        rules.table3.output,
        rules.table4.output,
        rules.table5.output,


rule figures:
    input:
        noise_figure(),
        rules.fig2.output,
        rules.fig3.output,
        rules.example_patches.output,


rule checks:
    input:
        rules.eq14_check.output,
        rules.counts_check.output,
        noise_check_file(),
        foreground_outputs(),
        expand(rules.powerlaw_check.output[0], channel=config["channels"]),
        expand(rules.cumulant_fit.output.design, channel=config["channels"]),
        rules.verify_report.output,


# `snakemake --cores 2 sphere`: the Monte Carlo on the whole sphere (workflow/rules/sphere.smk;
# not part of `all`), its tables and results/sphere/summary.md (the summary with the sphere's section).


rule sphere:
    input:
        rules.sphere_tables.output,
        rules.sphere_comparison.output,
        rules.sphere_summary.output,
        rules.verify_sphere.output,


# `snakemake --cores 2 maps`: every entry of `maps` (users' HEALPix maps; not part of `all`).


rule maps:
    input:
        expand(
            [
                rules.map_statistics.output[0],
                rules.map_gaussianity.output[0],
                rules.map_cumulants.output[0],
                rules.map_figure.output[0],
            ],
            map_name=list(MAPS),
        ),
        rules.verify_maps.output if MAPS else [],


rule all:
    default_target: True
    input:
        expand(rules.optimal_scales.output[0], channel=config["channels"]),
        patch_files(),
        rules.tables.input,
        rules.figures.input,
        rules.checks.input,
        rules.summary.output,
        rules.report_pages.output,
