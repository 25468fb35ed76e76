# Small configuration for tests and a quick look: the same science, few patches.
seed: 7

cosmology: {ombh2: 0.024, omh2: 0.14, h: 0.72, ns: 0.99, tau: 0.166, amplitude: 0.9}

patch: {npix: 256, pixel_arcmin: 3.0, border_pixels: 0}

channels: [70GHz, 100GHz]

instrument:
  70GHz:
    {frequency_ghz: 70.0, fwhm_arcmin: 14.0, noise_rms: {high: 3.51e-5, low: 2.19e-5},
     scan: {sample_rate_hz: 78.8, horns: [{name: LFI-18, ring_radius_deg: 87.20, phase_deg: 2.46, detectors: 2},
                                          {name: LFI-23, ring_radius_deg: 87.20, phase_deg: -2.46, detectors: 2},
                                          {name: LFI-19, ring_radius_deg: 87.77, phase_deg: 1.55, detectors: 2},
                                          {name: LFI-22, ring_radius_deg: 87.77, phase_deg: -1.55, detectors: 2},
                                          {name: LFI-20, ring_radius_deg: 88.10, phase_deg: 0.63, detectors: 2},
                                          {name: LFI-21, ring_radius_deg: 88.10, phase_deg: -0.63, detectors: 2}]}}
  100GHz:
    {frequency_ghz: 100.0, fwhm_arcmin: 9.5, noise_rms: {high: 1.35e-5, low: 8.68e-6},
     scan: {sample_rate_hz: 180.3737, horns: [{name: 100-1, ring_radius_deg: 86.30, phase_deg: 0.60, detectors: 2},
                                              {name: 100-4, ring_radius_deg: 86.30, phase_deg: -0.60, detectors: 2},
                                              {name: 100-2, ring_radius_deg: 85.90, phase_deg: 0.90, detectors: 2},
                                              {name: 100-3, ring_radius_deg: 85.90, phase_deg: -0.90, detectors: 2}]}}

noise:
  model: scanning
  scanning: {nside: 64, duration_days: 426.0, step_hours: 6.0, samples_per_ring: 2048, opening_angle_deg: 85.0,
             cycloid_amplitude_deg: 7.0, cycloid_period_days: 182.625, low_zone_fraction: 0.3333, pool_size: 4,
             repointing_hours: 1.0, spin_rpm: 1.0, ring_phase: random}   # the coarse hit map is coarser, the 3' hits are not

foregrounds:        # as config/config.yaml (see docs/models.md)
  enabled: true
  model: paper_table2
  regions: {b_min_deg: 30.0, band_deg: 10.0, box_factor: 1}
  realisations_per_region: 1
  components:
    synchrotron: {frequency_ghz: 23.0, alpha: 2.9, amplitude: {units: K_RJ, f_sky: 0.5, rms_uk: 20.0, fwhm_deg: 1.0},
                  sed: {kind: power_law, beta: -3.0}, contrast: 0.3}
    freefree: {frequency_ghz: 53.0, alpha: 3.0, amplitude: {units: K_RJ, f_sky: 0.5, rms_uk: 5.3, fwhm_deg: 7.0},
               sed: {kind: power_law, beta: -2.15}, contrast: 0.5}
    dust: {frequency_ghz: 100.0, alpha: 2.9, amplitude: {units: K_CMB, f_sky: 0.66, d_ell_uk2: 7.0, ell_pivot: 200},
           sed: {kind: modified_blackbody, beta: 1.9, t_dust_k: 18.0}, contrast: 0.5}
  calibration: {target: data/paper/table2_component_cumulants.csv, contrast_bounds: [0.05, 10.0], k3_tolerance: 1.5}

source_counts: {model: paper_fit, s_min_jy: 1.0e-3, s_max_jy: 10.0}

counts_models:
  paper_fit:
    kind: cumulant_fit
    target: data/paper/table3_cumulant_fit.csv
    columns: k3_ps
    s_knee_jy: 0.1
    faint_end_table: "data/source_counts/dezotti2005/radio_counts_{frequency}GHz.txt"
  dezotti2005: {kind: table, table: "data/source_counts/dezotti2005/radio_counts_{frequency}GHz.txt"}

flux_limits_jy: [0.5, 1.0]

reporting:          # Table 4's model-separation rows: those of the paper's (1.0, 0.7, 0.5, 0.3 Jy) simulated here
  separation_flux_limits_jy: [1.0, 0.5]

daubechies: [db2, db4]   # DWT wavelets of the Gaussianity tests (PyWavelets names: db2 = 4 taps, db4 = 8 taps)

tests:              # section 3: the one-sided skewness and kurtosis tests (Table 1, Figure 2)
  significance: 0.05               # thresholds s_5, k_5: 95th percentile of the gaussian set
  per_zone_thresholds: false       # true: each noise zone its own threshold
  confidence: 0.68                 # binomial interval of each power
  interval: wilson                 # or clopper-pearson
  half_sky_rule: nearest           # critical count: tail closest to the significance (the paper's), or strict (<=)
  half_sky_detection_probability: 0.945   # the paper's 0.95 to two figures: it calls P = 0.947 a detection

powerlaw_check:     # known answer: sources from dn/dS = A S^-alpha through the cumulant fit and eqs 32-34
  amplitude: 20.0                  # Jy^(alpha-1) sr^-1, close to the paper's Table 5
  alpha: 2.3
  flux_limits_jy: [1.0, 0.7]
  half_skies: 4
  tolerance_errors: 4.0            # as config.yaml; with 4 half skies (t, 3 dof: 3 % false failures per quantity)
                                   # `snakemake verify` measures little here: results/summary.md gives its rates

sphere:             # beyond the paper: the Monte Carlo on the whole sphere, `snakemake sphere --cores 2` (not in `all`)
  nside: 1024       # 3.4' pixels (the paper's scale); 2048 supported
  skies: 2          # full skies per channel, each with every case; config/cluster.yaml: the paper's 1000
  b_min_deg: 30.0   # the kept sky |b| >= 30 deg: half the sphere (the paper's half sky)
  region_nside: 4   # regions: the 80 nside-4 superpixels wholly in the kept sky, 214.9 deg^2 each
  fit_offsets_arcmin: [-1.0, 0.0, 1.0]   # cumulant fit on the sphere: R_opt + these, as scales.fit_offsets_arcmin
  foregrounds: true # in nosources and the flux-limit cases
  iterations: 3     # Jacobi iterations of map analyses (healpy's map2alm default)

cumulant_fit:       # section 4.1: what is subtracted from the filtered cumulants before the GLS fit (eqs 24-25)
  estimator: gaussian_total        # the gaussian set's mean total K3, K4 (unbiased); noise_only: the paper's

scales:
  noise_zone_weights: {high: 2, low: 1}
  fit_offsets_arcmin: [-1.0, 0.0, 1.0]

sets:
  gaussian: {high: 24, low: 12}   # enough for the 9 x 9 covariance matrices C, D of the cumulant fit
  power: {high: 6, low: 3}
  fit: {half_skies: 2, high: 4, low: 2}

chunk_size: 5
