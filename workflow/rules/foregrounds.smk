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
        patch=config["patch"],
        beam=lambda w: instrument(w.channel, BEAM),
        sky=foreground_sky(),
        calibration=lambda w: config["foregrounds"]["calibration"],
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
        patch=config["patch"],
        frequency_ghz=lambda w: config["instrument"][w.channel]["frequency_ghz"],
        sky=foreground_sky(),
        # paper_table2, or literature where the channel has no Table 2 row (common.smk)
        model=lambda w: models.foreground_model_for(config, w.channel)["model"],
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
        patch=config["patch"],
        models={
            ch: models.foreground_model_for(config, ch)["model"]
            for ch in config["channels"]
        },
    script:
        "../scripts/foreground_check.py"
