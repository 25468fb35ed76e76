"""One Monte Carlo job: a chunk of patches of one set, channel, case and noise zone."""

import os
import time

from psng.outputs.io import log_to, write_table
from psng.simulation.simulate import BackgroundFiles, SimJob, SkyInputs, simulate_chunk

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
w, p = sm.wildcards, sm.params
channel, patch, sky = SkyInputs.for_rule(sm, p.noise["model"])
job = SimJob(w.sim_set, w.case, w.zone, range(*p.patches), p.half_sky_size)
# the CMB, noise and foregrounds of the patches, from the set's background job (or none: drawn here)
background = BackgroundFiles(*sm.input.background) if sm.input.background else None

t0 = time.perf_counter()
table = simulate_chunk(job, channel, patch, sky, p.seed, daubechies=p.daubechies, border=p.patch["border_pixels"], background=background)
elapsed = time.perf_counter() - t0
if background is not None:
    background.close()
n = len(job.patches)
threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
how = "background read" if background else "background drawn"
ms = 1e3 * elapsed / n
print(f"{n} patches, {table.num_rows} rows in {elapsed:.2f} s ({ms:.2f} ms per patch, {how}; OPENBLAS_NUM_THREADS={threads})")
record = dict(sm.params.items())
record.update(sim_set=w.sim_set, channel=w.channel, case=w.case, zone=w.zone)
record["scales"] = {k: v for k, v in sky.scales.items() if k.startswith("mhw")}
write_table(table, sm.output[0], record)
