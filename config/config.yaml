# Paper-scale configuration: Argueso et al. (2006), sections 3 and 4.  Every key is described
# in config/README.md and validated by workflow/schemas/config.schema.yaml.
seed: 20060913

cosmology:          # WMAP-1 power-law LCDM (Spergel et al. 2003), the paper's "standard model"
  ombh2: 0.024
  omh2: 0.14
  h: 0.72
  ns: 0.99
  tau: 0.166
  amplitude: 0.9    # WMAP-1 A; A_s = 2.95e-9 A at k = 0.05/Mpc (see psng.sky.spectra)

patch:
  npix: 256
  pixel_arcmin: 3.0
  border_pixels: 0  # pixels dropped on each side before statistics (periodic patches: none)

channels: [70GHz, 100GHz]

instrument:         # section 3 and its footnote: Planck LFI 70 GHz and HFI 100 GHz
  70GHz:
    frequency_ghz: 70.0
    fwhm_arcmin: 14.0
    noise_rms: {high: 3.51e-5, low: 2.19e-5}   # mean rms per 3' pixel, Delta T / T
    scan:           # hits per 3' pixel (noise.model scanning); sources: docs/models.md, "Anisotropic noise"
      sample_rate_hz: 78.8   # LFI 70 GHz
      horns:        # Leahy et al. 2010 Table 1: scan-circle radius rho, phase along the circle; M + S radiometers
        - {name: LFI-18, ring_radius_deg: 87.20, phase_deg: 2.46, detectors: 2}
        - {name: LFI-23, ring_radius_deg: 87.20, phase_deg: -2.46, detectors: 2}
        - {name: LFI-19, ring_radius_deg: 87.77, phase_deg: 1.55, detectors: 2}
        - {name: LFI-22, ring_radius_deg: 87.77, phase_deg: -1.55, detectors: 2}
        - {name: LFI-20, ring_radius_deg: 88.10, phase_deg: 0.63, detectors: 2}
        - {name: LFI-21, ring_radius_deg: 88.10, phase_deg: -0.63, detectors: 2}
  100GHz:
    frequency_ghz: 100.0
    fwhm_arcmin: 9.5
    noise_rms: {high: 1.35e-5, low: 8.68e-6}
    scan:
      sample_rate_hz: 180.3737   # HFI
      horns:        # 4 horns x 2 PSBs (a, b); 1/4 and 2/3 share a scan line; positions ASSUMED (docs/models.md)
        - {name: 100-1, ring_radius_deg: 86.30, phase_deg: 0.60, detectors: 2}
        - {name: 100-4, ring_radius_deg: 86.30, phase_deg: -0.60, detectors: 2}
        - {name: 100-2, ring_radius_deg: 85.90, phase_deg: 0.90, detectors: 2}
        - {name: 100-3, ring_radius_deg: 85.90, phase_deg: -0.90, detectors: 2}
  # The other Planck channels (not in `channels`: config/planck_all.yaml simulates all six). Beams: the
  # Blue Book (ESA-SCI(2005)1); noise_rms: the 70 (LFI) or 100 GHz (HFI) zone rms times the Blue Book ratio of
  # sensitivity x FWHM (per 3' pixel); sources of every number: config/README.md and docs/models.md.
  30GHz:
    frequency_ghz: 30.0
    fwhm_arcmin: 33.0
    noise_rms: {high: 3.52e-5, low: 2.20e-5}   # 70 GHz x (2.0 x 33) / (4.7 x 14)
    noise_model: uniform   # the scan leaves some of its 3' pixels unobserved (32.5 Hz, 2 horns): docs/models.md
    scan:
      sample_rate_hz: 32.5   # LFI 30 GHz
      horns:        # Leahy et al. 2010 Table 1: matched pair LFI-28 (leading) / LFI-27; M + S radiometers
        - {name: LFI-28, ring_radius_deg: 88.90, phase_deg: 1.93, detectors: 2}
        - {name: LFI-27, ring_radius_deg: 88.90, phase_deg: -1.93, detectors: 2}
  44GHz:
    frequency_ghz: 44.0
    fwhm_arcmin: 24.0
    noise_rms: {high: 3.46e-5, low: 2.16e-5}   # 70 GHz x (2.7 x 24) / (4.7 x 14)
    noise_model: uniform   # the scan leaves some of its 3' pixels unobserved (46.5 Hz, 3 horns): docs/models.md
    scan:
      sample_rate_hz: 46.5   # LFI 44 GHz
      horns:        # Leahy et al. 2010 Table 1: LFI-24 alone; matched pair LFI-26 (leading) / LFI-25
        - {name: LFI-24, ring_radius_deg: 89.05, phase_deg: 0.00, detectors: 2}
        - {name: LFI-26, ring_radius_deg: 82.59, phase_deg: 4.43, detectors: 2}
        - {name: LFI-25, ring_radius_deg: 82.59, phase_deg: -4.43, detectors: 2}
  143GHz:
    frequency_ghz: 143.0
    fwhm_arcmin: 7.1
    noise_rms: {high: 8.88e-6, low: 5.71e-6}   # 100 GHz x (2.2 x 7.1) / (2.5 x 9.5)
    scan:
      sample_rate_hz: 180.3737   # HFI
      horns:        # 4 PSB horns (a, b) + 4 SWB horns (1 bolometer), 12 bolometers; positions ASSUMED (docs/models.md)
        - {name: 143-1, ring_radius_deg: 85.70, phase_deg: 0.35, detectors: 2}
        - {name: 143-3, ring_radius_deg: 85.70, phase_deg: -0.35, detectors: 2}
        - {name: 143-2, ring_radius_deg: 85.30, phase_deg: 0.35, detectors: 2}
        - {name: 143-4, ring_radius_deg: 85.30, phase_deg: -0.35, detectors: 2}
        - {name: 143-5, ring_radius_deg: 84.90, phase_deg: 0.70, detectors: 1}
        - {name: 143-6, ring_radius_deg: 84.90, phase_deg: -0.70, detectors: 1}
        - {name: 143-7, ring_radius_deg: 84.50, phase_deg: 0.70, detectors: 1}
        - {name: 143-8, ring_radius_deg: 84.50, phase_deg: -0.70, detectors: 1}
  217GHz:
    frequency_ghz: 217.0
    fwhm_arcmin: 5.0
    noise_rms: {high: 1.36e-5, low: 8.77e-6}   # 100 GHz x (4.8 x 5.0) / (2.5 x 9.5)
    scan:
      sample_rate_hz: 180.3737   # HFI
      horns:        # 4 SWB horns (1 bolometer) + 4 PSB horns (a, b), 12 bolometers; positions ASSUMED (docs/models.md)
        - {name: 217-1, ring_radius_deg: 85.50, phase_deg: 0.90, detectors: 1}
        - {name: 217-2, ring_radius_deg: 85.50, phase_deg: -0.90, detectors: 1}
        - {name: 217-3, ring_radius_deg: 85.10, phase_deg: 0.90, detectors: 1}
        - {name: 217-4, ring_radius_deg: 85.10, phase_deg: -0.90, detectors: 1}
        - {name: 217-5, ring_radius_deg: 84.70, phase_deg: 0.25, detectors: 2}
        - {name: 217-7, ring_radius_deg: 84.70, phase_deg: -0.25, detectors: 2}
        - {name: 217-6, ring_radius_deg: 84.30, phase_deg: 0.25, detectors: 2}
        - {name: 217-8, ring_radius_deg: 84.30, phase_deg: -0.25, detectors: 2}

noise:
  model: scanning   # rms maps from the scanning strategy (or: uniform, the zone's rms everywhere)
  scanning:         # section 3: 1 rpm, boresight 85 deg from the spin axis, 7 deg cycloid, 14 months
    nside: 256
    duration_days: 426.0
    step_hours: 1.0
    samples_per_ring: 8192
    opening_angle_deg: 85.0
    cycloid_amplitude_deg: 7.0
    cycloid_period_days: 182.625
    low_zone_fraction: 0.3333   # the deep ring covers about a third of the sky
    pool_size: 40               # rms maps per channel and zone
    repointing_hours: 1.0       # pointing period: the spin axis steps ~2.5' every hour, 60 circles per step
    spin_rpm: 1.0
    ring_phase: random          # sub-sample phase of each pointing period's samples (or: synchronous)

foregrounds:        # section 3: Galactic synchrotron, free-free and dust at b > 30 deg in 12 regions
  enabled: true     # in the power and fit sets (never in the gaussian CMB + noise set)
  model: paper_table2   # paper_table2: the components below calibrated on Table 2; literature: as given
  regions: {b_min_deg: 30.0, band_deg: 10.0, box_factor: 1}   # 6 latitude bands x 2 hemispheres, area-weighted
  realisations_per_region: 1                   # the paper: one map per region
  components:       # sources of every number: docs/models.md, "Galactic foregrounds"
    synchrotron:    # amplitude ASSUMED (no high-latitude value found); negligible at 70-100 GHz
      frequency_ghz: 23.0
      alpha: 2.9                       # Giardino et al. 2001, |b| > 20 deg
      amplitude: {units: K_RJ, f_sky: 0.5, rms_uk: 20.0, fwhm_deg: 1.0}
      sed: {kind: power_law, beta: -3.0}   # Bennett et al. 2003, halo
      contrast: 0.3                    # ASSUMED
    freefree:
      frequency_ghz: 53.0
      alpha: 3.0                       # Kogut et al. 1996a
      amplitude: {units: K_RJ, f_sky: 0.5, rms_uk: 5.3, fwhm_deg: 7.0}   # Kogut et al. 1996a, |b| > 30 deg
      sed: {kind: power_law, beta: -2.15}  # Dobler & Finkbeiner 2008
      contrast: 0.5                    # ASSUMED
    dust:
      frequency_ghz: 100.0
      alpha: 2.9                       # Miville-Deschenes et al. 2007, 100 um cirrus
      amplitude: {units: K_CMB, f_sky: 0.66, d_ell_uk2: 7.0, ell_pivot: 200}  # Planck 2015 likelihood prior
      sed: {kind: modified_blackbody, beta: 1.9, t_dust_k: 18.0}   # Kogut et al. 1996a, |b| > 30 deg
      contrast: 0.5                    # ASSUMED (sigma ∝ <I>: Miville-Deschenes et al. 2007)
  calibration:      # model paper_table2: per channel, one contrast (every component) and one amplitude factor
    target: data/paper/table2_component_cumulants.csv   # fitted to its galactic_foregrounds K4 and |K3| after the beam
    contrast_bounds: [0.05, 10.0]     # range searched for the contrast
    k3_tolerance: 1.5                 # if no contrast gives K3/K4^(3/4) exactly: K4 fitted, |K3| accepted within this factor

source_counts:      # the counts the Monte Carlo draws from: an entry of counts_models
  model: paper_fit
  s_min_jy: 1.0e-3  # flux range of the simulated sources (the same for every model)
  s_max_jy: 10.0

counts_models:      # every model is built once per channel by the counts_model rule
  paper_fit:        # the counts the paper simulated: a log-parabola fitted to its Table 3 K3_ps, K4_ps
    kind: cumulant_fit
    target: data/paper/table3_cumulant_fit.csv
    columns: k3_ps
    s_knee_jy: 0.1  # below the lowest flux limit: the shape of the public De Zotti counts
    faint_end_table: data/source_counts/dezotti2005/radio_counts_{frequency}GHz.txt
  dezotti2005:      # the public De Zotti et al. (2005) model counts, "Total" column
    kind: table
    table: data/source_counts/dezotti2005/radio_counts_{frequency}GHz.txt
  toffolatti_standin:  # stand-in for Toffolatti et al. (1998): fitted to the paper's Table 4
    kind: cumulant_fit
    target: data/paper/table4_toffolatti_cumulants.csv
    columns: k3_ps
    s_knee_jy: 0.1
    faint_end_table: data/source_counts/dezotti2005/radio_counts_{frequency}GHz.txt

flux_limits_jy: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]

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
  half_skies: 50                   # of the fit set's size (84 + 42 patches): enough that a 10 % alpha bias at 100 GHz
                                   # and 1 Jy fails with probability >= 0.9; at 70 GHz the gaussian set's size limits it
                                   # (results/summary.md, "Checks that can fail the run"; docs/models.md)
  tolerance_errors: 4.0            # means within this many errors of the mean (rms / sqrt(half skies)) of the truth:
                                   # 2e-4 false failures per quantity (t, 49 dof), 0.7 % over the 32 of `snakemake verify`

verify:             # `snakemake verify --cores 2` fails where a check does (psng.analysis.verify)
  tolerance_errors: 4.0            # counts, eq. 14, noise, foreground checks: cells within 4 errors of the mean

sphere:             # beyond the paper: the Monte Carlo on the whole sphere, `snakemake sphere --cores 2` (not in `all`)
  nside: 1024       # 3.4' pixels (the paper's scale); 2048 supported
  skies: 2          # full skies per channel, each with every case (2: a run for a laptop); config/cluster.yaml: the paper's 1000
  b_min_deg: 30.0   # the kept sky |b| >= 30 deg: half the sphere (the paper's half sky)
  region_nside: 4   # regions: the 80 nside-4 superpixels wholly in the kept sky, 214.9 deg^2 each
  fit_offsets_arcmin: [-1.0, 0.0, 1.0]   # cumulant fit on the sphere: R_opt + these, as scales.fit_offsets_arcmin
  foregrounds: true # in nosources and the flux-limit cases
  iterations: 3     # Jacobi iterations of map analyses (healpy's map2alm default)

cumulant_fit:       # section 4.1: what is subtracted from the filtered cumulants before the GLS fit (eqs 24-25)
  estimator: gaussian_total        # the gaussian set's mean total K3, K4 (unbiased); noise_only: the paper's

scales:
  noise_zone_weights: {high: 2, low: 1}   # noise mix of the background spectrum for R_opt
  fit_offsets_arcmin: [-1.0, 0.0, 1.0]    # scales of the cumulant fit around R_opt

sets:
  gaussian: {high: 667, low: 333}         # CMB + noise: null distribution and covariance
  power: {high: 667, low: 333}            # per flux limit: power of the tests
  fit: {half_skies: 10, high: 84, low: 42}  # per flux limit: ten half skies of 126 patches

chunk_size: 1000    # patches per job; results do not depend on it
share_background: true  # CMB, noise, foregrounds drawn once for all flux limits; results do not depend on it
