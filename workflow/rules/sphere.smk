# Beyond the paper: its Monte Carlo on the whole sphere (HEALPix), `snakemake sphere --cores 2`
# (not in `all`).  One job per channel and sky; each writes every case of its sky.
# SPHERE_PRIORITY: the sphere's chain runs before the flat jobs that are ready beside it, so its long
# sky jobs start early and the short flat jobs fill the cores at the end (order only: the results
# are the same bits).
SPHERE_PRIORITY = 10
#: The keys of ``tests`` that the sphere's Table 1 reads (psng.sphere.jobs.tables_job).
SPHERE_TESTS = (
    "significance",
    "confidence",
    "interval",
    "half_sky_rule",
    "half_sky_detection_probability",
)


wildcard_constraints:
    sky=r"\d{4}",
    nside=r"\d+",


rule pixel_window:
    output:
        "results/maps/pixel_window/nside{nside}.txt",
    log:
        "results/logs/maps/pixel_window/nside{nside}.log",
    benchmark:
        "results/benchmarks/maps/pixel_window/nside{nside}.tsv"
    conda:
        "../../envs/psng.yaml"
    script:
        "../scripts/map_pixel_window.py"


rule sphere_spectrum:
    output:
        "results/sphere/spectra/cmb_lensed_tt_nside{nside}.txt",
    log:
        "results/logs/sphere/spectrum_nside{nside}.log",
    benchmark:
        "results/benchmarks/sphere/spectrum_nside{nside}.tsv"
    priority: SPHERE_PRIORITY
    conda:
        "../../envs/psng.yaml"
    params:
        cosmology=config["cosmology"],
    script:
        "../scripts/sphere_spectrum.py"


rule sphere_noise:
    input:
        hits=rules.hit_map.output[0],
    output:
        "results/sphere/noise/{channel}/nside{nside}.npz",
    log:
        "results/logs/sphere/noise/{channel}_nside{nside}.log",
    benchmark:
        "results/benchmarks/sphere/noise/{channel}_nside{nside}.tsv"
    priority: SPHERE_PRIORITY
    conda:
        "../../envs/psng.yaml"
    params:
        noise=lambda w: sphere_noise_params(w.channel),
    script:
        "../scripts/sphere_noise.py"


rule sphere_scales:
    input:
        cl=rules.sphere_spectrum.output[0],
        window=rules.pixel_window.output[0],
        noise=rules.sphere_noise.output[0],
    output:
        "results/sphere/scales/{channel}/nside{nside}.json",
    log:
        "results/logs/sphere/scales/{channel}_nside{nside}.log",
    benchmark:
        "results/benchmarks/sphere/scales/{channel}_nside{nside}.tsv"
    priority: SPHERE_PRIORITY
    conda:
        "../../envs/psng.yaml"
    params:
        beam=lambda w: instrument(w.channel, BEAM),
        noise=lambda w: sphere_noise_params(w.channel),
    script:
        "../scripts/sphere_scales.py"


rule sphere_sky:
    input:
        cl=rules.sphere_spectrum.output[0],
        window=rules.pixel_window.output[0],
        noise=rules.sphere_noise.output[0],
        scales=rules.sphere_scales.output[0],
        counts=lambda w: counts_file(w.channel),
        foregrounds=lambda w: (
            foreground_calibration_file(w) if sphere_foregrounds(w.channel) else []
        ),
    output:
        "results/sphere/patches/{channel}/nside{nside}/sky{sky}.parquet",
    log:
        "results/logs/sphere/sky/{channel}_nside{nside}_sky{sky}.log",
    benchmark:
        "results/benchmarks/sphere/sky/{channel}_nside{nside}_sky{sky}.tsv"
    priority: SPHERE_PRIORITY
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        beam=lambda w: instrument(w.channel, BEAM),
        sphere=sphere_keys(
            "b_min_deg", "region_nside", "fit_offsets_arcmin", "iterations"
        ),
        noise=lambda w: sphere_noise_params(w.channel),
        flux_limits_jy=config["flux_limits_jy"],
        foregrounds=lambda w: sphere_foregrounds(w.channel),
    script:
        "../scripts/sphere_sky.py"


rule sphere_tables:
    input:
        skies=sphere_files(
            rules.sphere_sky.output[0],
            sky=sphere_skies(),
        ),
        scales=sphere_files(rules.sphere_scales.output[0]),
        window=expand(rules.pixel_window.output[0], nside=SPHERE["nside"]),
        counts=[counts_file(ch) for ch in config["channels"]],
    output:
        table1="results/sphere/tables/table1_power.csv",
        table3="results/sphere/tables/table3_cumulant_fit.csv",
        per_sky="results/sphere/tables/table3_per_sky.csv",
    log:
        "results/logs/sphere/tables.log",
    benchmark:
        "results/benchmarks/sphere/tables.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        channels=config["channels"],
        instrument=instruments(BEAM),
        sphere=sphere_keys("nside", "fit_offsets_arcmin"),
        pixel_arcmin=config["patch"]["pixel_arcmin"],
        tests={k: config["tests"][k] for k in SPHERE_TESTS},
    script:
        "../scripts/sphere_tables.py"


rule sphere_comparison:
    input:
        sphere_table1=rules.sphere_tables.output.table1,
        sphere_table3=rules.sphere_tables.output.table3,
        table1=rules.table1.output.csv,
        table3=rules.table3.output.csv,
        table5=rules.table5.output.csv,
        scales=expand(rules.optimal_scales.output[0], channel=config["channels"]),
        sphere_scales=sphere_files(rules.sphere_scales.output[0]),
        window=expand(rules.pixel_window.output[0], nside=SPHERE["nside"]),
    output:
        "results/sphere/comparison.md",
    log:
        "results/logs/sphere/comparison.log",
    benchmark:
        "results/benchmarks/sphere/comparison.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        sphere=sphere_keys("nside", "b_min_deg", "region_nside"),
        estimator=config["cumulant_fit"]["estimator"],
        instrument=instruments(BEAM),
        pixel_arcmin=config["patch"]["pixel_arcmin"],
    script:
        "../scripts/sphere_comparison.py"
