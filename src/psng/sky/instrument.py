"""An instrument channel, built from its ``instrument.<name>`` block of the configuration,
and the noise model of its patches (``noise.model``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from psng.filters.wavelets import beam_sigma_arcmin, beam_transfer
from psng.labels import NOISE_ZONES, ConfigError
from psng.units import arcmin_to_rad

__all__ = ["Channel", "noise_model"]


@dataclass(frozen=True)
class Channel:
    """An instrument channel: name (e.g. "70GHz"), frequency, beam FWHM and the mean noise rms
    per 3' pixel of each zone (Delta T / T; the ``uniform`` noise model's rms)."""

    name: str
    frequency_ghz: float
    fwhm_arcmin: float
    noise_rms: dict = field(default=None, compare=False, hash=False)

    @property
    def gamma_arcmin(self) -> float:
        """Beam dispersion (eq. 4)."""
        return beam_sigma_arcmin(self.fwhm_arcmin)

    @property
    def gamma_rad(self) -> float:
        return float(arcmin_to_rad(self.gamma_arcmin))

    def beam_transfer(self, patch):
        """The beam's Fourier transfer on the patch's grid (:func:`psng.filters.wavelets.beam_transfer`)."""
        return beam_transfer(patch.ell, self.gamma_rad)

    @classmethod
    def from_config(cls, name: str, block: dict) -> Channel:
        """From the ``instrument.<name>`` block (or the slice of it a rule passes:
        ``frequency_ghz``, ``fwhm_arcmin`` and optionally ``noise_rms``)."""
        rms = block["noise_rms"] if "noise_rms" in block else None
        return cls(name, float(block["frequency_ghz"]), float(block["fwhm_arcmin"]), None if rms is None else dict(rms))

    def paper_rows(self, table):
        """The rows of a paper table (column ``channel_ghz``) that describe this channel."""
        import numpy as np

        return table[np.isclose(table.channel_ghz, self.frequency_ghz)]


def noise_model(model: str, channel: Channel, patch, pool_file: str | Path | None = None):
    """The noise model of a channel's patches: ``model`` is ``noise.model``; ``uniform`` uses the
    channel's zone rms, ``scanning`` its rms-map pool ``pool_file`` (rule rms_pool)."""
    if model == "uniform":
        from psng.sky.noise import UniformNoise

        if channel.noise_rms is None:
            raise ConfigError(f"config key 'instrument.{channel.name}.noise_rms': missing: the uniform noise model needs it")
        return UniformNoise(patch, dict(channel.noise_rms))
    if model == "scanning":
        from psng.sky.scanning import RmsMapPool

        if pool_file is None:
            raise ConfigError("config key 'noise.model': 'scanning' needs the channel's rms-map pool (rule rms_pool)")
        return RmsMapPool.load(pool_file, NOISE_ZONES)
    raise ConfigError(f"config key 'noise.model': unknown model {model!r}")
