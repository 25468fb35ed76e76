# Beyond the paper: the section 3 tests and the section 4 fit on users' HEALPix maps (config
# `maps`), against Gaussian full skies processed like each map.  `snakemake --cores 2 maps`.
wildcard_constraints:
    map_name="|".join(MAPS) if MAPS else "^$",


rule map_tiling:
    input:
        unpack(lambda w: map_inputs(w.map_name)),
    output:
        tiling="results/maps/{map_name}/tiling.parquet",
        keep="results/maps/{map_name}/keep.npy",
    log:
        "results/logs/maps/{map_name}/tiling.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/tiling.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=lambda w: MAPS[w.map_name],
        patch=patch_geometry(),
    script:
        "../scripts/map_tiling.py"


rule map_patches:
    input:
        unpack(lambda w: map_inputs(w.map_name, ("map",))),
        tiling=rules.map_tiling.output.tiling,
        keep=rules.map_tiling.output.keep,
        scales=lambda w: map_scales(w.map_name),
    output:
        "results/maps/{map_name}/patches.parquet",
    log:
        "results/logs/maps/{map_name}/patches.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/patches.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=lambda w: MAPS[w.map_name],
        patch=config["patch"],
        daubechies=config["daubechies"],
    script:
        "../scripts/map_patches.py"


rule map_null:
    input:
        unpack(lambda w: map_inputs(w.map_name, ("rms",))),
        tiling=rules.map_tiling.output.tiling,
        keep=rules.map_tiling.output.keep,
        scales=lambda w: map_scales(w.map_name),
        cl=rules.cmb_spectrum.output[0],
        window=lambda w: expand(
            rules.pixel_window.output[0], nside=map_nside(w.map_name)
        )[0],
        hits=lambda w: [] if MAPS[w.map_name]["rms"] else rules.hit_map.output[0],
    output:
        "results/maps/{map_name}/null/chunk{chunk}.parquet",
    log:
        "results/logs/maps/{map_name}/null/chunk{chunk}.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/null/chunk{chunk}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        entry=lambda w: MAPS[w.map_name],
        patch=config["patch"],
        daubechies=config["daubechies"],
        instrument=lambda w: instrument(map_channel(w.map_name), BEAM + ("noise_rms",)),
        low_zone_fraction=lambda w: (
            None if MAPS[w.map_name]["rms"] else scanning_key("low_zone_fraction")
        ),
    script:
        "../scripts/map_null.py"


rule map_gaussianity:
    input:
        patches=rules.map_patches.output[0],
        null=lambda w: map_null_files(w.map_name),
        flat_null=lambda w: map_flat_files(w.map_name, SET_GAUSSIAN),
        flat_fit=lambda w: map_flat_files(w.map_name, SET_FIT),
    output:
        "results/maps/{map_name}/gaussianity.csv",
    log:
        "results/logs/maps/{map_name}/gaussianity.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/gaussianity.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=lambda w: MAPS[w.map_name],
        significance=config["tests"]["significance"],
        patch_plan=lambda w: patch_plan_of(
            [SET_GAUSSIAN, SET_FIT], map_channel(w.map_name)
        ),
    script:
        "../scripts/map_gaussianity.py"


rule map_cumulants:
    input:
        patches=rules.map_patches.output[0],
        null=lambda w: map_null_files(w.map_name),
        scales=lambda w: map_scales(w.map_name),
    output:
        "results/maps/{map_name}/cumulants.csv",
    log:
        "results/logs/maps/{map_name}/cumulants.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/cumulants.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        entry=lambda w: MAPS[w.map_name],
        patch=patch_geometry(),
        instrument=lambda w: instrument(map_channel(w.map_name), BEAM),
        nside=lambda w: map_nside(w.map_name),
    script:
        "../scripts/map_cumulants.py"


rule map_figure:
    input:
        patches=rules.map_patches.output[0],
        gaussianity=rules.map_gaussianity.output[0],
    output:
        "results/maps/{map_name}/patches.png",
    log:
        "results/logs/maps/{map_name}/figure.log",
    benchmark:
        "results/benchmarks/maps/{map_name}/figure.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch=patch_geometry(),
    script:
        "../scripts/map_figure.py"
