# The maps target on a synthetic map (README, "Analysing a HEALPix map of your own"): first
#   python -m psng.sphere data/maps/demo70.fits --rms-out data/maps/demo70_rms.fits --nside 1024 --powerlaw 20,2.3,1.0
# then
#   snakemake maps --cores 2 --configfile config/maps_demo.yaml
# Every key of a maps entry is in config/README.md.
maps:
  demo70:
    path: data/maps/demo70.fits      # K_CMB, RING, Galactic, nside 1024: CMB, the 70 GHz beam and high-zone noise, pixel-averaged sources
    units: K_CMB
    channel: 70GHz
    flux_limit_jy: 1.0               # the power law's S_lim
    rms: data/maps/demo70_rms.fits   # its (uniform) noise rms per pixel; without it the null draws the 70 GHz zones
    null_realisations: 10            # 10 Gaussian skies and their training skies (+ the 70 GHz counts below 1 Jy), 5 per job
