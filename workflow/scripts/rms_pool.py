"""Pools of per-pixel noise rms maps of one channel, per noise zone, from the channel's own
scan samples binned in the 3' pixels of each patch (no interpolation; psng.sky.rms_pool.rms_pools),
with the channel, the job's configuration and every array's SHA-256 (psng.integrity)."""

from psng.flatsky import FlatPatch
from psng.integrity import job_identity, load_npy, save_npz
from psng.io import log_to
from psng.sky.rms_pool import rms_pools


def main(snakemake):
    log_to(snakemake.log[0])
    p = snakemake.params
    pools = rms_pools(
        load_npy(snakemake.input.hits, snakemake.input.digest),  # checked against its digest
        snakemake.wildcards.channel,
        FlatPatch.from_config(p.patch),
        p.seed,
        p.scanning,
        p.scan,
        p.noise_rms,
        p.low_zone_fraction,
        p.pool_size,
    )
    identity = job_identity(p, channel=snakemake.wildcards.channel)
    save_npz(snakemake.output[0], identity, **pools)  # uncompressed (random values barely compress): read by every simulation job


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
