"""Beyond the paper: HEALPix maps on the sphere (reading, pixel window, tiling), and the
analysis of a user's map.  ``python -m psng.sphere OUT.fits`` writes a synthetic map."""
