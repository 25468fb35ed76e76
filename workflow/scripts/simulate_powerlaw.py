"""One job of the known-answer check: the fit set's patches of one channel, flux limit and noise
zone, with sources from the exact power law dn/dS = A S^-alpha (psng.analysis.recovery)."""

from psng.analysis.recovery import powerlaw_counts, powerlaw_job, simulate_powerlaw
from psng.flatsky import FlatPatch
from psng.io import log_to, write_table
from psng.labels import case_flux_limit
from psng.simulation.inputs import SkyInputs
from psng.simulation.jobs import job_record
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    w, p = snakemake.wildcards, snakemake.params
    channel = Channel.from_config(w.channel, p.instrument)
    patch = FlatPatch.from_config(p.patch)
    sky = SkyInputs.load(snakemake.input, channel, p.noise_model, patch)
    job = powerlaw_job(case_flux_limit(w.case), w.zone, p.check["half_skies"], p.patches_per_half_sky)
    counts = powerlaw_counts(p.check, p.flux_range["s_min_jy"], p.flux_range["s_max_jy"])
    table = simulate_powerlaw(job, channel, patch, sky, counts, p.seed)
    print(f"{channel.name} {job.case} {job.zone}: {len(job.patches)} patches, {table.num_rows} rows")
    patches = [job.patches.start, job.patches.stop]
    record = job_record(p, sky, sim_set=job.sim_set, channel=w.channel, case=w.case, zone=w.zone, patches=patches)
    write_table(table, snakemake.output[0], record)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
