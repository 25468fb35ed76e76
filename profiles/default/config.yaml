# Laptop / workstation defaults, picked up automatically by `snakemake` in this directory.
cores: 2
rerun-incomplete: true
show-failed-logs: true
