"""psng: point-source non-Gaussianity in CMB maps.

A reproduction of Argüeso et al., "Statistical analysis of undetected point sources in
CMB maps" (MNRAS 2006, astro-ph/0609348).  Subpackages by concern, modules named after the
concepts of the paper, in layers: a module imports only from its own layer or the ones above
it in this list (tests/test_structure.py; the picture: ``docs/architecture.md``; the API:
``docs/api.md``).

The vocabulary (importing nothing of the package but each other)

- :mod:`psng.labels`      the shared names: sets, cases (400mJy <-> 0.4 Jy), zones, filters, rows
- :mod:`psng.units`       unit conversions, the flux-to-temperature factor g(x) (eq. 28)
- :mod:`psng.seeds`       named random streams
- :mod:`psng.flatsky`     the flat 12.8 deg patch, its Fourier grid, Gaussian fields, C_l on the grid
- :mod:`psng.paper`       the paper's published tables, by name
- :mod:`psng.config.plan` the plan of the Monte Carlo: jobs, patches and files

:mod:`psng.filters`: the filters and the statistics of a filtered map

- :mod:`psng.filters.wavelets`   beam (eq. 4), Mexican Hat Wavelet Family (eqs 1-3, 5),
                                 amplification and optimal scales (eqs 6-7)
- :mod:`psng.filters.statistics` cumulants, skewness (eq. 8) and kurtosis (eq. 9) of maps

The files

- :mod:`psng.io`          the Parquet layout of the patch files, their checks, logs, figures
- :mod:`psng.integrity`   the checked intermediate files: identity and SHA-256 digests, verified on read

The analytic relations

- :mod:`psng.theory`      C_mn (eq. 15), filtered cumulants (eqs 12-14), skewness and kurtosis
                          factors (eqs 18-23), source cumulants (eqs 27, 29), the power law
                          (eqs 26, 30-34)

:mod:`psng.sky`: the sky and the instrument

- :mod:`psng.sky.spectra`     the CMB angular power spectrum from CAMB
- :mod:`psng.sky.instrument`  a channel (beam, eq. 4; noise rms) and its noise model
- :mod:`psng.sky.scanning`    the simulated scan: its hit maps and noise zones (Figure 1)
- :mod:`psng.sky.rms_pool`    the rms-map pools of the noise zones, from the scan's hits
- :mod:`psng.sky.noise`       white noise from a per-pixel rms map
- :mod:`psng.sky.sources`     Poisson point sources in a patch (eq. 28)
- :mod:`psng.sky.counts`      extragalactic source-count models dn/dS
- :mod:`psng.sky.counts_calibration` counts models fitted to the paper's K3_ps, K4_ps (eqs 27, 29)
- :mod:`psng.sky.foregrounds` the synthetic Galactic foreground sky and its region pool
- :mod:`psng.sky.foreground_calibration` the paper_table2 foreground model (Table 2)

:mod:`psng.simulation`: one job of the flat Monte Carlo

- :mod:`psng.simulation.inputs`      what a job simulates: its sky inputs and its patches
- :mod:`psng.simulation.products`    the rows a patch records (filters, scales, Daubechies bands)
- :mod:`psng.simulation.simulate`    patches -> filtered maps -> statistics, one Parquet file
- :mod:`psng.simulation.jobs`        a simulation job as a rule runs it
- :mod:`psng.simulation.background`  the files of a background job (the sky the flux limits share)
- :mod:`psng.simulation.examples`    the example patches of the figure

:mod:`psng.analysis`: the science of the tables

- :mod:`psng.analysis.power`        thresholds, power, the half-sky argument (section 3)
- :mod:`psng.analysis.power_table`  Table 1 and Figure 2 from the patch rows
- :mod:`psng.analysis.cumulant_fit` the GLS fit of section 4.1 (eqs 24-25) and eqs 32-34 (Tables 2-5)
- :mod:`psng.analysis.validation`, :mod:`psng.analysis.recovery`  the checks: eqs 13, 14, 27,
                                    29 on the simulations, the counts models (Table 4), the noise and
                                    the foregrounds, the known answer

:mod:`psng.sphere`: beyond the paper, HEALPix maps

- :mod:`psng.sphere.healpix`  HEALPix pixels (nside, pixel size, lmax), the noise zones per pixel
                              and the Gaussian full-sky null (``python -m psng.sphere`` writes a synthetic map)
- :mod:`psng.sphere.fitsio`   HEALPix FITS files: headers, maps, pixels read in place, writing
- :mod:`psng.sphere.windows`  the pixel window w_l and the Gaussian beam b_l
- :mod:`psng.sphere.checks`   whether a ``maps.<name>`` entry is an analysable CMB map
- :mod:`psng.sphere.maps`     the tests and the fit on a user's map
- :mod:`psng.sphere.filters`  the MHW family on the sphere: one l-space kernel (filter x beam x
                              pixel window), harmonic filtering, optimal scales (eqs 6-7) and
                              the eq. 14 factors on the sphere
- :mod:`psng.sphere.sources`  point sources on HEALPix maps: exact positions, pixel-averaged or
                              at pixel centres

:mod:`psng.config`: the workflow's configuration

- :mod:`psng.config.schema`  the file: schema, defaults, rules across keys (``python -m psng.config``)
- :mod:`psng.config.models`  the models a channel's sky is drawn from, with their fallbacks

:mod:`psng.outputs`: what the workflow writes for readers

- :mod:`psng.outputs.markdown`  Markdown tables and number formatting
- :mod:`psng.outputs.tables`    Tables 1-5 (CSV, Parquet, the paper-layout pages) and Figures 2, 3
- :mod:`psng.outputs.summary`   ``results/summary.md``
- :mod:`psng.outputs.report`    the report's HTML pages (Markdown by markdown-it-py)
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
