"""One job of the known-answer check: the fit set's patches of one channel, flux limit and noise
zone, with sources from the exact power law dn/dS = A S^-alpha (psng.analysis.recovery)."""

from psng.analysis.recovery import powerlaw_counts, powerlaw_job, simulate_powerlaw
from psng.labels import case_flux_limit
from psng.outputs.io import log_to, write_table
from psng.simulation.simulate import SkyInputs

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
w, p = sm.wildcards, sm.params
channel, patch, sky = SkyInputs.for_rule(sm, p.noise_model)
job = powerlaw_job(case_flux_limit(w.case), w.zone, p.check["half_skies"], p.patches_per_half_sky)
counts = powerlaw_counts(p.check, p.flux_range["s_min_jy"], p.flux_range["s_max_jy"])
table = simulate_powerlaw(job, channel, patch, sky, counts, p.seed)
print(f"{channel.name} {job.case} {job.zone}: {len(job.patches)} patches, {table.num_rows} rows")
record = dict(sm.params.items())
record.update(sim_set=job.sim_set, channel=w.channel, case=w.case, zone=w.zone, patches=[job.patches.start, job.patches.stop])
record["scales"] = {k: v for k, v in sky.scales.items() if k.startswith("mhw")}
write_table(table, sm.output[0], record)
