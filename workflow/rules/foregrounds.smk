# Galactic foregrounds: one pool of region maps per channel (psng.sky.foregrounds), the Table 2
# calibration of the paper_table2 model (psng.sky.foreground_calibration), and the check.
# Helpers (foreground_sky, foreground_calibration_file) are in common.smk.


rule foreground_calibration:
    input:
        target=lambda w: config["foregrounds"]["calibration"]["target"],
    output:
        "results/foregrounds/{channel}_calibration.json",
    log:
        "results/logs/foreground_calibration/{channel}.log",
    benchmark:
        "results/benchmarks/foreground_calibration/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=patch_geometry(),
        beam=lambda w: instrument(w.channel, BEAM),
        sky=foreground_sky(),
        calibration=lambda w: {
            k: config["foregrounds"]["calibration"][k]
            for k in ("contrast_bounds", "k3_tolerance")
        },
    script:
        "../scripts/foreground_calibration.py"


rule foreground_pool:
    input:
        calibration=foreground_calibration_file,
    output:
        "results/foregrounds/{channel}_pool.npz",
    log:
        "results/logs/foreground_pool/{channel}.log",
    benchmark:
        "results/benchmarks/foreground_pool/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=patch_geometry(),
        frequency_ghz=lambda w: frequency_ghz(w.channel),
        sky=foreground_sky(),
        # paper_table2, or literature where the channel has no Table 2 row (common.smk)
        model=lambda w: foreground_model(w.channel),
    script:
        "../scripts/foreground_pool.py"


rule foreground_check:
    input:
        pools=expand(rules.foreground_pool.output[0], channel=config["channels"]),
        patches=patch_files([SET_FIT]),
        paper=paper_table("table2"),
    output:
        report(
            "results/checks/foregrounds.csv",
            caption="../report/foregrounds.rst",
            category="Checks",
            subcategory="Galactic foregrounds",
        ),
    log:
        "results/logs/foreground_check.log",
    benchmark:
        "results/benchmarks/foreground_check.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM),
        patch=patch_geometry(),
        models={ch: foreground_model(ch) for ch in config["channels"]},
        patch_plan=patch_plan_of([SET_FIT]),
    script:
        "../scripts/foreground_check.py"
