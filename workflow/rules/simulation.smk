# The Monte Carlo: one job per set x channel x case x noise zone x chunk of patches.  The jobs of
# a set's flux limits read the patches' CMB, noise and foregrounds from one background job per
# set x channel x zone x chunk (config share_background).  Its files are kept (300 KiB per
# patch): were they temporary, a new flux limit would draw them again and Snakemake would then
# rerun every other flux limit's jobs, whose input they are.


rule simulate_background:
    input:
        cl=rules.cmb_spectrum.output[0],
        scales=rules.optimal_scales.output[0],
        counts=lambda w: counts_file(w.channel),
        noise=lambda w: noise_pool(w.channel),
        foregrounds=lambda w: foreground_pool(w.sim_set, w.channel),
    output:
        spectra=plan.BACKGROUND_FILES[0],
        rows=plan.BACKGROUND_FILES[1],
    log:
        "results/logs/background/{sim_set}/{channel}/{zone}/chunk{chunk}.log",
    benchmark:
        "results/benchmarks/background/{sim_set}/{channel}/{zone}/chunk{chunk}.tsv"
    wildcard_constraints:
        sim_set=f"{SET_POWER}|{SET_FIT}",
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=config["patch"],
        instrument=lambda w: instrument(w.channel, BEAM + ("noise_rms",)),
        noise=lambda w: {"model": models.noise_model_for(config, w.channel)},
        patches=lambda w: plan.chunk_patches(config, w.sim_set, w.zone, w.chunk),
    script:
        "../scripts/simulate_background.py"


rule simulate_chunk:
    input:
        cl=rules.cmb_spectrum.output[0],
        scales=rules.optimal_scales.output[0],
        counts=lambda w: (
            [] if case_flux_limit(w.case) is None else counts_file(w.channel)
        ),
        noise=lambda w: noise_pool(w.channel),
        foregrounds=lambda w: foreground_pool(w.sim_set, w.channel),
        background=lambda w: background_files(
            w.sim_set, w.channel, w.case, w.zone, w.chunk
        ),
    output:
        plan.PATCH_FILE,
    log:
        "results/logs/simulate/{sim_set}/{channel}/{case}/{zone}/chunk{chunk}.log",
    benchmark:
        "results/benchmarks/simulate/{sim_set}/{channel}/{case}/{zone}/chunk{chunk}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        seed=config["seed"],
        patch=config["patch"],
        instrument=lambda w: instrument(w.channel, BEAM + ("noise_rms",)),
        noise=lambda w: {"model": models.noise_model_for(config, w.channel)},
        daubechies=config["daubechies"],
        patches=lambda w: plan.chunk_patches(config, w.sim_set, w.zone, w.chunk),
        half_sky_size=lambda w: plan.half_sky_size(config, w.sim_set, w.zone),
    script:
        "../scripts/simulate_chunk.py"
