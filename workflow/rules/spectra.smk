# The CMB power spectrum (CAMB) and the optimal wavelet scales (eqs 6-7).


rule cmb_spectrum:
    output:
        "results/spectra/cmb_lensed_tt.txt",
    log:
        "results/logs/cmb_spectrum.log",
    benchmark:
        "results/benchmarks/cmb_spectrum.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        cosmology=config["cosmology"],
        patch=patch_geometry(),
    script:
        "../scripts/cmb_spectrum.py"


rule optimal_scales:
    input:
        cl=rules.cmb_spectrum.output[0],
    output:
        report(
            "results/scales/{channel}.json",
            caption="../report/scales.rst",
            category="Optimal scales",
        ),
    log:
        "results/logs/optimal_scales/{channel}.log",
    benchmark:
        "results/benchmarks/optimal_scales/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        patch=patch_geometry(),
        instrument=lambda w: instrument(w.channel, ("fwhm_arcmin", "noise_rms")),
        scales=config["scales"],
    script:
        "../scripts/optimal_scales.py"
