"""The ``paper_table2`` foreground model: the synthetic region maps calibrated on Table 2.

Per channel, one log-normal contrast c and one amplitude factor a, fitted so that the pool's
expected K3 and K4 after the beam match the paper's Table 2 foreground row (|K3| and K4; the sign
is reported, not fitted).  The method: ``docs/models.md``, "Galactic foregrounds".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.optimize import brentq, minimize_scalar

from psng.filters.statistics import cumulants
from psng.flatsky import forward, inverse
from psng.labels import TABLE2_FOREGROUNDS
from psng.sky.foregrounds import ForegroundPool, RegionFields
from psng.units import T_CMB_K

__all__ = [
    "table2_row",
    "read_table2_target",
    "pool_cumulants",
    "ForegroundCalibration",
    "calibrate",
    "pool_check",
    "FOREGROUND_ROWS",
    "channel_calibration",
    "read_calibration",
    "model_calibration",
    "model_pool",
    "foreground_check",
]


#: Contrasts scanned (log-spaced over the bounds) to bracket the root of rho(c).
N_GRID = 25
#: The rows of the patch files that the foreground check reads (``read_patches`` filters): the
#: foreground maps after the beam.
FOREGROUND_ROWS = [("component", "==", "foregrounds"), ("filter", "==", "beam")]


def table2_row(table: pd.DataFrame, frequency_ghz: float, source: str | Path = "Table 2") -> pd.Series:
    """The foreground row (:data:`TABLE2_FOREGROUNDS`) of the paper's Table 2 at ``frequency_ghz``.

    Parameters
    ----------
    table : pandas.DataFrame
        The paper's Table 2 CSV as read (columns ``component``, ``channel_ghz`` in GHz,
        ``k3_mean``, ``k4_mean`` ...).
    frequency_ghz : float
        The channel's frequency (GHz), matched with ``numpy.isclose``.
    source : str or pathlib.Path, optional
        The table's name, for the error (default ``"Table 2"``).

    Returns
    -------
    pandas.Series
        The row: K3, K4 of the foregrounds after the beam ((Delta T / T)^3, ^4), mean and rms
        over half skies.

    Raises
    ------
    ValueError
        If the table has not exactly one foreground row at the frequency.
    """
    rows = table[(table.component == TABLE2_FOREGROUNDS) & np.isclose(table.channel_ghz, frequency_ghz)]
    if len(rows) != 1:
        raise ValueError(f"{source}: expected one {TABLE2_FOREGROUNDS!r} row at {frequency_ghz:g} GHz, found {len(rows)}")
    return rows.iloc[0]


def read_table2_target(path: str | Path, frequency_ghz: float) -> tuple[float, float]:
    """The paper's foreground (K3, K4) at ``frequency_ghz`` from its Table 2 CSV.

    Parameters
    ----------
    path : str or pathlib.Path
        The Table 2 CSV (``#`` comments).
    frequency_ghz : float
        The channel's frequency (GHz).

    Returns
    -------
    k3, k4 : float
        The foreground row's mean K3 and K4 after the beam ((Delta T / T)^3, ^4).

    Raises
    ------
    ValueError
        If the table has not exactly one foreground row at the frequency (:func:`table2_row`).
    """
    row = table2_row(pd.read_csv(path, comment="#"), frequency_ghz, path)
    return float(row.k3_mean), float(row.k4_mean)


def pool_cumulants(maps: np.ndarray, weights: np.ndarray, beam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K2, K3, K4 of each map after the beam, and their expectation over patches (weighted mean).

    Parameters
    ----------
    maps : numpy.ndarray
        Shape (n_maps, npix, npix): the region maps (Delta T / T, pixel level).
    weights : numpy.ndarray
        Shape (n_maps,): each map's probability (summing to 1).
    beam : numpy.ndarray
        The beam's transfer on the patch's half-plane grid (dimensionless).

    Returns
    -------
    per_map : numpy.ndarray
        Shape (n_maps, 3): K2, K3, K4 of each map after the beam ((Delta T / T)^2, ^3, ^4).
    expectation : numpy.ndarray
        Shape (3,): their weighted mean, the expectation over patches.
    """
    npix = maps.shape[-1]
    per_map = cumulants(inverse(beam * forward(maps), npix))[:, :3]
    return per_map, np.asarray(weights, dtype=float) @ per_map


@dataclass(frozen=True)
class ForegroundCalibration:
    """The fitted contrast and amplitude factor of one channel, the targets, and what the pool gives.

    What the calibrated pool gives is its expectation over patches after the beam
    (:func:`pool_cumulants`).  K3 are in (Delta T / T)^3, K4 in (Delta T / T)^4.

    Parameters
    ----------
    frequency_ghz : float
        The channel's frequency (GHz).
    contrast : float
        The fitted contrast c, sigma_I / <I> of every component (dimensionless).
    amplitude_factor : float
        The fitted factor a of every component's map (dimensionless).
    target_k3, target_k4 : float
        The paper's Table 2 foreground K3 and K4.
    k3, k4 : float
        The calibrated pool's K3 and K4.
    rms_uk : float
        The calibrated pool's rms, sqrt(K2) (uK).
    literature_k3, literature_k4 : float
        K3 and K4 of the pool of the components as configured (uncalibrated).
    literature_rms_uk : float
        Its rms (uK).
    region_k3_min, region_k3_max, region_k4_min, region_k4_max : float
        The range of K3 and K4 over the calibrated pool's region maps.
    exact : bool
        Whether a contrast within the bounds gives the target ratio (|K3| and K4 on target).
    roots : tuple of float
        The contrasts within the bounds that give it (empty where not exact).
    k3_sign : str
        Whether the pool's sign of K3 matches the paper's (the sign is not fitted).
    """

    frequency_ghz: float
    contrast: float
    amplitude_factor: float
    target_k3: float
    target_k4: float
    k3: float
    k4: float
    rms_uk: float
    literature_k3: float
    literature_k4: float
    literature_rms_uk: float
    region_k3_min: float
    region_k3_max: float
    region_k4_min: float
    region_k4_max: float
    exact: bool
    roots: tuple
    k3_sign: str

    def to_dict(self) -> dict:
        """The fields, as a dict (``dataclasses.asdict``).

        Returns
        -------
        dict
            Field name -> value, in the units of the fields.
        """
        return asdict(self)


def _ratio(k3: float, k4: float) -> float:
    """|K3| / K4^(3/4), independent of the amplitude; nan where K4 <= 0."""
    return abs(k3) / k4**0.75 if k4 > 0 else np.nan


def calibrate(
    fields: RegionFields,
    frequency_ghz: float,
    beam: np.ndarray,
    target_k3: float,
    target_k4: float,
    contrast_bounds: tuple[float, float],
    *,
    k3_tolerance: float,
) -> ForegroundCalibration:
    """Contrast and amplitude factor with which the pool of ``fields`` has the target K4 and |K3| after the beam.

    The method: ``docs/models.md``, "Galactic foregrounds".  Where no contrast within the bounds gives the target
    ratio |K3| / K4^(3/4), the closest one is taken (K4 still on target) if it puts |K3| within
    a factor ``k3_tolerance`` of its target.

    Parameters
    ----------
    fields : psng.sky.foregrounds.RegionFields
        The region fields.
    frequency_ghz : float
        The channel's frequency (GHz).
    beam : numpy.ndarray
        The channel's beam transfer on the patch's half-plane grid (dimensionless).
    target_k3, target_k4 : float
        The paper's Table 2 foreground K3 ((Delta T / T)^3, not 0) and K4 ((Delta T / T)^4,
        > 0).
    contrast_bounds : tuple of float
        (low, high): the contrasts scanned, 0 < low < high (dimensionless).
    k3_tolerance : float
        The factor (>= 1) within which |K3| must come of its target where no contrast is exact.

    Returns
    -------
    ForegroundCalibration
        The fit and what the calibrated pool gives.

    Raises
    ------
    ValueError
        Naming the value: for invalid bounds or tolerance, a target K4 <= 0 or K3 = 0, bounds
        in which no contrast gives the pool a K4 > 0, or a ratio not reached within the
        tolerance.
    """
    lo, hi = (float(b) for b in contrast_bounds)
    if not 0 < lo < hi:
        raise ValueError(f"contrast_bounds must satisfy 0 < low < high, got {list(contrast_bounds)}")
    if not k3_tolerance >= 1:
        raise ValueError(f"k3_tolerance must be >= 1, got {k3_tolerance!r}")
    if not target_k4 > 0:
        raise ValueError(f"target K4 = {target_k4:.3g}: a log-normal foreground has K4 > 0, cannot calibrate on it")
    if target_k3 == 0:
        raise ValueError("target K3 = 0: a log-normal foreground with c > 0 is skewed, cannot calibrate on it")
    weights = fields.weights
    target = _ratio(target_k3, target_k4)

    def moments(c):
        return pool_cumulants(fields.maps(frequency_ghz, contrast=c), weights, beam)[1]

    grid = np.geomspace(lo, hi, N_GRID)
    ratio = np.array([_ratio(*moments(c)[1:]) for c in grid])
    gap = np.log(ratio / target)
    if not np.isfinite(gap).any():
        raise ValueError(f"no contrast in [{lo:g}, {hi:g}] gives the pool a K4 > 0: cannot calibrate on K4 = {target_k4:.3g}")

    def log_gap(log_c):
        return np.log(_ratio(*moments(np.exp(log_c))[1:]) / target)

    brackets = [i for i in range(N_GRID - 1) if np.isfinite(gap[i]) and np.isfinite(gap[i + 1]) and gap[i] * gap[i + 1] <= 0]
    if brackets:  # exact: |K3| and K4 both on target

        def root(i):
            if gap[i] == 0 or gap[i + 1] == 0:
                return float(grid[i] if gap[i] == 0 else grid[i + 1])
            return float(np.exp(brentq(log_gap, np.log(grid[i]), np.log(grid[i + 1]), xtol=1e-14, rtol=1e-13)))

        roots = tuple(root(i) for i in brackets)
        contrast = roots[0]
    else:  # closest: K4 on target, |K3| off by the smallest factor the bounds allow
        roots = ()
        i = int(np.nanargmin(np.abs(gap)))
        lo_c, hi_c = np.log(grid[max(i - 1, 0)]), np.log(grid[min(i + 1, N_GRID - 1)])
        best = minimize_scalar(
            lambda x: np.nan_to_num(abs(log_gap(x)), nan=np.inf),
            bounds=(lo_c, hi_c),
            method="bounded",
            options={"xatol": 1e-10},
        )
        contrast = float(np.exp(best.x)) if best.fun <= abs(gap[i]) else float(grid[i])
        factor = float(np.exp(log_gap(np.log(contrast))))
        if not 1 / k3_tolerance <= factor <= k3_tolerance:
            finite = ratio[np.isfinite(ratio)]
            raise ValueError(
                f"target |K3|/K4^(3/4) = {target:.3g} (K3 = {target_k3:.3g}, K4 = {target_k4:.3g}) is not reached by contrasts "
                f"in [{lo:g}, {hi:g}]: the pool gives {finite.min():.3g} to {finite.max():.3g}; the closest, at contrast "
                f"{contrast:.3g}, puts |K3| a factor {factor:.3g} from its target, beyond the tolerance {k3_tolerance:g}"
            )
    amplitude = float((target_k4 / moments(contrast)[2]) ** 0.25)
    per_map, (k2, k3, k4) = pool_cumulants(fields.maps(frequency_ghz, contrast=contrast, amplitude_factor=amplitude), weights, beam)
    base = pool_cumulants(fields.maps(frequency_ghz), weights, beam)[1]
    sign = (
        "matches the paper"
        if np.sign(k3) == np.sign(target_k3)
        else f"{'positive' if k3 > 0 else 'negative'} (the paper's: {'positive' if target_k3 > 0 else 'negative'}): |K3| fitted, sign not"
    )
    return ForegroundCalibration(
        frequency_ghz=float(frequency_ghz),
        contrast=contrast,
        amplitude_factor=amplitude,
        target_k3=float(target_k3),
        target_k4=float(target_k4),
        k3=float(k3),
        k4=float(k4),
        rms_uk=float(np.sqrt(k2) * T_CMB_K * 1e6),
        literature_k3=float(base[1]),
        literature_k4=float(base[2]),
        literature_rms_uk=float(np.sqrt(base[0]) * T_CMB_K * 1e6),
        region_k3_min=float(per_map[:, 1].min()),
        region_k3_max=float(per_map[:, 1].max()),
        region_k4_min=float(per_map[:, 2].min()),
        region_k4_max=float(per_map[:, 2].max()),
        exact=bool(roots),
        roots=roots,
        k3_sign=sign,
    )


def pool_check(pool: ForegroundPool, beam: np.ndarray, sims: pd.DataFrame, paper: pd.DataFrame, frequency_ghz: float) -> pd.DataFrame:
    """The foreground check of one channel (rule foreground_check): K3 and K4 after the beam.

    One row each (``statistic``), from the pool itself (:func:`pool_cumulants`: its expectation
    over patches and the range over its region maps), from the simulated patches (mean over the
    patches of each half sky, then mean and rms over the half skies, as in Table 2) and from
    the paper's Table 2 (NaN, no paper value, at a frequency the paper did not simulate), with
    the pool's expectation over the paper's mean and the pool's rms.

    Parameters
    ----------
    pool : psng.sky.foregrounds.ForegroundPool
        The channel's region pool (Delta T / T).
    beam : numpy.ndarray
        The channel's beam transfer on the patch's half-plane grid (dimensionless).
    sims : pandas.DataFrame
        The fit set's ``foregrounds`` / ``beam`` rows of the channel (columns ``half_sky``,
        ``k3``, ``k4``).
    paper : pandas.DataFrame
        The paper's Table 2.
    frequency_ghz : float
        The channel's frequency (GHz).

    Returns
    -------
    pandas.DataFrame
        Rows ``k3`` and ``k4`` (``statistic``), columns ``pool_expectation``,
        ``pool_region_min``, ``pool_region_max``, ``sim_half_sky_mean``, ``sim_half_sky_rms``,
        ``n_half_skies``, ``paper_mean``, ``paper_rms`` (K3 in (Delta T / T)^3, K4 in
        (Delta T / T)^4), ``ratio_to_paper`` (dimensionless) and ``pool_rms_uk`` (uK).
    """
    per_map, expectation = pool_cumulants(pool.maps, pool.weights, beam)
    has_row = ((paper.component == TABLE2_FOREGROUNDS) & np.isclose(paper.channel_ghz, frequency_ghz)).any()
    ref = (
        table2_row(paper, frequency_ghz)
        if has_row
        else pd.Series({"k3_mean": np.nan, "k3_rms": np.nan, "k4_mean": np.nan, "k4_rms": np.nan})
    )
    per_half = sims.groupby("half_sky")[["k3", "k4"]].mean()
    rows = []
    for j, stat in ((1, "k3"), (2, "k4")):
        pool_mean = float(expectation[j])
        rows.append(
            dict(
                statistic=stat,
                pool_expectation=pool_mean,
                pool_region_min=float(per_map[:, j].min()),
                pool_region_max=float(per_map[:, j].max()),
                sim_half_sky_mean=float(per_half[stat].mean()) if len(per_half) else np.nan,
                sim_half_sky_rms=float(per_half[stat].std(ddof=1)) if len(per_half) > 1 else np.nan,
                n_half_skies=len(per_half),
                paper_mean=float(ref[f"{stat}_mean"]),
                paper_rms=float(ref[f"{stat}_rms"]),
                ratio_to_paper=pool_mean / float(ref[f"{stat}_mean"]),
                pool_rms_uk=float(np.sqrt(expectation[0]) * T_CMB_K * 1e6),
            )
        )
    return pd.DataFrame(rows)


def channel_calibration(fields: RegionFields, channel, patch, target_file, calibration: dict) -> dict:
    """The paper_table2 calibration of one channel as rule foreground_calibration writes it, logged.

    :func:`calibrate` of ``fields`` after the channel's beam on the channel's Table 2 row.

    Parameters
    ----------
    fields : psng.sky.foregrounds.RegionFields
        The region fields (:func:`psng.config.models.region_fields_of`).
    channel : psng.sky.instrument.Channel
        The channel (its frequency and beam).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    target_file : str or pathlib.Path
        The paper's Table 2 (``foregrounds.calibration.target``).
    calibration : dict
        ``foregrounds.calibration``: ``contrast_bounds`` and ``k3_tolerance``.

    Returns
    -------
    dict
        ``model`` (``paper_table2``), ``channel``, ``target_file`` and the fields of
        :class:`ForegroundCalibration` (contrast, amplitude factor, targets and what the
        calibrated pool gives: K3, K4 in (Delta T / T)^3, ^4, rms in uK).
    """
    target_k3, target_k4 = read_table2_target(target_file, channel.frequency_ghz)
    r = calibrate(
        fields,
        channel.frequency_ghz,
        channel.beam_transfer(patch),
        target_k3,
        target_k4,
        tuple(calibration["contrast_bounds"]),
        k3_tolerance=calibration["k3_tolerance"],
    )
    how = f"exact (roots in the bounds: {list(r.roots)})" if r.exact else "closest in the bounds: K4 fitted, |K3| not reached"
    print(f"{channel.name}: contrast {r.contrast:.6g} (every component), amplitude factor {r.amplitude_factor:.6g}; {how}")
    print(f"  pool expectation after the beam: rms {r.rms_uk:.2f} uK,", end=" ")
    print(f"K3 {r.k3:.4g} (target {r.target_k3:.4g}), K4 {r.k4:.4g} (target {r.target_k4:.4g})")
    print(f"  literature model: rms {r.literature_rms_uk:.2f} uK, K3 {r.literature_k3:.4g}, K4 {r.literature_k4:.4g}")
    print(f"  region maps: K3 {r.region_k3_min:.3g} to {r.region_k3_max:.3g}, K4 {r.region_k4_min:.3g} to {r.region_k4_max:.3g}")
    print(f"  K3 sign: {r.k3_sign}")
    return {"model": "paper_table2", "channel": channel.name, "target_file": str(target_file), **r.to_dict()}


def read_calibration(path: str | Path) -> dict:
    """The record of one channel's calibration, as rule foreground_calibration writes it.

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file (``results/foregrounds/{channel}_calibration.json``,
        :func:`channel_calibration`).

    Returns
    -------
    dict
        The record: ``contrast`` (dimensionless, every component's), ``amplitude_factor``
        (dimensionless), ``frequency_ghz`` (GHz), the targets and what the calibrated pool gives.
    """
    import json

    with open(path) as f:
        return json.load(f)


def model_calibration(model: str, calibration_files=()) -> dict | None:
    """The calibration a channel's foreground model applies: the record of ``paper_table2``, none for ``literature``.

    How :func:`model_pool` (and the full-sky maps of :mod:`psng.sphere.foregrounds`) read the
    model and the files rule foreground_calibration wrote.

    Parameters
    ----------
    model : str
        ``paper_table2`` or ``literature`` (any other name: as ``literature``).
    calibration_files : sequence of str or pathlib.Path, optional
        The channel's calibration JSON (model paper_table2: its first file is read), or none
        (default).

    Returns
    -------
    dict or None
        The record (:func:`read_calibration`: ``contrast``, ``amplitude_factor`` ...) for
        ``paper_table2``; None (the components as configured) otherwise.

    Raises
    ------
    IndexError
        If the model is ``paper_table2`` and no file is given.
    """
    if model == "paper_table2":
        return read_calibration(calibration_files[0])
    return None


def model_pool(fields: RegionFields, frequency_ghz: float, model: str, calibration_files=()) -> ForegroundPool:
    """The region pool of one channel under its foreground model (rule foreground_pool), logged.

    Each region map's pixel rms and shape are logged.

    Parameters
    ----------
    fields : psng.sky.foregrounds.RegionFields
        The region fields (:func:`psng.config.models.region_fields_of`).
    frequency_ghz : float
        The channel's frequency (GHz).
    model : str
        ``literature`` (the components as configured) or ``paper_table2`` (every component
        with the channel's calibrated contrast and amplitude factor).
    calibration_files : sequence of str or pathlib.Path, optional
        The channel's calibration JSON (:func:`channel_calibration`; model paper_table2), or
        none (default).

    Returns
    -------
    psng.sky.foregrounds.ForegroundPool
        The region maps (Delta T / T) with their probabilities.
    """
    cal = model_calibration(model, calibration_files)
    if cal is not None:
        print(f"model paper_table2: contrast {cal['contrast']:.6g} for every component, amplitude factor {cal['amplitude_factor']:.6g}")
        maps = fields.maps(frequency_ghz, contrast=cal["contrast"], amplitude_factor=cal["amplitude_factor"])
    else:
        print("model literature: the components as configured")
        maps = fields.maps(frequency_ghz)
    pool = ForegroundPool(maps, fields.weights, fields.names)
    for name, m, wt in zip(pool.names, maps, pool.weights, strict=True):
        k2, k3, k4 = cumulants(m)[:3]
        shape = f"skewness {k3 / k2**1.5:.2f}, excess kurtosis {k4 / k2**2:.2f}"
        print(f"{name}: weight {wt:.3f}, pixel rms {np.sqrt(k2) * T_CMB_K * 1e6:.2f} uK, {shape}")
    return pool


def foreground_check(channels, instrument: dict, models: dict, pool_files, rows: pd.DataFrame, paper: pd.DataFrame, patch) -> pd.DataFrame:
    """:func:`pool_check` of every channel (rule foreground_check), one table.

    Parameters
    ----------
    channels : list of str
        The channels, in the order of ``pool_files``.
    instrument : dict
        Channel -> its ``instrument`` slice (:meth:`psng.sky.instrument.Channel.from_config`).
    models : dict
        Channel -> the foreground model it uses (``paper_table2``, or ``literature`` where the
        channel has no Table 2 row).
    pool_files : list of str or pathlib.Path
        Each channel's region pool (:func:`model_pool`).
    rows : pandas.DataFrame
        The fit set's :data:`FOREGROUND_ROWS` of every channel.
    paper : pandas.DataFrame
        The paper's Table 2.
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    pandas.DataFrame
        The rows of :func:`pool_check`, channel after channel, with ``model`` and ``channel``
        first.
    """
    from psng.sky.instrument import Channel

    tables = []
    for name, pool_file in zip(channels, pool_files, strict=True):
        channel = Channel.from_config(name, instrument[name])
        table = pool_check(
            ForegroundPool.load(pool_file, channel=name),
            channel.beam_transfer(patch),
            rows[rows.channel == name],
            paper,
            channel.frequency_ghz,
        )
        table.insert(0, "channel", name)
        table.insert(0, "model", models[name])
        tables.append(table)
    return pd.concat(tables, ignore_index=True)
