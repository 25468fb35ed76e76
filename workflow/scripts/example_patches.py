"""One example patch per channel: each component as observed, the total, and the total after MHW2."""

import matplotlib
import numpy as np

from psng.flatsky import FlatPatch
from psng.labels import case_label
from psng.outputs.io import log_to
from psng.simulation.simulate import SimJob, SkyInputs, example_maps
from psng.sky.instrument import Channel

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
patch = FlatPatch.from_config(p.patch)
job = SimJob("fit", case_label(p.flux_limit_jy), "high", range(1))
panels = [
    ("cmb", "CMB * beam"),
    ("noise", "noise"),
    ("foregrounds", "Galactic foregrounds * beam"),
    ("sources", f"sources < {p.flux_limit_jy:g} Jy * beam"),
    ("total", "total"),
    ("total_mhw2", "total, MHW2 at R_opt"),
]
fig, axes = plt.subplots(len(p.channels), len(panels), figsize=(3.2 * len(panels), 3.3 * len(p.channels)), squeeze=False)
# the rms-map pools, in channel order, of the channels with scanning noise only
pools = iter(sm.input.noise)
for row, name in enumerate(p.channels):
    channel = Channel.from_config(name, p.instrument[name])
    scanning = p.noise_models[name] == "scanning"
    sky = SkyInputs.from_files(
        cl=sm.input.cl,
        scales=sm.input.scales[row],
        channel=channel,
        noise_model=p.noise_models[name],
        patch=patch,
        counts=sm.input.counts[row],
        noise_pool=next(pools) if scanning else None,
        foregrounds=sm.input.foregrounds[row] if sm.input.foregrounds else None,
    )
    maps = example_maps(job, channel, patch, sky, p.seed)
    for col, (key, title) in enumerate(panels):
        if key not in maps:  # foregrounds disabled
            axes[row, col].set_axis_off()
            continue
        m = maps[key] * 1e6
        lim = np.percentile(np.abs(m), 99.5)
        ax = axes[row, col]
        im = ax.imshow(m, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim, extent=[0, patch.side_deg, 0, patch.side_deg])
        ax.set_title(f"{name}: {title}", fontsize=9)
        ax.set_xlabel("deg", fontsize=8)
        fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03).set_label("1e-6 dT/T", fontsize=7)
        print(f"{name} {key}: rms {m.std():.3g} x 1e-6, skewness {((m - m.mean()) ** 3).mean() / m.std() ** 3:.3f}")
fig.tight_layout()
fig.savefig(sm.output[0], dpi=110)
