"""One Monte Carlo job: a chunk of patches of one set, channel, case and noise zone
(psng.simulation.jobs.chunk_job)."""

from psng.flatsky import FlatPatch
from psng.io import log_to, write_table
from psng.simulation.inputs import SimJob, SkyInputs
from psng.simulation.jobs import background_config, chunk_job, job_record
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    w, p = snakemake.wildcards, snakemake.params
    channel = Channel.from_config(w.channel, p.instrument)
    patch = FlatPatch.from_config(p.patch)
    sky = SkyInputs.load(snakemake.input, channel, p.noise["model"], patch)
    job = SimJob(w.sim_set, w.case, w.zone, range(*p.patches), p.half_sky_size)
    # the CMB, noise and foregrounds of the patches from the set's background job (none: drawn
    # here), which must be the files of the background job of this configuration and chunk
    border, background = p.patch["border_pixels"], snakemake.input.background
    expected = background_config(p, sim_set=w.sim_set, channel=w.channel, zone=w.zone, chunk=w.chunk)
    kw = dict(daubechies=p.daubechies, border=border, background_files=background, background_config=expected)
    table = chunk_job(job, channel, patch, sky, p.seed, **kw)
    record = job_record(p, sky, sim_set=w.sim_set, channel=w.channel, case=w.case, zone=w.zone)
    write_table(table, snakemake.output[0], record)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
