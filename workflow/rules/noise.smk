# Anisotropic noise: hit map of the scanning strategy, Figure 1, rms-map pools, the noise K4 check.


rule hit_map:
    output:
        "results/noise/hits.npy",
    log:
        "results/logs/hit_map.log",
    benchmark:
        "results/benchmarks/hit_map.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        scanning={
            k: v
            for k, v in config["noise"].get("scanning", {}).items()
            if k
            not in (
                "low_zone_fraction",
                "pool_size",
                "repointing_hours",
                "spin_rpm",
                "ring_phase",
            )
        },
    script:
        "../scripts/hit_map.py"


rule fig1:
    input:
        "results/noise/hits.npy",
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
        "results/noise/hits.npy",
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
        patch=config["patch"],
        noise_rms=lambda w: config["instrument"][w.channel]["noise_rms"],
        low_zone_fraction=config["noise"].get("scanning", {}).get("low_zone_fraction"),
        pool_size=config["noise"].get("scanning", {}).get("pool_size"),
        scanning={
            k: v
            for k, v in config["noise"].get("scanning", {}).items()
            if k not in ("nside", "low_zone_fraction", "pool_size")
        },
        scan=lambda w: config["instrument"][w.channel].get("scan"),
    script:
        "../scripts/rms_pool.py"


rule noise_check:
    input:
        pools=expand("results/noise/{channel}_rms_pool.npz", channel=config["channels"]),
        patches=patch_files(["gaussian"]),
        paper="data/paper/table2_component_cumulants.csv",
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
        channels=config["channels"],
        instrument={
            ch: {
                k: config["instrument"][ch][k]
                for k in ("frequency_ghz", "fwhm_arcmin")
            }
            for ch in config["channels"]
        },
    script:
        "../scripts/noise_check.py"
