"""The sky and the instrument: the CMB spectrum (CAMB), the channels (beam, noise rms), the
Planck-like scan and its noise, the point sources and their counts, the Galactic foregrounds."""
