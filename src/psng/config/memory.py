"""The memory of the jobs that grow with the configuration, estimated from the plan before any job.

:func:`job_memory` is arithmetic on the shapes the jobs allocate; :func:`psng.config.schema.check`
refuses a configuration whose largest job would not fit the machine.
"""

from __future__ import annotations

import math

from psng.config.models import noise_model_for
from psng.config.plan import patch_counts
from psng.labels import SIM_SETS

__all__ = ["SIMULATE_BYTES_PER_PIXEL", "ROW_BYTES_PER_PATCH", "job_memory"]


#: Peak bytes per patch pixel of a simulate_chunk (or simulate_background) job, besides the pools it
#: reads: the scratch spectra and maps of :mod:`psng.simulation.simulate`, the filters' transfer
#: functions and the DWT (tests/test_config.py holds the estimate to tracemalloc's peak of the job).
SIMULATE_BYTES_PER_PIXEL = 90
#: Bytes of the rows of one patch in a job's table (up to 57 rows, one per product, of about 180 B
#: in pandas; :data:`psng.io.PATCH_SCHEMA`).
ROW_BYTES_PER_PATCH = 12_000


def _memory_sizes(config: dict) -> dict:
    """The sizes that the memory of the jobs grows with, by the config key that sets each."""
    patches = max(n for s in SIM_SETS for n in patch_counts(config, s).values())
    sizes = {"patch.npix": config["patch"]["npix"], "chunk_size": min(config["chunk_size"], patches)}
    scanning = config["noise"].get("scanning")
    if scanning and any(noise_model_for(config, ch) == "scanning" for ch in config["channels"]):
        hours = 24.0 * scanning["duration_days"]
        sizes |= {
            "noise.scanning.nside": scanning["nside"],
            "noise.scanning.samples_per_ring": scanning["samples_per_ring"],
            "noise.scanning.pool_size": scanning["pool_size"],
            "noise.scanning.step_hours": math.ceil(hours / scanning["step_hours"]),  # spin-axis positions
            "noise.scanning.repointing_hours": math.ceil(hours / scanning["repointing_hours"]),  # pointing periods
        }
    fg = config["foregrounds"]
    if fg["enabled"]:
        bands = math.ceil((90.0 - fg["regions"]["b_min_deg"]) / fg["regions"]["band_deg"])
        sizes |= {
            "foregrounds.regions.band_deg": 2 * bands,  # regions (bands, north and south)
            "foregrounds.realisations_per_region": fg["realisations_per_region"],
            "foregrounds.regions.box_factor": fg["regions"]["box_factor"],
            "foregrounds.components": len(fg["components"]),
        }
    return sizes


def _memory_terms(sizes: dict) -> dict:
    """rule -> [(B per unit, factors, what)]: the largest arrays of each kind of job, a term's bytes
    the coefficient times the product of ``sizes[key] ** power`` over its factors ``(key, power)``."""
    npix, chunk = ("patch.npix", 2), ("chunk_size", 1)
    sim = [
        (SIMULATE_BYTES_PER_PIXEL, [npix], f"{SIMULATE_BYTES_PER_PIXEL} B x npix^2 of scratch maps and spectra"),
        (ROW_BYTES_PER_PATCH, [chunk], f"{ROW_BYTES_PER_PATCH / 1e3:g} kB of rows x patches per job"),
    ]
    jobs = {}
    if "noise.scanning.nside" in sizes:
        sky, pool = ("noise.scanning.nside", 2), ("noise.scanning.pool_size", 1)
        sim.append((12, [pool, npix], "12 B x pool_size x npix^2 of rms maps (float32 read as float64)"))
        # psng.sky.scanning.hit_map: the map (float64) and np.bincount's (int64) of 12 nside^2
        # pixels; x, y, z and the pixels of a batch of 64 rings; the spin axis and its ring bases
        jobs["hit_map"] = [
            (16 * 12, [sky], "16 B x 12 nside^2 of the hit map"),
            (64 * 64, [("noise.scanning.samples_per_ring", 1)], "64 rings x samples_per_ring x 64 B"),
            (72, [("noise.scanning.step_hours", 1)], "72 B x spin-axis positions (duration_days x 24 / step_hours)"),
        ]
        # psng.sky.rms_pool.rms_pools: the hits (int64, stacked from a list), the rms (float64 and
        # its float32 copy) of every map of a zone; the pointing periods' axes, bases and phases
        jobs["rms_pool"] = [
            (10 * 12, [sky], "10 B x 12 nside^2 of the coarse hit map and its zone masks"),
            (40, [pool, npix], "40 B x pool_size x npix^2 of hits and rms maps"),
            (80, [("noise.scanning.repointing_hours", 1)], "80 B x pointing periods (duration_days x 24 / repointing_hours)"),
        ]
    if "foregrounds.components" in sizes:
        maps = [("foregrounds.regions.band_deg", 1), ("foregrounds.realisations_per_region", 1), npix]
        sim.append((16, maps, "16 B x foreground maps (regions x realisations_per_region) x npix^2"))
        # psng.sky.foregrounds.RegionFields.draw: every component's unit fields (float64), the box's
        # spectrum and multipoles; the pool's maps at the channel's frequency
        jobs["foreground_pool"] = [
            (8, [("foregrounds.components", 1), *maps], "8 B x components x foreground maps x npix^2"),
            (16, maps, "16 B x foreground maps x npix^2 of the pool"),
            (40, [("foregrounds.regions.box_factor", 2), npix], "40 B x (box_factor npix)^2 of the periodic box"),
        ]
    jobs["simulate_chunk"] = sim
    return jobs


def job_memory(config: dict, floors: dict | None = None) -> dict[str, dict]:
    """The memory of the largest arrays of each kind of job that grows with the configuration.

    An estimate from the shapes the jobs allocate (the terms' coefficients are those of the code
    in :mod:`psng.simulation.simulate`, :mod:`psng.sky.scanning`, :mod:`psng.sky.rms_pool` and
    :mod:`psng.sky.foregrounds`; tests/test_config.py holds them to tracemalloc's peak), without
    the interpreter and its libraries (a constant per job). Jobs whose memory does not grow with the configuration
    (tables, figures) are left out, as is the sphere (``sphere.nside`` is 1024 or 2048).

    Parameters
    ----------
    config : dict
        The validated configuration.
    floors : dict, optional
        Config key -> the smallest value of the size it sets (the schema's ``minimum``; default
        and for a key not in it, 1), against which the key to blame is chosen.

    Returns
    -------
    dict
        Rule -> ``bytes`` (the estimate, B), ``what`` (its largest term, in words) and ``key``:
        the config key to blame, among the factors of the largest term the one furthest above its
        floor (``(size / floor) ** power`` largest).
    """
    sizes, floors = _memory_sizes(config), floors or {}
    out = {}
    for rule, terms in _memory_terms(sizes).items():
        values = [(coef * math.prod(sizes[k] ** n for k, n in factors), factors, what) for coef, factors, what in terms]
        total = sum(v for v, _, _ in values)
        _, factors, what = max(values, key=lambda v: v[0])
        key = max(factors, key=lambda f: (sizes[f[0]] / floors.get(f[0], 1)) ** f[1])[0]
        out[rule] = {"bytes": total, "what": what, "key": key}
    return out
