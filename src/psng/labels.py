"""The shared names: sets, cases (400mJy <-> 0.4 Jy), noise zones, filters and Table 2's rows.

Standard library only, so that every module, rule and test can import it.  A *case* names
what a set's patches hold: ``gaussian``, ``nosources`` or a flux limit in whole mJy.  A
*channel* is named by its instrument block (``70GHz``); its frequency is that block's
``frequency_ghz``, never parsed from the name.
"""

from __future__ import annotations

import math
import re

__all__ = [
    "ConfigError",
    "SET_GAUSSIAN",
    "SET_POWER",
    "SET_FIT",
    "SIM_SETS",
    "DWT_SETS",
    "NOISE_ZONES",
    "MHW_ORDERS",
    "MHW_FILTERS",
    "mhw_label",
    "TEST_STATISTICS",
    "COMBINED",
    "COMBINED_STATISTIC",
    "CASE_GAUSSIAN",
    "CASE_NOSOURCES",
    "case_label",
    "case_flux_limit",
    "mhw_order",
    "CHANNEL_PATTERN",
    "TABLE2_CMB",
    "TABLE2_FOREGROUNDS",
    "table2_noise_row",
    "table2_sources_row",
]


class ConfigError(ValueError):
    """A configuration value that the workflow cannot run with."""


#: The gaussian set: CMB + noise, the null of the tests and the covariances of the fit.
SET_GAUSSIAN = "gaussian"
#: The power set: the sky with foregrounds and each flux limit's sources, the power of the tests (Table 1).
SET_POWER = "power"
#: The fit set: half skies of the sky with sources, the cumulant fit (Tables 2-5).
SET_FIT = "fit"
#: The independent sets of the Monte Carlo (also the ``purpose`` of their random streams).
SIM_SETS = (SET_GAUSSIAN, SET_POWER, SET_FIT)
#: Sets whose total maps also get the Daubechies rows (the tests of Table 1 and their null).
DWT_SETS = (SET_GAUSSIAN, SET_POWER)
#: A channel's name: its frequency in whole GHz and ``GHz`` (``70GHz``), as a regular expression
#: without anchors; the schema's ``$defs.channel`` is ``^CHANNEL_PATTERN$`` (tested).
CHANNEL_PATTERN = "[0-9]+GHz"
#: Noise zones of the scanning pattern (section 3): outside and inside the deep ring.
NOISE_ZONES = ("high", "low")
#: The Mexican Hat Wavelet Family members used (eqs 3, 5), and their filter names.
MHW_ORDERS = (1, 2, 3)


def mhw_label(n: int) -> str:
    """The filter name of the MHW of order n: 2 -> "mhw2" (the inverse of :func:`mhw_order`).

    Parameters
    ----------
    n : int
        The order of the Mexican Hat wavelet (eqs 3, 5).

    Returns
    -------
    str
        ``"mhw<n>"``.

    Examples
    --------
    >>> from psng.labels import mhw_label
    >>> mhw_label(2)
    'mhw2'
    """
    return f"mhw{n}"


MHW_FILTERS = tuple(mhw_label(n) for n in MHW_ORDERS)
#: The statistics of the Gaussianity tests (section 3, Table 1): skewness (eq. 8), kurtosis (eq. 9).
TEST_STATISTICS = ("skewness", "kurtosis")
#: The ``filter`` of the combined test (Table 1 beyond the paper: a linear discriminant over the
#: MHW statistics), and its ``statistic``.
COMBINED = "combined"
COMBINED_STATISTIC = "linear_discriminant"

#: The gaussian set's one case (CMB + noise).
CASE_GAUSSIAN = "gaussian"
#: The power set's case without point sources (the paper's "no sources" row of Table 1).
CASE_NOSOURCES = "nosources"
_CASE_RE = re.compile(r"^(\d+)mJy$")


def case_label(flux_limit_jy: float) -> str:
    """The case name of a flux limit, in whole mJy: 0.4 -> "400mJy".

    Parameters
    ----------
    flux_limit_jy : float
        The flux limit S_lim (Jy); a whole number of mJy, at least 1 mJy.

    Returns
    -------
    str
        ``"<N>mJy"``, N the flux limit in mJy.

    Raises
    ------
    ConfigError
        If the flux limit is not a whole number of mJy (to 1e-6 mJy) or is below 1 mJy.

    Examples
    --------
    >>> from psng.labels import case_label
    >>> case_label(0.4), case_label(1.0)
    ('400mJy', '1000mJy')
    >>> case_label(0.0004)
    Traceback (most recent call last):
    ...
    psng.labels.ConfigError: config key 'flux_limits_jy': 0.0004: not a whole number of mJy (the case names are whole mJy)
    """
    mjy = flux_limit_jy * 1000.0
    if not math.isclose(mjy, round(mjy), rel_tol=0, abs_tol=1e-6) or round(mjy) < 1:
        raise ConfigError(f"config key 'flux_limits_jy': {flux_limit_jy}: not a whole number of mJy (the case names are whole mJy)")
    return f"{round(mjy)}mJy"


def case_flux_limit(case: str) -> float | None:
    """The flux limit of a case name: the inverse of :func:`case_label`.

    Parameters
    ----------
    case : str
        A case name: ``"gaussian"``, ``"nosources"`` or ``"<N>mJy"``.

    Returns
    -------
    float or None
        The flux limit (Jy), or None for the cases without sources (``gaussian``, ``nosources``).

    Raises
    ------
    ConfigError
        If ``case`` is none of these.

    Examples
    --------
    >>> from psng.labels import case_flux_limit
    >>> case_flux_limit("400mJy"), case_flux_limit("nosources")
    (0.4, None)
    """
    if case in (CASE_GAUSSIAN, CASE_NOSOURCES):
        return None
    m = _CASE_RE.match(case)
    if not m:
        raise ConfigError(f"unknown case {case!r}: expected 'gaussian', 'nosources' or '<N>mJy'")
    return int(m.group(1)) / 1000.0


def mhw_order(filter_name: str) -> int:
    """The order n of an MHW filter name: "mhw2" -> 2.

    Parameters
    ----------
    filter_name : str
        A name of :data:`MHW_FILTERS`.

    Returns
    -------
    int
        The order n of the Mexican Hat wavelet (eqs 3, 5).

    Raises
    ------
    ValueError
        If ``filter_name`` is not in :data:`MHW_FILTERS`.

    Examples
    --------
    >>> from psng.labels import mhw_order
    >>> mhw_order("mhw2")
    2
    """
    if filter_name not in MHW_FILTERS:
        raise ValueError(f"not an MHW filter: {filter_name!r} (known: {', '.join(MHW_FILTERS)})")
    return int(filter_name[3:])


#: The rows of the paper's Table 2 (``data/paper/table2_component_cumulants.csv``, column
#: ``component``): the CMB and the Galactic foregrounds after the beam, the unfiltered noise of
#: each zone, and the point sources up to each flux limit.
TABLE2_CMB = "cmb"
TABLE2_FOREGROUNDS = "galactic_foregrounds"


def table2_noise_row(zone: str) -> str:
    """Table 2's row of the noise of ``zone``: "high" -> "noise_high".

    Parameters
    ----------
    zone : str
        A noise zone of :data:`NOISE_ZONES`.

    Returns
    -------
    str
        The row's label in the ``component`` column of the paper's Table 2.

    Raises
    ------
    ValueError
        If ``zone`` is not in :data:`NOISE_ZONES`.

    Examples
    --------
    >>> from psng.labels import table2_noise_row, table2_sources_row
    >>> table2_noise_row("high"), table2_sources_row(0.5)
    ('noise_high', 'point_sources_0.5jy')
    """
    if zone not in NOISE_ZONES:
        raise ValueError(f"not a noise zone: {zone!r} (known: {', '.join(NOISE_ZONES)})")
    return f"noise_{zone}"


def table2_sources_row(flux_limit_jy: float) -> str:
    """Table 2's row of the point sources up to ``flux_limit_jy``: 0.5 -> "point_sources_0.5jy".

    Parameters
    ----------
    flux_limit_jy : float
        The flux limit S_lim (Jy), written to one decimal.

    Returns
    -------
    str
        The row's label in the ``component`` column of the paper's Table 2.
    """
    return f"point_sources_{flux_limit_jy:.1f}jy"
