# Beyond the paper: the section 3 tests and the section 4 fit on users' HEALPix maps (config
# `maps`), on the sphere, against Gaussian full skies processed like each map.
# `snakemake --cores 2 maps` (psng.sphere.map_jobs).
wildcard_constraints:
    map_name="|".join(MAPS) if MAPS else "^$",


# The entry's keys that psng.sphere.map_jobs.analysis_of reads (the kept sky, its regions, the
# filters) and read_null (the null's chunks; the flux limit of its training skies).
MAP_ANALYSIS = (
    "b_min_deg",
    "region_nside",
    "sampling",
    "iterations",
    "fit_offsets_arcmin",
)
MAP_NULL = ("flux_limit_jy", "null_realisations", "realisations_per_job")


rule map_mask:
    input:
        unpack(lambda w: map_inputs(w.map_name)),
    output:
        "results/maps/{map_name}/keep.npy",
    log:
        "results/logs/maps/{map_name}/mask.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/mask.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=map_keys("b_min_deg", "region_nside"),
    script:
        "../scripts/map_mask.py"


rule map_scales:
    input:
        unpack(lambda w: map_noise_inputs(w.map_name)),
        map=lambda w: MAPS[w.map_name]["path"],
        cl=lambda w: map_spectrum(w.map_name),
        window=lambda w: map_window_file(w.map_name),
    output:
        "results/maps/{map_name}/scales.json",
    log:
        "results/logs/maps/{map_name}/scales.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/scales.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=map_keys("channel", "units", "rms", "sampling"),
        beam=lambda w: instrument(map_channel(w.map_name), BEAM),
        noise=lambda w: map_noise_params(w.map_name),
    script:
        "../scripts/map_scales.py"


rule map_statistics:
    input:
        map=lambda w: MAPS[w.map_name]["path"],
        keep=rules.map_mask.output[0],
        scales=rules.map_scales.output[0],
        window=lambda w: map_window_file(w.map_name),
    output:
        "results/maps/{map_name}/regions.parquet",
    log:
        "results/logs/maps/{map_name}/statistics.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/statistics.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=map_keys("channel", "units", *MAP_ANALYSIS),
        beam=lambda w: instrument(map_channel(w.map_name), BEAM),
    script:
        "../scripts/map_statistics.py"


rule map_null:
    input:
        unpack(lambda w: map_noise_inputs(w.map_name)),
        keep=rules.map_mask.output[0],
        scales=rules.map_scales.output[0],
        cl=lambda w: map_spectrum(w.map_name),
        window=lambda w: map_window_file(w.map_name),
        counts=lambda w: counts_file(map_channel(w.map_name)),
    output:
        "results/maps/{map_name}/null/chunk{chunk}.parquet",
    log:
        "results/logs/maps/{map_name}/null/chunk{chunk}.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/null/chunk{chunk}.tsv"
    conda:
        "../../envs/psng.yaml"
    resources:
        mem_mb=lambda w: 2500 if map_nside(w.map_name) <= 1024 else 8000,
    params:
        seed=config["seed"],
        entry=map_keys("channel", "units", "rms", "flux_limit_jy", *MAP_ANALYSIS),
        realisations=map_null_realisations,
        beam=lambda w: instrument(map_channel(w.map_name), BEAM),
        noise=lambda w: map_noise_params(w.map_name),
    script:
        "../scripts/map_null.py"


rule map_gaussianity:
    input:
        rows=rules.map_statistics.output[0],
        null=lambda w: map_null_files(w.map_name),
    output:
        "results/maps/{map_name}/gaussianity.csv",
    log:
        "results/logs/maps/{map_name}/gaussianity.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/gaussianity.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=map_keys(*MAP_NULL),
        significance=config["tests"]["significance"],
    script:
        "../scripts/map_gaussianity.py"


rule map_cumulants:
    input:
        rows=rules.map_statistics.output[0],
        null=lambda w: map_null_files(w.map_name),
        keep=rules.map_mask.output[0],
        scales=rules.map_scales.output[0],
        window=lambda w: map_window_file(w.map_name),
        counts=lambda w: counts_file(map_channel(w.map_name)),
    output:
        "results/maps/{map_name}/cumulants.csv",
    log:
        "results/logs/maps/{map_name}/cumulants.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/cumulants.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=map_keys("sampling", "fit_offsets_arcmin", *MAP_NULL),
        beam=lambda w: instrument(map_channel(w.map_name), BEAM),
        pixel_arcmin=config["patch"]["pixel_arcmin"],
    script:
        "../scripts/map_cumulants.py"


rule map_figure:
    input:
        rows=rules.map_statistics.output[0],
        gaussianity=rules.map_gaussianity.output[0],
    output:
        "results/maps/{map_name}/regions.png",
    log:
        "results/logs/maps/{map_name}/figure.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/figure.tsv"
    conda:
        "../../envs/psng.yaml"
    script:
        "../scripts/map_figure.py"
