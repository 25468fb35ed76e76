"""Optimal scales of MHW1-3 for one channel (maximum of the amplification, eqs 6-7)."""

import json

from psng.config.models import optimal_scales_of
from psng.filters.wavelets import beam_sigma_arcmin, mixed_noise_variance
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.spectra import read_cl

log_to(snakemake.log[0])  # noqa: F821
params = snakemake.params  # noqa: F821
patch = FlatPatch.from_config(params.patch)
inst = params.instrument
weights = params.scales["noise_zone_weights"]
noise_variance = mixed_noise_variance(inst["noise_rms"], weights)
gamma = beam_sigma_arcmin(inst["fwhm_arcmin"])
# a failed search is raised naming the config key to change (patch.npix, scales.fit_offsets_arcmin)
cl = read_cl(snakemake.input.cl)  # noqa: F821
scales = optimal_scales_of(patch, cl, snakemake.wildcards.channel, inst["fwhm_arcmin"], noise_variance, params.scales["fit_offsets_arcmin"])  # noqa: F821
result = {
    "channel": snakemake.wildcards.channel,  # noqa: F821
    "fwhm_arcmin": inst["fwhm_arcmin"],
    "gamma_arcmin": gamma,
    "noise_rms_mixed": noise_variance**0.5,
    "noise_zone_weights": weights,
    **scales,
}
print(json.dumps(result, indent=2))
with open(snakemake.output[0], "w") as f:  # noqa: F821
    json.dump(result, f, indent=2)
