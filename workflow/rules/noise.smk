# Anisotropic noise: hit map of the scanning strategy, Figure 1, rms-map pools, the noise K4 check.


rule hit_map:
    output:
        hits="results/noise/hits.npy",
        # the job's configuration and the map's SHA-256 (psng.integrity.save_npy), which readers check
        digest="results/noise/hits.json",
    log:
        "results/logs/hit_map.log",
    benchmark:
        "results/benchmarks/hit_map.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        # functions of the wildcards: evaluated only for the jobs of noise.model scanning,
        # whose block the schema then requires
        scanning=lambda w: scanning_keys(scanning.HIT_MAP_KEYS),
    script:
        "../scripts/hit_map.py"


rule fig1:
    input:
        hits=rules.hit_map.output.hits,
        digest=rules.hit_map.output.digest,
    output:
        report(
            "results/figures/fig1_hits.png",
            caption="../report/fig1.rst",
            category="Figures",
        ),
    log:
        "results/logs/fig1.log",
    benchmark:
        "results/benchmarks/fig1.tsv"
    conda:
        "../../envs/psng.yaml"
    script:
        "../scripts/fig1_hits.py"


rule rms_pool:
    input:
        hits=rules.hit_map.output.hits,
        digest=rules.hit_map.output.digest,
    output:
        "results/noise/{channel}_rms_pool.npz",
    log:
        "results/logs/rms_pool/{channel}.log",
    benchmark:
        "results/benchmarks/rms_pool/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=patch_geometry(),
        noise_rms=lambda w: config["instrument"][w.channel]["noise_rms"],
        low_zone_fraction=lambda w: scanning_key("low_zone_fraction"),
        pool_size=lambda w: scanning_key("pool_size"),
        scanning=lambda w: scanning_keys(scanning.STRATEGY_KEYS),
        scan=lambda w: config["instrument"][w.channel]["scan"],
        pool_format=scanning.POOL_FORMAT,  # a new layout remakes existing pools
    script:
        "../scripts/rms_pool.py"


rule noise_check:
    input:
        pools=expand(rules.rms_pool.output[0], channel=scanning_channels()),
        patches=patch_files([SET_GAUSSIAN]),
        paper=paper_table("table2"),
    output:
        report(
            "results/checks/noise_k4.csv",
            caption="../report/noise_k4.rst",
            category="Checks",
            subcategory="Noise K4",
        ),
    log:
        "results/logs/noise_check.log",
    benchmark:
        "results/benchmarks/noise_check.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=scanning_channels(),
        instrument=instruments(BEAM),
        patch_plan=patch_plan_of([SET_GAUSSIAN]),
    script:
        "../scripts/noise_check.py"
