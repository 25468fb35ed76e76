# Checks that can fail the run: `snakemake verify --cores 2` exits non-zero, one line per failed
# cell, when a check falls outside its tolerance (psng.analysis.verify).  `all` builds only the
# report (results/checks/verify.csv, and its section of results/summary.md); the targets `sphere`
# and `maps` build their own (results/checks/verify_sphere.csv, verify_maps.csv), which `verify`
# judges too where they are in results/.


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


rule verify_sphere:
    input:
        rules.sphere_tables.output.table3,
    output:
        "results/checks/verify_sphere.csv",
    log:
        "results/logs/verify_sphere.log",
    benchmark:
        "results/benchmarks/verify_sphere.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        tolerance=config["verify"]["tolerance_errors"],
    script:
        "../scripts/verify_sphere.py"


rule verify_maps:
    input:
        lambda w: expand(rules.map_cumulants.output[0], map_name=list(MAPS)),
    output:
        "results/checks/verify_maps.csv",
    log:
        "results/logs/verify_maps.log",
    benchmark:
        "results/benchmarks/verify_maps.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        tolerance=config["verify"]["tolerance_errors"],
    script:
        "../scripts/verify_maps.py"


# What `verify` judges: the flat run's report, and the sphere's and the maps' where their outputs
# are in results/ (a run of `snakemake sphere`, `snakemake maps`): on a flat results/, `verify`
# runs no sphere or map job.
# No output: it runs whenever it is asked for, and fails the run where a cell failed.


rule verify:
    input:
        rules.verify_report.output[0],
        branch(
            lambda w: os.path.exists(rules.sphere_tables.output.table3),
            then=rules.verify_sphere.output[0],
        ),
        branch(
            lambda w: bool(MAPS)
            and all(
                os.path.exists(f)
                for f in expand(rules.map_cumulants.output[0], map_name=list(MAPS))
            ),
            then=rules.verify_maps.output[0],
        ),
    log:
        "results/logs/verify.log",
    conda:
        "../../envs/psng.yaml"
    script:
        "../scripts/verify.py"
