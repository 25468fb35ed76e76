# The workflow on a Slurm cluster, from the repository root on the login (submit) node:
#   pip install "snakemake-executor-plugin-slurm>=2.8,<3"
#   snakemake --profile profiles/slurm                                    # paper scale
#   snakemake --profile profiles/slurm --configfile config/cluster.yaml   # 10x Monte Carlo
# It works unchanged on a stock Slurm: no partition or account is set, so the plugin submits to
# the cluster's default partition (the one `sinfo` marks with *) and, without an account, tries
# the one of your last job (sacct) and else none.  What a site sets, on the command line:
#   --default-resources slurm_partition=NAME slurm_account=NAME   (qos too: --slurm-qos NAME)
# That replaces the default-resources below entirely (snakemake: a command-line option replaces
# the whole top-level key of a profile), which only matters for a rule not listed under
# set-resources: every rule of this workflow is, so its memory and run time stay.  Do not pass
# --set-resources on the command line (it replaces the whole set-resources block); edit this file
# or a copy of it instead.  profiles/default/ (cores, rerun-incomplete, ...) is read as well.
# Tested with snakemake 9.27 and snakemake-executor-plugin-slurm 2.8.0 on Slurm 22.05
# (Debian slurm-wlm, accounting off) by .ci/slurm; slurm-status-command needs plugin >= 2.3.
executor: slurm
jobs: 200
latency-wait: 60
rerun-incomplete: true
show-failed-logs: true

# Job status from squeue, which needs no accounting database: sacct exits 1 on a cluster without
# one and the run never sees a job end.  squeue keeps a finished job for MinJobAge (300 s by
# default), longer than the plugin ever waits between checks (<= 180 s); if MinJobAge is under
# 3 x the interval below and sacct exists, the plugin falls back to sacct by itself.
slurm-status-command: squeue
# Seconds to the next status check after a job has ended (then +10 s per check that finds none
# ended, up to 180 s); the plugin's default, 40, costs up to 40 s per step of the workflow.
slurm-init-seconds-before-status-checks: 10

# The full-sky Monte Carlo's jobs use their cores (ducc0's threads; the rows are the same bits on
# any number of threads, tested): 4 per sky job.
set-threads:
  sphere_sky: 4

# Fallback for a rule not listed under set-resources (runtime in minutes, memory in MB).
default-resources:
  runtime: 30
  mem_mb: 2000

# Per rule: about 3 x the peak memory (max_rss) and >= 4 x the longest run time measured by the
# rules' benchmark: files in a paper-scale run (config/config.yaml), rounded up (memory to
# 500 MB, at least 1000 MB; run time at least 10 min).  Rules whose work grows with the Monte
# Carlo (config/cluster.yaml is 10 x) are sized for that: simulate_chunk for chunks of
# 10,000 patches (<= 33 ms per patch measured: <= 6 min), and the rules that read the patch
# tables get 25 MB per MB of input (their memory grew by 4-12 MB per MB of Parquet input between
# the test and the paper scale).  Measured: max_rss MiB / s.
set-resources:
  cmb_spectrum:           # 276 / 6.2
    mem_mb: 1000
    runtime: 10
  optimal_scales:         # 120 / 1.2
    mem_mb: 1000
    runtime: 10
  counts_model:           # 167 / 1.4
    mem_mb: 1000
    runtime: 10
  hit_map:                # 190 / 9.0
    mem_mb: 1000
    runtime: 10
  fig1:                   # 185 / 1.8
    mem_mb: 1000
    runtime: 10
  rms_pool:               # 409 / 44
    mem_mb: 1500
    runtime: 10
  foreground_calibration: # 205 / 2.1
    mem_mb: 1000
    runtime: 10
  foreground_pool:        # 116 / 0.7
    mem_mb: 1000
    runtime: 10
  example_patches:        # 197 / 2.7
    mem_mb: 1000
    runtime: 10
  simulate_background:    # 146 / 5.5 (840 patches); ~6.5 ms and 10 kB more per patch: 10,000 in ~1.1 min, < 300 MB
    mem_mb: 1000
    runtime: 10
  simulate_chunk:         # 214 / 21 (1000 patches)
    mem_mb: 1000
    runtime: 20
  noise_check:            # 235 / 1.3, reads the gaussian set
    mem_mb: "max(1000, 25 * input.size_mb)"
    runtime: 10
  foreground_check:       # 207 / 1.3, reads the fit set
    mem_mb: "max(1000, 25 * input.size_mb)"
    runtime: 10
  eq14_check:             # 356 / 3.4, reads the fit set
    mem_mb: "max(1500, 25 * input.size_mb)"
    runtime: 10
  counts_check:           # aggregates rule simulate_source_counts
    mem_mb: 1000
    runtime: 10
  simulate_source_counts: # the source-only patches of counts_check and table4 (8.4 s and 26 s before they were split out)
    mem_mb: 1000
    runtime: 10
  simulate_powerlaw:      # one channel, case and zone of the known-answer sky (63 s for all of them before the split)
    mem_mb: 1000
    runtime: 20
  table1:                 # 905 / 7.4, reads every patch table
    mem_mb: "max(3000, 25 * input.size_mb)"
    runtime: 10
  table1_explained:       # 264 / 3.4, reads the power set's MHW and source rows
    mem_mb: "max(1000, 10 * input.size_mb)"
    runtime: 10
  verify_report:          # 159 / 1.5
    mem_mb: 1000
    runtime: 10
  verify:                 # no benchmark: reads results/checks/verify.csv
    mem_mb: 1000
    runtime: 10
  verify_sphere:          # reads the sphere's Table 3 per sky (small)
    mem_mb: 1000
    runtime: 10
  verify_maps:            # reads each map's cumulants.csv (small)
    mem_mb: 1000
    runtime: 10
  fig2:                   # 179 / 3.4
    mem_mb: 1000
    runtime: 10
  cumulant_fit:           # 411 / 3.3, reads the gaussian and fit sets of a channel
    mem_mb: "max(1500, 25 * input.size_mb)"
    runtime: 10
  table2:                 # 316 / 1.9, reads the fit set
    mem_mb: "max(1000, 25 * input.size_mb)"
    runtime: 10
  table3:                 # 172 / 1.5
    mem_mb: 1000
    runtime: 10
  table4:                 # aggregates rule simulate_source_counts
    mem_mb: 1000
    runtime: 30
  table5:                 # 181 / 1.3
    mem_mb: 1000
    runtime: 10
  fig3:                   # 178 / 2.7
    mem_mb: 1000
    runtime: 10
  powerlaw_check:         # 307 / 63
    mem_mb: 1000
    runtime: 10
  summary:                # no benchmark: reads results/ tables
    mem_mb: 1000
    runtime: 10
  sphere_summary:         # the summary with the sphere's section
    mem_mb: 1000
    runtime: 10
  report_pages:           # no benchmark: renders the tables as HTML
    mem_mb: 1000
    runtime: 10
  # users' HEALPix maps (target maps; measured on the synthetic nside-1024 map of config/maps_demo.yaml, max_rss MB /
  # seconds, 10 null skies in 2 jobs). map_mask, map_statistics and map_null hold full-sky maps: at nside 2048 give
  # them 4 x the memory, and map_statistics and map_null 6 x the time.
  pixel_window:           # 136 / 4.8 (nside 1024)
    mem_mb: 1000
    runtime: 10
  map_mask:               # 717 / 4.6
    mem_mb: 1500
    runtime: 10
  map_scales:             # 444 / 3.5
    mem_mb: 1000
    runtime: 10
  map_statistics:         # 1003 / 32 (9 filter columns)
    mem_mb: 2000
    runtime: 10
  map_null:               # 1217 / 516 (5 full skies and their training skies)
    mem_mb: 2500
    runtime: 30
  map_gaussianity:        # 277 / 7.4
    mem_mb: 1000
    runtime: 10
  map_cumulants:          # 288 / 5.1
    mem_mb: 1000
    runtime: 10
  map_figure:             # 214 / 3.7
    mem_mb: 1000
    runtime: 10
  # the full-sky Monte Carlo (target sphere), measured at nside 1024 on the test configuration
  # (2 skies, a loaded 2-core machine); at nside 2048 give sphere_noise and sphere_sky the
  # memory in their comments.
  sphere_spectrum:        # 266 / 10 (CAMB to l = 3071)
    mem_mb: 1000
    runtime: 10
  sphere_noise:           # 733 / 115 (nside 2048: 1540 MiB, 75 s)
    mem_mb: 2500
    runtime: 10
  sphere_scales:          # 316 / 8
    mem_mb: 1000
    runtime: 10
  sphere_sky:             # 1475 / 178 on one thread, every case of one sky (nside 2048: see benchmarks/sphere_montecarlo.py)
    mem_mb: 4500
    runtime: 15
  sphere_tables:          # 285 / 12 (2 skies per channel); reads every sky file
    mem_mb: "max(2000, 25 * input.size_mb)"
    runtime: 30
  sphere_comparison:      # 184 / 4
    mem_mb: 1000
    runtime: 10
