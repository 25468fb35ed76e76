"""The Galactic-foreground region maps of one channel (psng.sky.foregrounds): the literature
model as configured, or (paper_table2) with the channel's calibrated contrast and amplitude."""

import json

import numpy as np

from psng.config.models import foreground_model_of
from psng.filters.statistics import cumulants
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.foregrounds import ForegroundPool, RegionFields
from psng.units import T_CMB_K

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
patch = FlatPatch.from_config(p.patch)
components, regions = foreground_model_of({"foregrounds": p.sky})
fields = RegionFields.draw(components, regions, patch, p.seed, p.sky["realisations_per_region"], p.sky["regions"]["box_factor"])
if p.model == "paper_table2":
    with open(sm.input.calibration[0]) as f:
        cal = json.load(f)
    print(f"model paper_table2: contrast {cal['contrast']:.6g} for every component, amplitude factor {cal['amplitude_factor']:.6g}")
    maps = fields.maps(p.frequency_ghz, contrast=cal["contrast"], amplitude_factor=cal["amplitude_factor"])
else:
    print("model literature: the components as configured")
    maps = fields.maps(p.frequency_ghz)
pool = ForegroundPool(maps, fields.weights, fields.names)
for name, m, wt in zip(pool.names, maps, pool.weights, strict=True):
    k2, k3, k4 = cumulants(m)[:3]
    shape = f"skewness {k3 / k2**1.5:.2f}, excess kurtosis {k4 / k2**2:.2f}"
    print(f"{name}: weight {wt:.3f}, pixel rms {np.sqrt(k2) * T_CMB_K * 1e6:.2f} uK, {shape}")
pool.save(sm.output[0])
