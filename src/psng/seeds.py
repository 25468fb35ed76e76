"""Named random streams: one ``numpy.random.Generator`` per (seed, purpose, channel, component, zone, patch).

A patch is the same whatever the chunking, the cores or the order of jobs, and the sets of the
Monte Carlo are independent.  The flux limit is not part of the key: within a set, a patch's
sources are drawn once and cut at each flux limit.
"""

from __future__ import annotations

import zlib

import numpy as np

__all__ = ["label_key", "stream"]


def label_key(label: str) -> int:
    """A stable non-negative integer for a text label: the CRC-32 of its UTF-8 text.

    Parameters
    ----------
    label : str
        A label of the key (a set, channel, component or zone name).

    Returns
    -------
    int
        An integer in [0, 2^32), the same on every machine and in every process.

    Examples
    --------
    >>> label_key("cmb")
    3326065141
    """
    return zlib.crc32(label.encode("utf-8"))


def stream(seed: int, purpose: str, channel: str, component: str, zone: str, patch: int) -> np.random.Generator:
    """The random generator of one component of one patch.

    Built from ``SeedSequence(seed, spawn_key=(purpose, channel, component, zone, patch))``,
    each label turned into an integer by :func:`label_key`.

    Parameters
    ----------
    seed : int
        The run's master seed (the configuration's ``seed``), >= 0.
    purpose : str
        What the draw is for: a set of the Monte Carlo (:data:`psng.labels.SIM_SETS`) or
        another stream's purpose (e.g. ``"foregrounds"``).
    channel : str
        The channel's name (``"70GHz"``), or a label standing for all channels.
    component : str
        The sky component drawn (``"cmb"``, ``"noise"``, ``"foregrounds"``, ``"sources"``, or
        a foreground component's name).
    zone : str
        The noise zone (:data:`psng.labels.NOISE_ZONES`), or another label in its place.
    patch : int
        The patch index within its set and zone (or another index in its place, e.g. a
        foreground realisation), >= 0.

    Returns
    -------
    numpy.random.Generator
        A PCG64 generator, independent of every other key's.

    Raises
    ------
    ValueError
        If ``seed`` or ``patch`` is negative.

    Examples
    --------
    The same key gives the same numbers in any process; another component, other numbers:

    >>> a = stream(1, "power", "70GHz", "cmb", "deep", 3).standard_normal(2)
    >>> b = stream(1, "power", "70GHz", "cmb", "deep", 3).standard_normal(2)
    >>> bool((a == b).all()), [round(float(v), 6) for v in a]
    (True, [-1.567335, 0.011761])
    >>> round(float(stream(1, "power", "70GHz", "noise", "deep", 3).standard_normal()), 6)
    0.23508
    """
    if seed < 0 or patch < 0:
        raise ValueError(f"seed and patch must be >= 0, got seed={seed}, patch={patch}")
    key = (label_key(purpose), label_key(channel), label_key(component), label_key(zone), int(patch))
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=key)))
