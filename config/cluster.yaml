# Ten times the paper's Monte Carlo, for a cluster (see profiles/slurm/config.yaml):
#   snakemake --profile profiles/slurm --configfile config/cluster.yaml
# Merged over config/config.yaml key by key: everything not named here is the paper's.
sets:
  gaussian: {high: 6670, low: 3330}          # 10,000 CMB + noise patches (the paper: 1000)
  power: {high: 6670, low: 3330}             # 10,000 per flux limit, and for nosources
  fit: {half_skies: 100, high: 84, low: 42}  # 100 half skies of the paper's 84 + 42 patches (it: 10)

# One job per set, channel, case and zone: 3330 to 8400 patches, 2 x (1 + 11 + 10) x 2 = 88 simulate_chunk
# jobs (a run's cost per patch and case: results/summary.md, "Run cost").
chunk_size: 10000

# The full-sky Monte Carlo at the paper's 1000 realisations per case (each sky holds every case):
#   snakemake sphere --profile profiles/slurm --configfile config/cluster.yaml
# One sphere_sky job per channel and sky: 2 x 1000 jobs (sizes in profiles/slurm/config.yaml, from
# the benchmark records of a run of the default config).
sphere:
  skies: 1000
