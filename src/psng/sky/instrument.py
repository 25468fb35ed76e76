"""An instrument channel (beam, eq. 4; noise rms) and the noise model of its patches.

Built from the configuration's ``instrument.<name>`` block and ``noise.model``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from psng.filters.wavelets import beam_sigma_arcmin, beam_transfer
from psng.labels import NOISE_ZONES, ConfigError
from psng.units import arcmin_to_rad

__all__ = ["Channel", "noise_model"]


@dataclass(frozen=True)
class Channel:
    """An instrument channel: its name, frequency, beam and noise rms per zone.

    The noise rms is the mean noise rms per 3' pixel of each zone (Delta T / T; the
    ``uniform`` noise model's rms).

    Parameters
    ----------
    name : str
        The channel's name, e.g. ``"70GHz"`` (:data:`psng.labels.CHANNEL_PATTERN`).
    frequency_ghz : float
        Observing frequency (GHz).
    fwhm_arcmin : float
        Beam full width at half maximum (arcmin).
    noise_rms : dict, optional
        Zone -> mean noise rms per 3' pixel (Delta T / T); None where the channel's noise
        comes from a scan (not compared: two channels equal in name, frequency and beam are
        equal).

    Examples
    --------
    >>> from psng.paper import paper_table_path, read_paper_table
    >>> channel = Channel.from_config("70GHz", {"frequency_ghz": 70.0, "fwhm_arcmin": 14.0})
    >>> round(float(channel.gamma_arcmin), 4)
    5.9453
    >>> len(channel.paper_rows(read_paper_table(paper_table_path("table3"))))  # from the repository root
    10
    """

    name: str
    frequency_ghz: float
    fwhm_arcmin: float
    noise_rms: dict = field(default=None, compare=False, hash=False)

    @property
    def gamma_arcmin(self) -> float:
        """Beam dispersion gamma = FWHM / sqrt(8 ln 2) (arcmin), eq. 4."""
        return beam_sigma_arcmin(self.fwhm_arcmin)

    @property
    def gamma_rad(self) -> float:
        """Beam dispersion gamma (rad), eq. 4."""
        return float(arcmin_to_rad(self.gamma_arcmin))

    def beam_transfer(self, patch):
        """The beam's Fourier transfer b_l on a patch's grid (:func:`psng.filters.wavelets.beam_transfer`).

        Parameters
        ----------
        patch : psng.flatsky.FlatPatch
            The patch whose half-plane grid (:attr:`~psng.flatsky.FlatPatch.ell`) is used.

        Returns
        -------
        numpy.ndarray
            b_l (dimensionless), shape :attr:`~psng.flatsky.FlatPatch.spectrum_shape`.
        """
        return beam_transfer(patch.ell, self.gamma_rad)

    @classmethod
    def from_config(cls, name: str, block: dict) -> Channel:
        """The channel of an ``instrument.<name>`` block of the configuration.

        The block may be the slice of it a rule passes: ``frequency_ghz``, ``fwhm_arcmin`` and
        optionally ``noise_rms``.

        Parameters
        ----------
        name : str
            The channel's name (the block's key), e.g. ``"70GHz"``.
        block : dict
            ``frequency_ghz`` (GHz), ``fwhm_arcmin`` (arcmin) and optionally ``noise_rms``
            (zone -> Delta T / T per 3' pixel).

        Returns
        -------
        Channel
            The channel.

        Raises
        ------
        KeyError
            If ``frequency_ghz`` or ``fwhm_arcmin`` is missing.
        """
        rms = block["noise_rms"] if "noise_rms" in block else None
        return cls(name, float(block["frequency_ghz"]), float(block["fwhm_arcmin"]), None if rms is None else dict(rms))

    def paper_rows(self, table):
        """The rows of a paper table that describe this channel, matched by frequency.

        Parameters
        ----------
        table : pandas.DataFrame
            A paper table with a column ``channel_ghz`` (GHz), :func:`psng.paper.read_paper_table`.

        Returns
        -------
        pandas.DataFrame
            The rows whose ``channel_ghz`` is close to :attr:`frequency_ghz` (``numpy.isclose``).
        """
        import numpy as np

        return table[np.isclose(table.channel_ghz, self.frequency_ghz)]


def noise_model(model: str, channel: Channel, patch, pool_file: str | Path | None = None):
    """The noise model of a channel's patches, by the name the configuration gives it.

    ``model`` is ``noise.model``; ``uniform`` uses the channel's zone rms, ``scanning`` its
    rms-map pool ``pool_file`` (rule rms_pool).

    Parameters
    ----------
    model : {"uniform", "scanning"}
        The configuration's ``noise.model``.
    channel : Channel
        The channel (its ``noise_rms``, Delta T / T per 3' pixel, for ``uniform``).
    patch : psng.flatsky.FlatPatch
        The patch the rms maps cover.
    pool_file : str or pathlib.Path, optional
        The channel's rms-map pool (rule rms_pool), needed by ``scanning``: it must be the
        channel's (:meth:`psng.sky.rms_pool.RmsMapPool.load`).

    Returns
    -------
    psng.sky.noise.UniformNoise or psng.sky.rms_pool.RmsMapPool
        A :class:`psng.sky.noise.NoiseModel`: per-pixel rms maps in Delta T / T.

    Raises
    ------
    ConfigError
        If ``model`` is unknown, or the model's input (``noise_rms``, ``pool_file``) is missing.
    """
    if model == "uniform":
        from psng.sky.noise import UniformNoise

        if channel.noise_rms is None:
            raise ConfigError(f"config key 'instrument.{channel.name}.noise_rms': missing: the uniform noise model needs it")
        return UniformNoise(patch, dict(channel.noise_rms))
    if model == "scanning":
        from psng.sky.rms_pool import RmsMapPool

        if pool_file is None:
            raise ConfigError("config key 'noise.model': 'scanning' needs the channel's rms-map pool (rule rms_pool)")
        return RmsMapPool.load(pool_file, NOISE_ZONES, channel=channel.name)
    raise ConfigError(f"config key 'noise.model': unknown model {model!r}")
