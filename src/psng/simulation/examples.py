"""The figure of example patches (rule example_patches): one patch per channel, as simulated.

Each component as observed, the total, and the total after MHW2 at its optimal scale
(:func:`psng.simulation.simulate.example_maps`).
"""

from __future__ import annotations

import numpy as np

from psng.flatsky import FlatPatch
from psng.labels import SET_FIT, case_label
from psng.simulation.inputs import SimJob, SkyInputs
from psng.simulation.simulate import example_maps
from psng.sky.instrument import Channel

__all__ = ["EXAMPLE_PANELS", "example_job", "example_skies", "example_patches_figure"]

#: The panels of a channel's row: the key of :func:`~psng.simulation.simulate.example_maps`'s
#: maps and the panel's title (the sources' title gets the flux limit).
EXAMPLE_PANELS = (
    ("cmb", "CMB * beam"),
    ("noise", "noise"),
    ("foregrounds", "Galactic foregrounds * beam"),
    ("sources", "sources < {flux_limit_jy:g} Jy * beam"),
    ("total", "total"),
    ("total_mhw2", "total, MHW2 at R_opt"),
)


def example_job(flux_limit_jy: float) -> SimJob:
    """The example's patch: the first of the fit set's ``high`` zone, at ``flux_limit_jy`` (Jy).

    Parameters
    ----------
    flux_limit_jy : float
        The flux limit of the sources (Jy), a whole number of mJy.

    Returns
    -------
    psng.simulation.inputs.SimJob
        The job of patch 0 of the fit set's ``high`` zone, in the case of that flux limit.
    """
    return SimJob(SET_FIT, case_label(flux_limit_jy), "high", range(1))


def example_skies(files, channels, instrument: dict, noise_models: dict, patch: FlatPatch) -> list[tuple[Channel, SkyInputs]]:
    """Each channel and its sky, from the rule's input files.

    Parameters
    ----------
    files : snakemake.io.InputFiles or object
        ``cl``, and in channel order ``scales`` and ``counts`` per channel, ``noise`` the rms-map
        pools of the channels whose noise model is ``scanning`` only, ``foregrounds`` one pool
        per channel or none.
    channels : sequence of str
        The channels' names, in order.
    instrument : dict
        Channel -> its ``instrument`` slice (``fwhm_arcmin`` in arcmin, ``frequency_ghz`` in
        GHz, ``noise_rms`` in Delta T / T, ...).
    noise_models : dict
        Channel -> its noise model, ``"uniform"`` or ``"scanning"``.
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    list of tuple of (psng.sky.instrument.Channel, psng.simulation.inputs.SkyInputs)
        Each channel and what its patches are drawn from, in channel order.
    """
    pools = iter(files.noise)
    out = []
    for row, name in enumerate(channels):
        channel = Channel.from_config(name, instrument[name])
        sky = SkyInputs.from_files(
            cl=files.cl,
            scales=files.scales[row],
            channel=channel,
            noise_model=noise_models[name],
            patch=patch,
            counts=files.counts[row],
            noise_pool=next(pools) if noise_models[name] == "scanning" else None,
            foregrounds=files.foregrounds[row] if files.foregrounds else None,
        )
        out.append((channel, sky))
    return out


def example_patches_figure(skies: list[tuple[Channel, SkyInputs]], patch: FlatPatch, seed: int, flux_limit_jy: float):
    """The figure: a row per channel, the :data:`EXAMPLE_PANELS` of its example patch.

    Each panel in 1e-6 Delta T / T, on a symmetric colour scale to the 99.5th percentile of its
    absolute values (a panel whose map the job has not, such as foregrounds when disabled, left
    blank).  Prints each map's rms and skewness.

    Parameters
    ----------
    skies : list of tuple of (psng.sky.instrument.Channel, psng.simulation.inputs.SkyInputs)
        The channels and their skies, :func:`example_skies`.
    patch : psng.flatsky.FlatPatch
        The patch geometry (the axes in deg).
    seed : int
        The workflow's seed.
    flux_limit_jy : float
        The flux limit of the sources (Jy), :func:`example_job`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    job = example_job(flux_limit_jy)
    panels = [(key, title.format(flux_limit_jy=flux_limit_jy)) for key, title in EXAMPLE_PANELS]
    fig, axes = plt.subplots(len(skies), len(panels), figsize=(3.2 * len(panels), 3.3 * len(skies)), squeeze=False)
    for row, (channel, sky) in enumerate(skies):
        maps = example_maps(job, channel, patch, sky, seed)
        for col, (key, title) in enumerate(panels):
            if key not in maps:  # foregrounds disabled
                axes[row, col].set_axis_off()
                continue
            m = maps[key] * 1e6
            lim = np.percentile(np.abs(m), 99.5)
            ax = axes[row, col]
            im = ax.imshow(m, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim, extent=[0, patch.side_deg, 0, patch.side_deg])
            ax.set_title(f"{channel.name}: {title}", fontsize=9)
            ax.set_xlabel("deg", fontsize=8)
            fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03).set_label("1e-6 dT/T", fontsize=7)
            print(f"{channel.name} {key}: rms {m.std():.3g} x 1e-6, skewness {((m - m.mean()) ** 3).mean() / m.std() ** 3:.3f}")
    fig.tight_layout()
    return fig
