"""The paper_table2 foreground calibration of one channel (psng.sky.foreground_calibration):
contrast and amplitude factor fitted to the paper's Table 2 foreground K3, K4 after the beam."""

import json

from psng.config.models import foreground_model_of
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.sky.foreground_calibration import calibrate, read_table2_target
from psng.sky.foregrounds import RegionFields
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
patch = FlatPatch.from_config(p.patch)
components, regions = foreground_model_of({"foregrounds": p.sky})
channel = Channel.from_config(sm.wildcards.channel, p.beam)
fields = RegionFields.draw(components, regions, patch, p.seed, p.sky["realisations_per_region"], p.sky["regions"]["box_factor"])
beam = channel.beam_transfer(patch)
target_k3, target_k4 = read_table2_target(sm.input.target, channel.frequency_ghz)
result = calibrate(
    fields,
    channel.frequency_ghz,
    beam,
    target_k3,
    target_k4,
    tuple(p.calibration["contrast_bounds"]),
    k3_tolerance=p.calibration["k3_tolerance"],
)
r = result
how = f"exact (roots in the bounds: {list(r.roots)})" if r.exact else "closest in the bounds: K4 fitted, |K3| not reached"
print(f"{channel.name}: contrast {r.contrast:.6g} (every component), amplitude factor {r.amplitude_factor:.6g}; {how}")
print(f"  pool expectation after the beam: rms {r.rms_uk:.2f} uK,", end=" ")
print(f"K3 {r.k3:.4g} (target {r.target_k3:.4g}), K4 {r.k4:.4g} (target {r.target_k4:.4g})")
print(f"  literature model: rms {r.literature_rms_uk:.2f} uK, K3 {r.literature_k3:.4g}, K4 {r.literature_k4:.4g}")
print(f"  region maps: K3 {r.region_k3_min:.3g} to {r.region_k3_max:.3g}, K4 {r.region_k4_min:.3g} to {r.region_k4_max:.3g}")
print(f"  K3 sign: {r.k3_sign}")
with open(sm.output[0], "w") as f:
    json.dump({"model": "paper_table2", "channel": channel.name, "target_file": str(sm.input.target), **r.to_dict()}, f, indent=1)
