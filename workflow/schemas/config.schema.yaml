$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the psng workflow (see config/README.md for every key).  Cross-key rules
  (channels defined in `instrument`, flux limits in whole mJy and below s_max_jy) are checked
  by psng.config.schema.check after this schema; NaN and inf are refused before it (they pass
  every range).  Every number has a finite range, whose reason is in its description (which a
  message for a value out of range quotes); the physical ones are plausibility ranges, wide
  around the Planck values, that catch a value in the wrong unit.
type: object
additionalProperties: false
required: [seed, cosmology, patch, channels, instrument, noise, foregrounds, source_counts, counts_models, flux_limits_jy, tests, powerlaw_check, cumulant_fit, scales, sets, chunk_size]
$defs:
  channel:  # psng.labels.CHANNEL_PATTERN, anchored (tests/test_config.py)
    type: string
    pattern: "^[0-9]+GHz$"
  zone_counts:
    type: object
    additionalProperties: false
    required: [high, low]
    properties:
      high: {type: integer, minimum: 1}
      low: {type: integer, minimum: 1}
  zone_rms:
    type: object
    additionalProperties: false
    required: [high, low]
    properties:
      high: {type: number, exclusiveMinimum: 0, maximum: 1.0e-2, description: &rms_range "dimensionless Delta T / T per 3' pixel (Planck ~1e-5); above 1e-2 (27 mK) it looks like uK, not dT/T"}
      low: {type: number, exclusiveMinimum: 0, maximum: 1.0e-2, description: *rms_range}
properties:
  seed:
    type: integer
    minimum: 0
    description: root entropy of every random stream
  cosmology:
    type: object
    additionalProperties: false
    required: [ombh2, omh2, h, ns, tau, amplitude]
    properties:
      ombh2: {type: number, minimum: 0.005, maximum: 0.1, description: "Omega_b h^2 (BBN and the CMB: 0.022); below 0.005 CAMB's reionisation does not converge, above 0.1 baryons would outweigh the measured matter"}
      omh2: {type: number, exclusiveMinimum: 0, maximum: 1, description: "Omega_m h^2, baryons + CDM (measured 0.14); 1 is Omega_m = 1 at h = 1"}
      h: {type: number, minimum: 0.2, maximum: 1.5, description: "H0 / (100 km/s/Mpc), dimensionless (0.72, not 72); measured 0.67-0.74"}
      ns: {type: number, exclusiveMinimum: 0, maximum: 2, description: "scalar spectral index (measured 0.965, WMAP-1 0.99); above 2 CAMB's halofit fails"}
      tau: {type: number, minimum: 0, maximum: 0.5, description: "optical depth to reionisation (WMAP-1 0.166, Planck 0.054); 0.5 is reionisation at z ~ 40, before the first stars (CAMB fails above ~0.9)"}
      amplitude: {type: number, exclusiveMinimum: 0, maximum: 5, description: "WMAP-1 amplitude A, A_s = 2.95e-9 A (measured 0.9); above ~6.8 CAMB's lensing refuses the spectrum"}
  patch:
    type: object
    additionalProperties: false
    required: [npix, pixel_arcmin]
    properties:
      npix: {type: integer, minimum: 8, multipleOf: 2, description: "pixels on a side (the paper: 256); the memory of the largest jobs, checked against the machine's, bounds it"}
      pixel_arcmin: {type: number, minimum: 0.5, maximum: 60, description: "pixel side, arcmin (the paper: 3'); below 0.5' the Fourier grid reaches l > 30000, above 60' a pixel is wider than any Planck beam (33')"}
      border_pixels: {type: integer, minimum: 0, default: 0}
  channels:
    type: array
    minItems: 1
    uniqueItems: true
    items: {$ref: "#/$defs/channel"}
  instrument:
    type: object
    minProperties: 1
    propertyNames: {$ref: "#/$defs/channel"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [frequency_ghz, fwhm_arcmin, noise_rms]
      properties:
        frequency_ghz: {type: number, minimum: 1, maximum: 1000, description: "GHz (Planck: 30-857); outside 1 GHz - 1 THz no CMB channel (and no counts table)"}
        fwhm_arcmin: {type: number, minimum: 0.5, maximum: 600, description: "beam FWHM, arcmin, not deg (Planck 5'-33', WMAP 13'-53', COBE-DMR 420')"}
        noise_rms: {$ref: "#/$defs/zone_rms"}
        noise_model:
          enum: [null, uniform, scanning]
          default: null
          description: "this channel's noise model, in place of noise.model (null: noise.model)"
        scan:
          type: object
          additionalProperties: false
          required: [sample_rate_hz, horns]
          description: "the channel's scan, for hits per 3' pixel (noise.model scanning; sources in docs/models.md)"
          properties:
            sample_rate_hz: {type: number, exclusiveMinimum: 0, maximum: 1000, description: "samples per second of each detector, Hz (Planck LFI 32.5-78.8, HFI 180.4); 1 kHz samples a 1 rpm scan every 0.4', far finer than any beam"}
            horns:
              type: array
              minItems: 1
              items:
                type: object
                additionalProperties: false
                required: [name, ring_radius_deg, phase_deg, detectors]
                properties:
                  name: {type: string}
                  ring_radius_deg: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 180, description: "angle from the spin axis (scan-circle radius)"}
                  phase_deg: {type: number, minimum: -180, maximum: 180, description: "phase along the scan circle relative to the line of sight"}
                  detectors: {type: integer, minimum: 1, description: "radiometers or bolometers on the horn's beam centre"}
  noise:
    type: object
    additionalProperties: false
    required: [model]
    properties:
      model: {enum: [uniform, scanning]}
      scanning:
        type: object
        additionalProperties: false
        required: [nside, duration_days, step_hours, samples_per_ring, opening_angle_deg, cycloid_amplitude_deg, cycloid_period_days, low_zone_fraction, pool_size, repointing_hours, spin_rpm, ring_phase]
        properties:
          nside: {type: integer, minimum: 16, description: "HEALPix resolution of the coarse hit map (Figure 1, zones); the memory of rule hit_map, checked against the machine's, bounds it"}
          duration_days: {type: number, exclusiveMinimum: 0, maximum: 3650, description: "mission length, days (the paper: 426; Planck flew 1554); 10 years at most"}
          step_hours: {type: number, minimum: 1.0e-3, maximum: 720, description: "time between spin-axis positions of the coarse hit map, hours; from 3.6 s (a twentieth of a 1 rpm spin) to 30 days (the spin axis moves 30 deg)"}
          samples_per_ring: {type: integer, minimum: 16, description: "points per scan circle of the coarse hit map"}
          opening_angle_deg: {type: number, exclusiveMinimum: 0, maximum: 90, description: "boresight of the coarse hit map"}
          cycloid_amplitude_deg: {type: number, minimum: 0, maximum: 90, description: "deg (Planck: 7.5); beyond 90 deg the spin axis would point at the Sun"}
          cycloid_period_days: {type: number, exclusiveMinimum: 0, maximum: 3650, description: "days (Planck: half a year); at most the longest mission"}
          low_zone_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "fraction of the sky, the most observed, that forms the low-noise zone (the deep ring: about 1/3)"}
          pool_size: {type: integer, minimum: 1}
          repointing_hours: {type: number, exclusiveMinimum: 0, maximum: 24, description: "pointing period, hours; repointing_hours x 60 x spin_rpm whole spins (Planck: 0.7-1 h); a day at most (the Sun moves 1 deg a day)"}
          spin_rpm: {type: number, exclusiveMinimum: 0, maximum: 10, description: "revolutions per minute (Planck 1, WMAP 0.46); at 10 rpm the boresight moves 60 deg/s, 20' between samples at 180 Hz, more than a beam"}
          ring_phase: {enum: [random, synchronous], description: "sub-sample phase of each pointing period's sample grid"}
    if: {properties: {model: {const: scanning}}}
    then: {required: [scanning]}
  foregrounds:
    type: object
    additionalProperties: false
    required: [enabled, model, regions, realisations_per_region, components]
    description: "Galactic foregrounds of the power and fit sets (psng.sky.foregrounds; sources in docs/models.md)"
    properties:
      enabled: {type: boolean}
      model: {enum: [paper_table2, literature], description: "literature: the components as given; paper_table2: their contrast and amplitude fitted per channel to Table 2 (psng.sky.foreground_calibration)"}
      calibration:
        type: object
        additionalProperties: false
        required: [target, contrast_bounds, k3_tolerance]
        description: "the paper_table2 calibration: per channel one contrast (every component) and one amplitude factor"
        properties:
          target: {type: string, description: "CSV of the paper's Table 2: its galactic_foregrounds K3, K4 (after the beam) are the targets"}
          contrast_bounds: {type: array, items: {type: number, exclusiveMinimum: 0, maximum: 100, description: "a contrast sigma_I / <I>, dimensionless (the literature: 0.3-1); 100 is a log-normal of sigma_ln 3"}, minItems: 2, maxItems: 2, description: "range of contrasts searched, [low, high]"}
          k3_tolerance: {type: number, minimum: 1, maximum: 10, description: "where no contrast in the bounds gives the target |K3|/K4^(3/4): K4 is fitted and |K3| accepted within this factor of its target (a factor of 10 accepts a K3 of another order)"}
      regions:
        type: object
        additionalProperties: false
        required: [b_min_deg, band_deg]
        properties:
          b_min_deg: {type: number, minimum: 0, exclusiveMaximum: 90, description: "lowest |b| of the regions, deg"}
          band_deg: {type: number, exclusiveMinimum: 0, maximum: 90, description: "width of each latitude band, deg (one region per band and hemisphere; 90: one per hemisphere)"}
          box_factor: {type: integer, minimum: 1, default: 1, description: "fields drawn on a periodic box this many patch sides wide, the patch cut from its centre"}
      realisations_per_region: {type: integer, minimum: 1, description: "maps per region (the paper: 1)"}
      components:
        type: object
        minProperties: 1
        propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
        additionalProperties:
          type: object
          additionalProperties: false
          required: [frequency_ghz, alpha, amplitude, sed, contrast]
          properties:
            frequency_ghz: {type: number, minimum: 0.1, maximum: 5000, description: "reference frequency of the amplitude, GHz: from Haslam's 0.408 to IRAS 100 um (3000)"}
            alpha: {type: number, minimum: 0, maximum: 5, description: "C_l ∝ l^-alpha (Galactic foregrounds: 2-3.5); 0 is white, 5 steeper than any measured"}
            amplitude:
              type: object
              additionalProperties: false
              required: [units, f_sky]
              properties:
                units: {enum: [K_CMB, K_RJ]}
                f_sky: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "sky fraction the amplitude was measured on (|b| above arcsin(1 - f_sky))"}
                d_ell_uk2: {type: number, exclusiveMinimum: 0, maximum: 1.0e+16, description: "D_l = l(l+1)C_l/2pi at ell_pivot, uK^2, not K^2; (100 K)^2 at most: the high-latitude sky is ~20 K at 408 MHz"}
                ell_pivot: {type: number, minimum: 1, maximum: 1.0e+5, description: "the multipole of d_ell_uk2; no foreground spectrum is measured beyond l = 1e5 (0.1')"}
                rms_uk: {type: number, exclusiveMinimum: 0, maximum: 1.0e+8, description: "rms in a Gaussian beam of fwhm_deg, uK, not K; 100 K at most: the high-latitude sky is ~20 K at 408 MHz"}
                fwhm_deg: {type: number, exclusiveMinimum: 0, maximum: 180, description: "deg, not arcmin (half the sphere at most)"}
                ell_min: {type: integer, minimum: 1, default: 2}
              oneOf:
                - required: [d_ell_uk2, ell_pivot]
                - required: [rms_uk, fwhm_deg]
            sed:
              type: object
              additionalProperties: false
              required: [kind, beta]
              properties:
                kind: {enum: [power_law, modified_blackbody]}
                beta: {type: number, minimum: -5, maximum: 5, description: "T_A ∝ nu^beta (power_law: synchrotron -3, free-free -2.1) or emissivity index (modified_blackbody: 1.5-2)"}
                t_dust_k: {type: number, exclusiveMinimum: 0, maximum: 1500, description: "dust temperature, K (Galactic: 15-25 K); grains sublimate at ~1500 K"}
              if: {properties: {kind: {const: modified_blackbody}}}
              then: {required: [t_dust_k]}
            contrast: {type: number, minimum: 0, maximum: 100, description: "sigma_I / <I> of the log-normal transform, dimensionless (0: Gaussian; the literature 0.3-1; 100 is a log-normal of sigma_ln 3)"}
            latitude_exponent: {type: number, minimum: 0, maximum: 5, default: 1.0, description: "power ∝ csc^(2p)|b| (a plane-parallel slab: 1); 5 makes b = 30 deg 1000 times the pole"}
    if: {properties: {model: {const: paper_table2}}}
    then: {required: [calibration]}
  source_counts:
    type: object
    additionalProperties: false
    required: [model, s_min_jy, s_max_jy]
    properties:
      model: {type: string, description: "the entry of counts_models the Monte Carlo draws from"}
      fallback_model:
        type: string
        default: dezotti2005
        description: "the entry of counts_models drawn from instead, for a channel that `model` does not cover (a cumulant_fit model whose target has no row at the channel's frequency); a table or power_law model"
      s_min_jy: {type: number, minimum: 1.0e-7, maximum: 100, description: &s_range "Jy, not mJy: from 0.1 uJy (where the counts tables start) to 100 Jy (no extragalactic source at 30-217 GHz is brighter)"}
      s_max_jy: {type: number, exclusiveMinimum: 0, maximum: 100, description: *s_range}
  counts_models:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [kind]
      properties:
        kind: {enum: [table, power_law, cumulant_fit]}
        table: {type: string, description: "table: path with {frequency} for the channel frequency in GHz"}
        amplitude: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, description: &a_range "power_law: A of dn/dS = A S^-alpha, Jy^(alpha-1) sr^-1 (Table 5: 20-30); 1e4 is 3e6 sources per patch above 1 mJy at alpha 2.3"}
        alpha: {type: number, minimum: 0, maximum: 5, description: "power_law: slope (radio counts 1.5-2.5, Euclidean 2.5)"}
        target: {type: string, description: "cumulant_fit: a paper table of K3, K4 against flux limit"}
        columns: {enum: [k3_ps, k3], default: k3_ps, description: "cumulant_fit: which K3 (and K4) columns"}
        s_knee_jy: {type: number, exclusiveMinimum: 0, maximum: 100, description: "cumulant_fit: faint-end knee, Jy (as source_counts.s_max_jy, 100 Jy at most)"}
        faint_end_table: {type: ["string", "null"], default: null, description: "cumulant_fit: table whose shape the counts follow below the knee (null: none)"}
      allOf:
        - if: {properties: {kind: {const: table}}}
          then: {required: [table]}
        - if: {properties: {kind: {const: power_law}}}
          then: {required: [amplitude, alpha]}
        - if: {properties: {kind: {const: cumulant_fit}}}
          then: {required: [target, s_knee_jy]}
  flux_limits_jy:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: 0, maximum: 100, description: &flux_range "a flux limit, Jy, not mJy (at most source_counts.s_max_jy, itself at most 100 Jy)"}
  daubechies:
    type: array
    uniqueItems: true
    items: {type: string, pattern: "^db[0-9]+$"}
    default: []
    description: "Daubechies wavelets (PyWavelets names) whose periodic DWT of the total map enters the tests"
  tests:
    type: object
    additionalProperties: false
    required: [significance, per_zone_thresholds, confidence, interval, half_sky_rule, half_sky_detection_probability]
    properties:
      significance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "size of the one-sided tests, a probability (the paper: 0.05)"}
      per_zone_thresholds: {type: boolean}
      confidence: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "level of the binomial interval of each power, a probability (0.68)"}
      interval: {enum: [wilson, clopper-pearson]}
      half_sky_rule: {enum: [nearest, strict]}
      half_sky_detection_probability: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, description: "the probability that counts as a detection in the half-sky argument (0.945)"}
  powerlaw_check:
    type: object
    additionalProperties: false
    required: [amplitude, alpha, flux_limits_jy, half_skies, tolerance_errors]
    properties:
      amplitude: {type: number, exclusiveMinimum: 0, maximum: 1.0e+4, description: *a_range}
      alpha: {type: number, exclusiveMinimum: 1, exclusiveMaximum: 4, description: "slope of the known answer's power law (Table 5: 2.1-2.4); K3 of eq. 30 needs alpha < 4 (its integral from S = 0), the number of sources above S alpha > 1"}
      flux_limits_jy:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 100, description: *flux_range}
      half_skies: {type: integer, minimum: 2}
      tolerance_errors:
        type: number
        exclusiveMinimum: 0
        maximum: 10
        description: "a mean over half skies passes within this many errors of the mean (half-sky rms / sqrt(half skies)) of the truth (4 with 50 half skies: Student's t with 49 dof gives 2e-4 false failures per quantity; beyond 10 no bias the tables could show fails)"
  sphere:
    type: object
    additionalProperties: false
    description: "beyond the paper: the Monte Carlo on the whole sphere (snakemake sphere; not in all)"
    default: {}
    properties:
      nside:
        enum: [1024, 2048]
        default: 1024
        description: "HEALPix resolution of the simulated maps (1024: 3.4' pixels, the paper's scale; the MHW optimum needs the beam resolved, lmax = 3 nside - 1)"
      skies: {type: integer, minimum: 2, maximum: 100000, default: 2, description: "full skies per channel, each with every case (gaussian, nosources, each flux limit)"}
      b_min_deg: {type: number, minimum: 0, exclusiveMaximum: 80, default: 30.0, description: "Galactic mask: pixels at |b| < b_min_deg are not used by any statistic"}
      region_nside:
        enum: [2, 4, 8, 16]
        default: 4
        description: "the regions are the superpixels of this nside wholly in the kept sky (4: 214.9 deg^2, 14.7 deg on a side)"
      fit_offsets_arcmin:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: -5, maximum: 5, description: "arcmin from R_opt on the sphere (3'-15' at the Planck beams)"}
        default: [-1.0, 0.0, 1.0]
        description: "scales of the cumulant fit, R_opt + offset (arcmin); must include 0 (the tests' scale)"
      foregrounds: {type: boolean, default: true, description: "Galactic foregrounds in the nosources and flux-limit cases (never in gaussian)"}
      iterations: {type: integer, minimum: 0, maximum: 10, default: 3, description: "Jacobi iterations of the analysis of pixel maps (healpy's map2alm iter)"}
  verify:
    type: object
    additionalProperties: false
    description: "snakemake verify: the checks that can fail the run (psng.analysis.verify); the known answer's tolerance is powerlaw_check.tolerance_errors"
    default: {}
    properties:
      tolerance_errors:
        type: number
        exclusiveMinimum: 0
        maximum: 10
        default: 4.0
        description: "a cell of the counts, eq. 14, noise and foreground checks fails beyond this many errors of the mean of its prediction (4: 6e-5 false failures per cell for a normal law; at most 6 % summed over the ~570 cells of a paper-scale run, a loose bound as the cells of one flux limit share their sources; results/summary.md gives each check's)"
  cumulant_fit:
    type: object
    additionalProperties: false
    required: [estimator]
    properties:
      estimator:
        enum: [gaussian_total, noise_only]
        default: gaussian_total
        description: "subtracted before the GLS fit: the gaussian set's mean total (CMB + noise) filtered K3, K4, or its mean noise K3, K4 (the paper's)"
  scales:
    type: object
    additionalProperties: false
    required: [noise_zone_weights, fit_offsets_arcmin]
    properties:
      noise_zone_weights:
        type: object
        additionalProperties: false
        required: [high, low]
        properties:
          high: {type: number, minimum: 0, maximum: 1000, description: &w_range "a relative weight (only the ratio matters: 1000 to 1 is one zone alone)"}
          low: {type: number, minimum: 0, maximum: 1000, description: *w_range}
      fit_offsets_arcmin:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: -30, maximum: 30, description: "arcmin from R_opt (3'-15' at the Planck beams); 30' is over two of the paper's widest beams (14') away"}
  reporting:
    description: the flux limits that tables, checks and figures report (defaults as the paper's tables)
    type: object
    additionalProperties: false
    default: {}
    properties:
      flux_limits_jy:
        description: "Table 2's rows (those of them simulated) and the counts-model check (rule counts_check)"
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 100, description: *flux_range}
        default: [1.0, 0.5, 0.1]
      fit_flux_limit_jy:
        description: "Figure 3: the power laws fitted at this flux limit, Jy (one of flux_limits_jy)"
        type: number
        exclusiveMinimum: 0
        maximum: 100
        default: 1.0
      fig3_counts_model:
        description: "Figure 3's first panel, the paper's figure: the counts the power laws are drawn against (an entry of counts_models, a table or power_law model; the paper's: the De Zotti et al. 2005 counts). Its second panel draws them against the counts the run simulated"
        type: string
        default: dezotti2005
      separation_flux_limits_jy:
        description: "Table 4's Markdown page: the flux limits of its model-separation rows (each one of flux_limits_jy)"
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 100, description: *flux_range}
        default: [1.0, 0.7, 0.5, 0.3]
  maps:
    description: >
      HEALPix maps to analyse (`snakemake --cores 2 maps`; not part of `all`): the section 3 tests
      and the section 4 fit on the sphere, on the regions and the whole kept sky of each map,
      against Gaussian full skies processed like it
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_][A-Za-z0-9_.-]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [path, units, channel, flux_limit_jy]
      properties:
        path: {type: string, minLength: 1, description: "HEALPix FITS map (RING or NESTED as its header says), Galactic, nside >= 512"}
        units: {enum: [K_CMB, dT_T], description: "CMB thermodynamic kelvin or Delta T / T (the rms map's too)"}
        channel: {$ref: "#/$defs/channel", description: "a simulated channel: beam, frequency, noise zones and counts model"}
        flux_limit_jy: {type: number, exclusiveMinimum: 0, maximum: 100, description: "sources above it are assumed removed (eqs 32-34; the training skies' limit), Jy"}
        mask: {type: ["string", "null"], default: null, description: "HEALPix mask of the map's nside, 1 = keep"}
        rms: {type: ["string", "null"], default: null, description: "noise rms per HEALPix pixel (map units); null: the channel's zones"}
        b_min_deg: {type: number, minimum: 0, maximum: 80, default: 30.0, description: "Galactic cut: pixels at |b| < b_min are not kept"}
        region_nside:
          enum: [2, 4, 8, 16]
          default: 4
          description: "the regions are the superpixels of this nside wholly in the kept sky (4: 214.9 deg^2)"
        sampling:
          enum: [pixel_averaged, pixel_centres]
          default: pixel_averaged
          description: "pixel_averaged: a pixel is the mean of the sky over it (a Planck map; window b_l w_l); pixel_centres: the beam-convolved sky at its centre (b_l)"
        iterations: {type: integer, minimum: 0, maximum: 10, default: 3, description: "Jacobi iterations of the analysis of the map and its null (healpy's map2alm iter)"}
        fit_offsets_arcmin:
          type: array
          minItems: 1
          uniqueItems: true
          items: {type: number, minimum: -5, maximum: 5, description: "arcmin from the map's R_opt (3'-15' at the Planck beams)"}
          default: [-1.0, 0.0, 1.0]
          description: "scales of the cumulant fit, R_opt + offset (arcmin); must include 0 (the tests' scale)"
        null_realisations: {type: integer, minimum: 2, default: 20, description: "Gaussian full skies of the null, each with a training sky (+ sources)"}
        realisations_per_job: {type: integer, minimum: 1, default: 5, description: "full skies per null job"}
  sets:
    type: object
    additionalProperties: false
    required: [gaussian, power, fit]
    properties:
      gaussian: {$ref: "#/$defs/zone_counts"}
      power: {$ref: "#/$defs/zone_counts"}
      fit:
        type: object
        additionalProperties: false
        required: [half_skies, high, low]
        properties:
          half_skies: {type: integer, minimum: 1}
          high: {type: integer, minimum: 1, description: "high-noise patches per half sky"}
          low: {type: integer, minimum: 1, description: "low-noise patches per half sky"}
  chunk_size:
    type: integer
    minimum: 1
    description: patches per job (machinery; results do not depend on it)
  share_background:
    type: boolean
    default: true
    description: >-
      draw each patch's CMB, noise and foregrounds once per set, for all its flux limits (rule
      simulate_background, files kept under results/background); false: every case's job draws its own (machinery;
      results do not depend on it)
