# Checks that can fail the run (issue #26): `snakemake verify --cores 2` exits non-zero, one line per
# failed cell, when a check falls outside its tolerance (psng.analysis.verify).  `all` builds only
# the report (results/checks/verify.csv, and its section of results/summary.md).


rule verify_report:
    input:
        recovery=expand(rules.powerlaw_check.output[0], channel=config["channels"]),
        counts=rules.counts_check.output[0],
        eq14=rules.eq14_check.output[0],
        noise=noise_check_file(),
        foregrounds=foreground_outputs(),
    output:
        "results/checks/verify.csv",
    log:
        "results/logs/verify_report.log",
    benchmark:
        "results/benchmarks/verify_report.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        known_answer_tolerance=config["powerlaw_check"]["tolerance_errors"],
        tolerance=config["verify"]["tolerance_errors"],
    script:
        "../scripts/verify_report.py"


# No output: it runs whenever it is asked for, and fails the run where a cell failed.


rule verify:
    input:
        rules.verify_report.output[0],
    log:
        "results/logs/verify.log",
    conda:
        "../../envs/psng.yaml"
    script:
        "../scripts/verify.py"
