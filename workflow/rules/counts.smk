# Source-count models: built once per model and channel (tables read, fits to the paper's cumulants done).


rule counts_model:
    input:
        counts_inputs,
    output:
        "results/counts/{counts_model}/{channel}.json",
    log:
        "results/logs/counts_model/{counts_model}/{channel}.log",
    benchmark:
        "results/benchmarks/counts_model/{counts_model}/{channel}.tsv"
    conda:
        "../../envs/psng.yaml"
    params:
        spec=lambda w: config["counts_models"][w.counts_model],
        flux_range=flux_range(),
        frequency_ghz=lambda w: frequency_ghz(w.channel),
        patch=patch_geometry(),
    script:
        "../scripts/counts_model.py"
