"""What a simulation job is.

The sky its patches are drawn from (:class:`SkyInputs`) and its share of the Monte Carlo
(:class:`SimJob`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from psng.flatsky import FlatPatch
from psng.labels import case_flux_limit
from psng.sky.counts import SourceCounts
from psng.sky.foregrounds import ForegroundPool
from psng.sky.instrument import Channel
from psng.sky.noise import NoiseModel

__all__ = ["SkyInputs", "SimJob"]


@dataclass(frozen=True)
class SkyInputs:
    """What a channel's patches are drawn from, loaded once per job.

    Parameters
    ----------
    cl : numpy.ndarray
        The lensed CMB C_l for l = 0, 1, ... ((Delta T / T)^2 sr,
        :func:`psng.sky.spectra.read_cl`).
    scales : dict
        The optimal and fit scales of MHW1-3 as rule optimal_scales writes them: ``"mhwN"`` ->
        ``scale_arcmin`` (R_opt, arcmin) and ``fit_scales_arcmin`` (arcmin), among others.
    noise : psng.sky.noise.NoiseModel
        The noise model (per-pixel rms maps, Delta T / T).
    counts : psng.sky.counts.SourceCounts, optional
        The counts model (dn/dS in Jy^-1 sr^-1), for jobs with sources (default None).
    foregrounds : psng.sky.foregrounds.ForegroundPool, optional
        The channel's Galactic-foreground region pool (Delta T / T), for jobs with foregrounds
        (default None).
    """

    cl: np.ndarray
    scales: dict
    noise: NoiseModel
    counts: SourceCounts | None = None
    foregrounds: ForegroundPool | None = None

    @classmethod
    def from_files(
        cls, *, cl, scales, channel: Channel, noise_model: str, patch: FlatPatch, counts=None, noise_pool=None, foregrounds=None
    ) -> SkyInputs:
        """A channel's sky inputs read from the workflow's files.

        Parameters
        ----------
        cl : str or pathlib.Path
            The C_l file (rule cmb_spectrum, :func:`psng.sky.spectra.read_cl`).
        scales : str or pathlib.Path
            The JSON file of the optimal scales (rule optimal_scales).
        channel : psng.sky.instrument.Channel
            The channel (its zone rms for uniform noise).
        noise_model : str
            ``"uniform"`` or ``"scanning"``.
        patch : psng.flatsky.FlatPatch
            The patch geometry.
        counts : str or pathlib.Path, optional
            The JSON file of the counts model (rule counts_model; default None: no sources).
        noise_pool : str or pathlib.Path, optional
            The rms-map pool (rule rms_pool), for ``noise_model`` scanning (default None).
        foregrounds : str or pathlib.Path, optional
            The foreground pool (rule foreground_pool; default None: no foregrounds).

        Returns
        -------
        SkyInputs
            The inputs, loaded.

        Raises
        ------
        psng.integrity.IntermediateFileError
            If a file is unreadable or another channel's (the scales' ``channel``, the counts
            model's ``channel_ghz``, the pools' channel), or a pool's array differs from its digest.
        """
        from psng.integrity import IntermediateFileError, load_json, rm_fix
        from psng.sky.counts import from_json_dict
        from psng.sky.instrument import noise_model as make_noise
        from psng.sky.spectra import read_cl

        scales = load_json(scales, {"channel": channel.name})
        if counts is not None:
            path, counts = counts, load_json(counts)
            made_for = counts["model"]["channel_ghz"]
            if not np.isclose(made_for, channel.frequency_ghz):
                raise IntermediateFileError(
                    f"{path}: a counts model of {made_for} GHz, this job's channel is {channel.frequency_ghz} GHz "
                    f"(another channel's file copied over it?): {rm_fix(path)}"
                )
            counts = from_json_dict(counts)
        return cls(
            cl=read_cl(cl),
            scales=scales,
            noise=make_noise(noise_model, channel, patch, noise_pool),
            counts=counts,
            foregrounds=None if foregrounds is None else ForegroundPool.load(foregrounds, channel=channel.name),
        )

    @classmethod
    def load(cls, files, channel: Channel, noise_model: str, patch: FlatPatch) -> SkyInputs:
        """A channel's sky inputs from a rule's input files (:meth:`from_files`).

        Parameters
        ----------
        files : snakemake.io.InputFiles or object
            ``snakemake.input``: ``cl``, ``scales`` and, each a file or a list of zero or one
            file (or absent), ``counts``, ``noise`` (the rms-map pool), ``foregrounds``.
        channel, noise_model, patch
            As :meth:`from_files`.

        Returns
        -------
        SkyInputs
            The inputs, loaded.

        Raises
        ------
        ValueError
            If ``counts``, ``noise`` or ``foregrounds`` lists more than one file.
        """

        def one(name):
            found = getattr(files, name, None) or []
            found = [found] if isinstance(found, (str, Path)) else list(found)
            if len(found) > 1:
                raise ValueError(f"input {name!r}: one file expected, got {len(found)}: {found}")
            return found[0] if found else None

        return cls.from_files(
            cl=files.cl,
            scales=files.scales,
            channel=channel,
            noise_model=noise_model,
            patch=patch,
            counts=one("counts"),
            noise_pool=one("noise"),
            foregrounds=one("foregrounds"),
        )


@dataclass(frozen=True)
class SimJob:
    """One simulation job's share of the Monte Carlo: set, case, noise zone and patch indices.

    Parameters
    ----------
    sim_set : str
        The simulation set (:data:`psng.labels.SIM_SETS`).
    case : str or None
        The case (``gaussian``, ``nosources`` or a flux limit such as ``400mJy``); None: the
        set's background, shared by its cases (:func:`psng.simulation.simulate.simulate_background`).
    zone : str
        The noise zone.
    patches : range
        The patch indices, within the (set, zone).
    half_sky_size : int, optional
        Patches per half sky of the zone (fit set): the patches of half sky h are
        ``h * half_sky_size ...`` (default None: no half skies).
    stream_purpose : str, optional
        Replaces the set in the stream key, for checks that need a sky of their own (default
        None: the set itself).
    """

    sim_set: str
    case: str | None
    zone: str
    patches: range
    half_sky_size: int | None = None
    stream_purpose: str | None = None

    @property
    def flux_limit_jy(self) -> float | None:
        """The case's flux limit (Jy); None for a case without sources or the background."""
        return None if self.case is None else case_flux_limit(self.case)
