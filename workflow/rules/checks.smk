# Checks of the analytic relations against the simulations.


rule eq14_check:
    input:
        patches=patch_files([SET_FIT]),
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        counts=[counts_file(ch) for ch in config["channels"]],
    output:
        report(
            "results/checks/eq14_sources.csv",
            caption="../report/eq14_sources.rst",
            category="Checks",
            subcategory="Source cumulants: eqs 13, 14, 27, 29",
        ),
    log:
        "results/logs/eq14_check.log",
    benchmark:
        "results/benchmarks/eq14_check.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM),
        patch=config["patch"],
    script:
        "../scripts/eq14_check.py"


rule simulate_source_counts:
    input:
        counts=rules.counts_model.output[0],
    output:
        "results/checks/source_counts/{counts_model}/{channel}.parquet",
    log:
        "results/logs/simulate_source_counts/{counts_model}/{channel}.log",
    benchmark:
        "results/benchmarks/simulate_source_counts/{counts_model}/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=patch_geometry(),
        instrument=lambda w: instrument(w.channel, BEAM),
        half_skies=config["sets"][SET_FIT]["half_skies"],
        patches_per_half_sky=plan.half_sky_patches(config),
        # those of counts_check and of table4
        flux_limits_jy=sorted(
            set(config["reporting"]["flux_limits_jy"]) | set(config["flux_limits_jy"])
        ),
    script:
        "../scripts/simulate_source_counts.py"


rule counts_check:
    input:
        # every counts model of every channel it covers (counts_pairs, common.smk)
        models=pair_files(rules.counts_model.output[0]),
        source_counts=pair_files(rules.simulate_source_counts.output[0]),
        paper=[
            paper_table("table3"),
            paper_table("table4"),
        ],
    output:
        report(
            "results/checks/counts_models.csv",
            caption="../report/counts_models.rst",
            category="Checks",
            subcategory="Counts models: eqs 27, 29",
        ),
    log:
        "results/logs/counts_check.log",
    benchmark:
        "results/benchmarks/counts_check.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        pairs=[list(pair) for pair in counts_pairs()],
        instrument=instruments(BEAM),
        patch=patch_geometry(),
        flux_limits_jy=config["reporting"]["flux_limits_jy"],
    script:
        "../scripts/counts_check.py"


rule simulate_powerlaw:
    input:
        cl=rules.cmb_spectrum.output[0],
        scales=rules.optimal_scales.output[0],
        noise=lambda w: noise_pool(w.channel),
        foregrounds=lambda w: foreground_pool(SET_FIT, w.channel),
    output:
        "results/checks/powerlaw/{channel}/{case}/{zone}.parquet",
    log:
        "results/logs/simulate_powerlaw/{channel}/{case}/{zone}.log",
    benchmark:
        "results/benchmarks/simulate_powerlaw/{channel}/{case}/{zone}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=patch_geometry(),
        instrument=lambda w: instrument(w.channel, BEAM + ("noise_rms",)),
        noise_model=lambda w: models.noise_model_for(config, w.channel),
        flux_range={k: config["source_counts"][k] for k in ("s_min_jy", "s_max_jy")},
        check={
            k: config["powerlaw_check"][k]
            for k in ("amplitude", "alpha", "half_skies")
        },
        patches_per_half_sky=lambda w: plan.half_sky_sizes(config)[w.zone],
    script:
        "../scripts/simulate_powerlaw.py"


rule example_patches:
    input:
        cl=rules.cmb_spectrum.output[0],
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        counts=[counts_file(ch) for ch in config["channels"]],
        noise=[f for ch in config["channels"] for f in noise_pool(ch)],
        foregrounds=[
            f for ch in config["channels"] for f in foreground_pool(SET_FIT, ch)
        ],
    output:
        report(
            "results/figures/example_patches.png",
            caption="../report/example_patches.rst",
            category="Figures",
        ),
    log:
        "results/logs/example_patches.log",
    benchmark:
        "results/benchmarks/example_patches.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM + ("noise_rms",)),
        patch=patch_geometry(),
        noise_models={
            ch: models.noise_model_for(config, ch) for ch in config["channels"]
        },
        seed=config["seed"],
        flux_limit_jy=max(config["flux_limits_jy"]),
    script:
        "../scripts/example_patches.py"
