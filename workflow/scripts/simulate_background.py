"""One background job: the CMB, noise and foregrounds of a chunk of patches of one set, channel
and noise zone, for the jobs of every flux limit of the set (psng.simulation.simulate.simulate_background)."""

import time

from psng.outputs.io import log_to
from psng.simulation.simulate import SimJob, SkyInputs, simulate_background

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
w, p = sm.wildcards, sm.params
channel, patch, sky = SkyInputs.for_rule(sm, p.noise["model"])
job = SimJob(w.sim_set, None, w.zone, range(*p.patches))

t0 = time.perf_counter()
simulate_background(job, channel, patch, sky, p.seed, sm.output.spectra, sm.output.rows, border=p.patch["border_pixels"])
elapsed = time.perf_counter() - t0
n = len(job.patches)
print(f"{n} patches in {elapsed:.2f} s ({1e3 * elapsed / n:.2f} ms per patch)")
