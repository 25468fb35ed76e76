"""One background job: the CMB, noise and foregrounds of a chunk of patches of one set, channel
and noise zone, for the jobs of every flux limit of the set (psng.simulation.simulate.simulate_background;
the files, with their identity and digests: psng.simulation.background)."""

from psng.flatsky import FlatPatch
from psng.io import log_to
from psng.simulation.inputs import SimJob, SkyInputs
from psng.simulation.jobs import background_config, background_job
from psng.sky.instrument import Channel


def main(snakemake):
    log_to(snakemake.log[0])
    w, p, out = snakemake.wildcards, snakemake.params, snakemake.output
    channel = Channel.from_config(w.channel, p.instrument)
    patch = FlatPatch.from_config(p.patch)
    sky = SkyInputs.load(snakemake.input, channel, p.noise["model"], patch)
    job = SimJob(w.sim_set, None, w.zone, range(*p.patches))
    config = background_config(p, sim_set=w.sim_set, channel=w.channel, zone=w.zone, chunk=w.chunk)
    background_job(job, channel, patch, sky, p.seed, out.spectra, out.rows, border=p.patch["border_pixels"], config=config)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
