# Metadata for the Snakemake workflow catalog (https://snakemake.github.io/snakemake-workflow-catalog)
usage:
  mandatory-flags:
    desc: >-
      None: `snakemake --cores 2` runs the paper-scale Monte Carlo and writes every table and figure
      (config/config.yaml); `--configfile config/test.yaml` is the small configuration.
    flags: ""
  software-stack-deployment:
    conda: true
  report: true
