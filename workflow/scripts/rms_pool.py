"""Pools of per-pixel noise rms maps of one channel, per noise zone, from the channel's own
scan samples binned in the 3' pixels of each patch (no interpolation)."""

import time

import numpy as np

from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.seeds import stream
from psng.sky.scanning import FocalPlane, ScanRings, ScanStrategy, hit_pool, pool_k4, rms_from_hits, zone_masks

QUANTILES = (0.001, 0.05, 0.25, 0.5, 0.75, 0.95, 0.999)

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
channel = sm.wildcards.channel
if p.scan is None:
    raise ValueError(f"config key 'instrument.{channel}.scan': the scanning noise model needs the channel's horns and sample rate")
t0 = time.perf_counter()
coarse = np.load(sm.input[0])
zones = zone_masks(coarse, p.low_zone_fraction)
patch = FlatPatch.from_config(p.patch)
strategy = ScanStrategy(**p.scanning)
focal_plane = FocalPlane.from_config(p.scan)
rings = ScanRings.build(strategy, focal_plane, stream(p.seed, "scan", channel, "ring_phase", "all", 0))
per_sample = sorted({strategy.spins_per_pointing * h.detectors for h in focal_plane.horns})
print(
    f"{channel}: {len(focal_plane.horns)} horns, {focal_plane.n_detectors} detectors, {focal_plane.sample_rate_hz} Hz "
    f"({focal_plane.samples_per_spin(strategy):.2f} samples per spin), {len(rings.axes)} pointing periods of "
    f"{strategy.spins_per_pointing} spins; weight per binned sample {per_sample}"
)
out = {}
for zone, mask in zones.items():
    rng = stream(p.seed, "noise_pool", channel, "noise", zone, 0)
    hits, centres = hit_pool(rings, coarse, mask, p.pool_size, patch, rng)
    n_zero = int((hits == 0).sum())
    q = np.quantile(hits, QUANTILES)
    print(
        f"{zone}: hits per 3' pixel, quantiles {dict(zip(QUANTILES, q.round(0).tolist(), strict=True))}; "
        f"in units of one binned sample {dict(zip(QUANTILES, (q / per_sample[0]).round(1).tolist(), strict=True))}; "
        f"zero-hit pixels {n_zero} of {hits.size} ({n_zero / hits.size:.2e})"
    )
    pool = rms_from_hits(hits, p.noise_rms[zone])
    k4, ratio = pool_k4(pool)
    print(f"{zone}: {p.pool_size} maps, mean rms {pool.mean():.4g}, 3 Var(sigma^2) = {k4.mean():.3g}, K4 / sigma^4 = {ratio.mean():.3f}")
    out[zone] = pool.astype(np.float32)
    out[f"centres_{zone}"] = centres
    out[f"hit_quantiles_{zone}"] = np.stack([np.asarray(QUANTILES), q])
    out[f"zero_hits_{zone}"] = np.int64(n_zero)
np.savez(sm.output[0], **out)  # uncompressed (random values barely compress): read by every simulation job
print(f"{time.perf_counter() - t0:.1f} s")
