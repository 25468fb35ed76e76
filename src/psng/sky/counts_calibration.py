"""Counts models calibrated on the paper's published point-source cumulants (eqs 27, 29).

:func:`fit_log_parabola` finds the log-parabola dn/dS whose K3_ps, K4_ps reproduce the paper's
Table 3 (or Table 4); :func:`build_model` builds each kind of ``counts_models`` entry.  The fit
and its errors: ``docs/models.md``, "Point-source counts".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from psng.sky.counts import SourceCounts, log_parabola
from psng.theory import source_pixel_cumulant

__all__ = ["read_paper_cumulants", "model_cumulants", "fit_log_parabola"]


def read_paper_cumulants(
    path: str | Path, channel_ghz: float, column: str = "k3_ps", n_half_skies: int = 10, missing_ok: bool = False
) -> pd.DataFrame:
    """The K3 and K4 of one channel from a paper table, with the errors of their means.

    ``column`` = "k3_ps" or "k3" names the K3 columns (the K4 columns follow): flux_limit_jy,
    k3, k3_err, k4, k4_err, errors as rms / sqrt(n).  A channel without rows is an error, or
    (``missing_ok``) an empty table.

    Parameters
    ----------
    path : str or pathlib.Path
        The paper table (CSV with ``#`` comments): columns ``channel_ghz``, ``flux_limit_jy``
        and ``<column>_mean``, ``<column>_rms`` and their K4 counterparts.
    channel_ghz : float
        The channel's frequency (GHz).
    column : str, optional
        The K3 columns' stem, ``"k3_ps"`` (default: point sources only) or ``"k3"``.
    n_half_skies : int, optional
        Half skies the paper's rms is over (default 10): the error of a mean is rms / sqrt(n).
    missing_ok : bool, optional
        Whether a channel without rows gives an empty table (default False: an error).

    Returns
    -------
    pandas.DataFrame
        Sorted by flux limit: ``flux_limit_jy`` (Jy), ``k3``, ``k3_err`` ((Delta T / T)^3),
        ``k4``, ``k4_err`` ((Delta T / T)^4).

    Raises
    ------
    ValueError
        If the table has no rows for the channel and not ``missing_ok``.
    """
    table = pd.read_csv(path, comment="#")
    rows = table[np.isclose(table.channel_ghz, channel_ghz)].sort_values("flux_limit_jy")
    if rows.empty and not missing_ok:
        raise ValueError(f"{path}: no rows for channel {channel_ghz} GHz")
    k4col = column.replace("k3", "k4")
    return pd.DataFrame(
        {
            "flux_limit_jy": rows.flux_limit_jy.to_numpy(float),
            "k3": rows[f"{column}_mean"].to_numpy(float),
            "k3_err": rows[f"{column}_rms"].to_numpy(float) / np.sqrt(n_half_skies),
            "k4": rows[f"{k4col}_mean"].to_numpy(float),
            "k4_err": rows[f"{k4col}_rms"].to_numpy(float) / np.sqrt(n_half_skies),
        }
    )


def model_cumulants(counts: SourceCounts, flux_limits_jy, g_sr_per_jy: float, pixel_area_sr: float) -> tuple[np.ndarray, np.ndarray]:
    """The K3 and K4 of the pixel map of a counts model (eqs 27, 29) at each flux limit.

    Parameters
    ----------
    counts : psng.sky.counts.SourceCounts
        The counts dn/dS (Jy^-1 sr^-1).
    flux_limits_jy : sequence of float
        Flux limits S_lim (Jy).
    g_sr_per_jy : float
        Flux-to-temperature factor g(x) (sr Jy^-1).
    pixel_area_sr : float
        Pixel solid angle A_p (sr).

    Returns
    -------
    k3 : numpy.ndarray
        K3 at each flux limit ((Delta T / T)^3).
    k4 : numpy.ndarray
        K4 at each flux limit ((Delta T / T)^4).
    """
    k3 = np.array([source_pixel_cumulant(3, counts, s, g_sr_per_jy, pixel_area_sr) for s in flux_limits_jy])
    k4 = np.array([source_pixel_cumulant(4, counts, s, g_sr_per_jy, pixel_area_sr) for s in flux_limits_jy])
    return k3, k4


def fit_log_parabola(
    data: pd.DataFrame,
    g_sr_per_jy: float,
    pixel_area_sr: float,
    s_knee_jy: float,
    s_min_jy: float,
    s_max_jy: float,
    name: str,
    faint_end: SourceCounts | None = None,
) -> dict:
    """The least-squares log-parabola counts whose eqs 27 and 29 reproduce ``data``.

    ``data`` as :func:`read_paper_cumulants` gives it.  ``faint_end``: the counts whose shape
    the model follows below the knee (see :func:`psng.sky.counts.log_parabola`).  Returns the
    parameters (a, b, c), chi^2, dof, the model (:class:`SourceCounts`) and a table of data
    against model.

    Parameters
    ----------
    data : pandas.DataFrame
        ``flux_limit_jy`` (Jy), ``k3``, ``k3_err`` ((Delta T / T)^3), ``k4``, ``k4_err``
        ((Delta T / T)^4), K3 and K4 > 0.
    g_sr_per_jy : float
        Flux-to-temperature factor g(x) (sr Jy^-1).
    pixel_area_sr : float
        Pixel solid angle A_p (sr).
    s_knee_jy : float
        The knee of the log-parabola (Jy).
    s_min_jy, s_max_jy : float
        The flux range [S_min, S_max] of the model (Jy).
    name : str
        Label of the model.
    faint_end : psng.sky.counts.SourceCounts, optional
        The counts whose shape the model follows below the knee.

    Returns
    -------
    dict
        ``params`` (``a``, ``b``, ``c``: dimensionless), ``chi2``, ``dof`` (2 x points - 3),
        ``model`` (:class:`SourceCounts`) and ``comparison`` (``data`` with ``model_k3``,
        ``model_k4`` and the ratios ``ratio_k3``, ``ratio_k4`` of model to data).

    Raises
    ------
    RuntimeError
        If the least-squares fit fails.
    """
    from scipy import optimize

    s = data.flux_limit_jy.to_numpy()
    y3, y4 = np.log(data.k3.to_numpy()), np.log(data.k4.to_numpy())
    e3, e4 = data.k3_err.to_numpy() / data.k3.to_numpy(), data.k4_err.to_numpy() / data.k4.to_numpy()

    def build(p):
        return log_parabola(*p, s_knee_jy=s_knee_jy, s_min_jy=s_min_jy, s_max_jy=s_max_jy, faint_end=faint_end, name=name)

    def residuals(p):
        m3, m4 = model_cumulants(build(p), s, g_sr_per_jy, pixel_area_sr)
        return np.concatenate([(np.log(m3) - y3) / e3, (np.log(m4) - y4) / e4])

    # start: the Euclidean-normalised counts of a flat power law through the 1 Jy K3 point
    res = optimize.least_squares(residuals, x0=[1.3, 0.3, 0.0], x_scale=[1.0, 0.3, 0.3], method="lm")
    if not res.success:
        raise RuntimeError(f"{name}: counts fit failed: {res.message}")
    model = build(res.x)
    m3, m4 = model_cumulants(model, s, g_sr_per_jy, pixel_area_sr)
    chi2 = float(np.sum(res.fun**2))
    dof = 2 * s.size - 3
    comparison = data.assign(model_k3=m3, model_k4=m4, ratio_k3=m3 / data.k3, ratio_k4=m4 / data.k4)
    return {
        "params": {"a": float(res.x[0]), "b": float(res.x[1]), "c": float(res.x[2])},
        "chi2": chi2,
        "dof": dof,
        "model": model,
        "comparison": comparison,
    }


def build_model(
    spec: dict,
    name: str,
    frequency_ghz: float,
    pixel_area_sr: float,
    s_min_jy: float,
    s_max_jy: float,
    root: str | Path = ".",
) -> tuple[SourceCounts, dict]:
    """Build a counts model from its entry of the ``counts_models`` configuration block.

    Kinds: ``table`` (a tabulated model, see :func:`psng.sky.counts.from_table`), ``power_law``
    (``amplitude``, ``alpha``) and ``cumulant_fit`` (a log-parabola fitted to the K3, K4
    columns ``columns`` of the paper table ``target`` for this channel, following the shape
    of the table ``faint_end_table`` below ``s_knee_jy`` when given).  Returns the model and
    a dict describing it (with the fit quality for fitted models).

    Parameters
    ----------
    spec : dict
        The model's entry: ``kind`` and that kind's keys (``table``; ``amplitude`` in
        Jy^(alpha-1) sr^-1 and ``alpha``; ``target``, ``columns``, ``s_knee_jy`` in Jy and
        ``faint_end_table``).  Table paths may hold ``{frequency}`` (whole GHz).
    name : str
        The model's name (its key in ``counts_models``).
    frequency_ghz : float
        The channel's frequency (GHz).
    pixel_area_sr : float
        Pixel solid angle A_p (sr), for the fit's eqs 27 and 29.
    s_min_jy, s_max_jy : float
        The flux range [S_min, S_max] of the model (Jy).
    root : str or pathlib.Path, optional
        The directory table paths are relative to (default the working directory).

    Returns
    -------
    counts : psng.sky.counts.SourceCounts
        The model.
    info : dict
        ``name``, ``kind``, ``channel_ghz`` (GHz) and the kind's inputs; for ``cumulant_fit``
        also ``params``, ``chi2``, ``dof`` and ``comparison`` (records of the fit's table).

    Raises
    ------
    ValueError
        If ``kind`` is unknown, or a table does not cover the flux range.
    RuntimeError
        If a ``cumulant_fit`` fails.
    """
    from psng.sky.counts import from_table, power_law
    from psng.units import flux_to_temperature_factor

    kind = spec["kind"]
    info = {"name": name, "kind": kind, "channel_ghz": frequency_ghz}
    if kind == "table":
        path = Path(root) / spec["table"].format(frequency=int(round(frequency_ghz)))
        info["table"] = str(spec["table"])
        return from_table(path, s_min_jy, s_max_jy, name=name), info
    if kind == "power_law":
        return power_law(spec["amplitude"], spec["alpha"], s_min_jy, s_max_jy, name=name), info
    if kind == "cumulant_fit":
        data = read_paper_cumulants(Path(root) / spec["target"], frequency_ghz, spec["columns"])
        g = flux_to_temperature_factor(frequency_ghz)
        faint = None
        if spec["faint_end_table"]:
            faint = from_table(Path(root) / spec["faint_end_table"].format(frequency=int(round(frequency_ghz))), s_min_jy, s_max_jy)
            info["faint_end_table"] = spec["faint_end_table"]
        fit = fit_log_parabola(data, g, pixel_area_sr, spec["s_knee_jy"], s_min_jy, s_max_jy, name, faint_end=faint)
        info.update(
            target=str(spec["target"]),
            columns=spec["columns"],
            s_knee_jy=spec["s_knee_jy"],
            params=fit["params"],
            chi2=fit["chi2"],
            dof=fit["dof"],
            comparison=fit["comparison"].to_dict(orient="records"),
        )
        return fit["model"], info
    raise ValueError(f"counts model {name!r}: unknown kind {kind!r} (known: table, power_law, cumulant_fit)")
