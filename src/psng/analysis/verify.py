"""Checks that can fail the run: each check's cells against their tolerance (``snakemake verify``).

A cell's pull is a simulated mean minus its prediction in errors of that mean; every verdict is
:func:`within`.  The checks, their false-failure rates and detectable biases: ``docs/models.md``,
"The checks that can fail the run".
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats as sps

__all__ = [
    "DETECTION_PROBABILITY",
    "POOLED_SOURCES",
    "within",
    "cell_false_failure",
    "verify_table",
    "verify_sphere",
    "verify_maps",
    "failures",
    "check_rates",
    "report_lines",
]

#: The sources of the known answer's alpha, A cells (:func:`psng.analysis.recovery.judge_pooled_powerlaw`):
#: eqs 32-34 of the mean K3, K4 of the MHWF estimates ("") and of the source-only maps ("_ps").
POOLED_SOURCES = {"": "mhwf_of_means", "_ps": "source_only_of_means"}
#: the probability with which ``detectable_bias_pct`` is detected
DETECTION_PROBABILITY = 0.9
COLUMNS = ["check", "cell", "pull", "n", "tolerance", "passed", "false_failure_rate", "detectable_bias_pct"]


def within(mean, truth, error, n_errors: float):
    """The known-answer judge: |mean - truth| <= n_errors x error, where a NaN (or inf) anywhere fails.

    The one judgement of every check: a cell of :func:`verify_table` (a pull against 0 with error
    1), the flat known answer (:mod:`psng.analysis.recovery`), the sphere's and a map's
    (:func:`verify_sphere`, :func:`verify_map`, :mod:`psng.sphere.known_answer`).

    Parameters
    ----------
    mean, truth, error : float or array_like
        The mean of the samples, the known answer and the error of the mean (one unit).
    n_errors : float
        k, the tolerance in errors of the mean.

    Returns
    -------
    bool or numpy.ndarray of bool
        Per element; a bool for scalar inputs.

    Examples
    --------
    >>> from psng.analysis.verify import within
    >>> within(1.2, 1.0, 0.1, 2.0), within(1.3, 1.0, 0.1, 2.0), within(float("nan"), 1.0, 0.1, 2.0)
    (True, False, False)
    """
    mean, truth, error = (np.asarray(x, dtype=float) for x in (mean, truth, error))
    finite = np.isfinite(mean) & np.isfinite(truth) & np.isfinite(error)
    with np.errstate(invalid="ignore"):
        ok = finite & (np.abs(np.where(finite, mean - truth, 0.0)) <= n_errors * np.where(finite, error, 0.0))
    return bool(ok) if ok.ndim == 0 else ok


def cell_false_failure(tolerance: float, n) -> float:
    """P(|pull| > tolerance) for a correct cell: Student's t with n - 1 degrees of freedom.

    Parameters
    ----------
    tolerance : float
        k, in errors of the mean.
    n : int or None
        The values behind the mean (>= 2); None or NaN: a normal law.

    Returns
    -------
    float
        The probability (NaN for n < 2: no error of the mean).
    """
    if n is None or not np.isfinite(n):
        return float(2.0 * sps.norm.sf(tolerance))
    if n < 2:
        return float("nan")
    return float(2.0 * sps.t.sf(tolerance, int(n) - 1))


def _cells(check: str, labels, pulls, ns, tolerance: float, detectable=None) -> pd.DataFrame:
    pulls = np.asarray(pulls, dtype=float)
    ns = [None if n is None or not np.isfinite(n) else int(n) for n in ns]
    out = pd.DataFrame(
        {
            "check": check,
            "cell": list(labels),
            "pull": pulls,
            "n": [np.nan if n is None else n for n in ns],
            "tolerance": float(tolerance),
            "passed": within(pulls, 0.0, 1.0, tolerance),
            "false_failure_rate": [cell_false_failure(tolerance, n) for n in ns],
            "detectable_bias_pct": np.nan if detectable is None else np.asarray(detectable, dtype=float),
        }
    )
    return out[COLUMNS]


def _known_answer(recovery: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    cumulants = recovery["quantity"].isin(["k3", "k4"]) & recovery["source"].isin(["mhwf", "source_only"])
    laws = recovery["quantity"].isin(["alpha", "a"]) & recovery["source"].isin(list(POOLED_SOURCES.values()))
    r = recovery[cumulants | laws]
    # the source-only rows do not depend on the estimator: one cell each
    r = r[~(r["source"].str.startswith("source_only") & r.duplicated(["channel", "flux_limit_jy", "quantity", "source"]))]
    labels = [f"{x.channel} {x.estimator} {x.flux_limit_jy:g} Jy {x.quantity} ({x.source})" for x in r.itertuples()]
    n = (r["n_half_skies"] - r["n_excluded"]).to_numpy(float)
    z = sps.norm.ppf(DETECTION_PROBABILITY)
    detectable = 100 * (tolerance + z) * r["error_of_mean"].to_numpy(float) / r["truth"].abs().to_numpy(float)
    return _cells("known_answer", labels, r["offset_in_errors"], n, tolerance, detectable)


def _per_order(check: str, frame: pd.DataFrame, label, columns, ns, tolerance: float) -> pd.DataFrame:
    """The cells of K3 then K4 of each row: ``label(row, m)``, pull (mean - truth) / error of the
    ``columns`` (mean, truth, error), each a name with ``{m}``."""
    parts = []
    for m in (3, 4):
        mean, truth, error = (frame[c.format(m=m)] for c in columns)
        parts.append(_cells(check, [label(x, m) for x in frame.itertuples()], (mean - truth) / error, ns, tolerance))
    return pd.concat(parts, ignore_index=True)


def _counts(counts: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    def label(x, m):
        return f"{x.model} {x.channel} {x.flux_limit_jy:g} Jy K{m}"

    columns = ("k{m}_sim_mean", "k{m}_integral", "k{m}_sim_sem")
    return _per_order("counts", counts, label, columns, counts["n_patches"].to_numpy(float), tolerance)


def _eq14(eq14: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    labels = [
        f"{x.channel} {x.flux_limit_jy:g} Jy {x.filter}" + ("" if pd.isna(x.scale_arcmin) else f" {x.scale_arcmin:g}'") + f" {x.statistic}"
        for x in eq14.itertuples()
    ]
    return _cells("eq14", labels, eq14["pull_counts"], eq14["n_patches"].to_numpy(float), tolerance)


def _noise(noise: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    labels = [f"{x.channel} {x.zone} K4" for x in noise.itertuples()]
    pull = (noise["k4_sim_mean"] - noise["k4_pool"]) / noise["k4_sim_sem"]
    return _cells("noise", labels, pull, [None] * len(noise), tolerance)


def _foregrounds(fg: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    labels = [f"{x.model} {x.channel} {x.statistic}" for x in fg.itertuples()]
    pull = (fg["sim_half_sky_mean"] - fg["pool_expectation"]) / (fg["sim_half_sky_rms"] / np.sqrt(fg["n_half_skies"]))
    return _cells("foregrounds", labels, pull, fg["n_half_skies"].to_numpy(float), tolerance)


def verify_table(
    *,
    recovery: pd.DataFrame,
    counts: pd.DataFrame,
    eq14: pd.DataFrame,
    noise: pd.DataFrame | None,
    foregrounds: pd.DataFrame | None,
    known_answer_tolerance: float,
    tolerance: float,
) -> pd.DataFrame:
    """Every cell of every check with its pull, tolerance and verdict (module docstring).

    Parameters
    ----------
    recovery : pandas.DataFrame
        The known-answer CSVs of every channel (rule powerlaw_check), concatenated.
    counts, eq14 : pandas.DataFrame
        ``results/checks/counts_models.csv``, ``results/checks/eq14_sources.csv``.
    noise, foregrounds : pandas.DataFrame or None
        ``results/checks/noise_k4.csv``, ``results/checks/foregrounds.csv``; None where the run
        has no such check (uniform noise, no foregrounds).
    known_answer_tolerance, tolerance : float
        k of the known answer and of the other checks (errors of the mean).

    Returns
    -------
    pandas.DataFrame
        Columns ``check``, ``cell``, ``pull``, ``n``, ``tolerance``, ``passed``,
        ``false_failure_rate`` (per cell), ``detectable_bias_pct`` (known answer).
    """
    parts = [
        _known_answer(recovery, known_answer_tolerance),
        _counts(counts, tolerance),
        _eq14(eq14, tolerance),
    ]
    if noise is not None:
        parts.append(_noise(noise, tolerance))
    if foregrounds is not None:
        parts.append(_foregrounds(foregrounds, tolerance))
    return pd.concat(parts, ignore_index=True)


def verify_sphere(table3: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    """The sphere's known answer (rule sphere_tables): each cell of its Tables 3 against the counts.

    Per channel, estimator, flux limit and m = 3, 4: the mean over skies of K_m against the counts
    model's (eqs 27, 29), in errors of that mean; n = skies.  alpha and A have no truth there (the
    counts model is not a power law).

    Parameters
    ----------
    table3 : pandas.DataFrame
        ``results/sphere/tables/table3_cumulant_fit.csv`` (:func:`psng.sphere.tables.powerlaw_table`).
    tolerance : float
        k, in errors of the mean (``verify.tolerance_errors``).

    Returns
    -------
    pandas.DataFrame
        The columns of :func:`verify_table`, check ``sphere_known_answer``.
    """

    def label(x, m):
        return f"{x.channel} {x.estimator} {x.flux_limit_jy:g} Jy k{m}"

    columns = ("k{m}_mean", "k{m}_true", "k{m}_error_of_mean")
    return _per_order("sphere_known_answer", table3, label, columns, table3["skies"].to_numpy(float), tolerance)


def verify_maps(cumulants: pd.DataFrame, tolerance: float) -> pd.DataFrame:
    """A map chain's known answer (rule map_cumulants): its training skies' K3, K4 against their counts.

    Per map and m = 3, 4 where the map's counts give a truth (``model_truth``) and two or more
    training skies (``model_skies``: the null's skies plus sources of the counts, fitted as the
    map is): their mean against the truth, in errors of that mean (``model_scatter`` /
    sqrt(``model_skies``)).  alpha and A are not judged: the mean of the skies' alphas is biased
    by eqs 32-34's nonlinearity.

    Parameters
    ----------
    cumulants : pandas.DataFrame
        The ``results/maps/<map>/cumulants.csv`` of the maps, concatenated
        (:meth:`psng.sphere.tables.CumulantFit.table`).
    tolerance : float
        k, in errors of the mean (``verify.tolerance_errors``).

    Returns
    -------
    pandas.DataFrame
        The columns of :func:`verify_table`, check ``map_known_answer``.
    """
    c = cumulants[cumulants["quantity"].isin(["k3", "k4"]) & np.isfinite(cumulants["model_truth"]) & (cumulants["model_skies"] >= 2)]
    labels = [f"{x.map} {x.quantity} (training skies, {x.flux_limit_jy:g} Jy)" for x in c.itertuples()]
    pull = (c["model_mean"] - c["model_truth"]) / (c["model_scatter"] / np.sqrt(c["model_skies"]))
    return _cells("map_known_answer", labels, pull, c["model_skies"].to_numpy(float), tolerance)


def failures(table: pd.DataFrame) -> list[str]:
    """One line per failed cell: the check, the cell, its pull, tolerance and n."""
    out = []
    for x in table[~table["passed"].astype(bool)].itertuples():
        n = "" if pd.isna(x.n) else f", n = {int(x.n)}"
        out.append(f"FAILED {x.check}: {x.cell}: pull {x.pull:+.2f} errors of the mean, tolerance {x.tolerance:g}{n}")
    return out


def check_rates(table: pd.DataFrame) -> pd.DataFrame:
    """Per check: cells, failures, tolerance, the largest |pull| and the false-failure rate (at most
    the sum of its cells')."""
    t = table.assign(abs_pull=table["pull"].abs(), failed=~table["passed"].astype(bool))
    g = t.groupby("check", sort=False)
    out = g.agg(
        cells=("cell", "size"),
        failed=("failed", "sum"),
        tolerance=("tolerance", "first"),
        largest_abs_pull=("abs_pull", "max"),
        false_failure_rate=("false_failure_rate", lambda p: float(min(1.0, np.sum(p)))),
    )
    return out.reset_index()


def report_lines(table: pd.DataFrame) -> list[str]:
    """What ``snakemake verify`` prints: one line per check (cells, failures, tolerance,
    false-failure rate), then one per failed cell, or that every check passes."""
    lines = [
        f"{x.check}: {x.cells} cells, {x.failed} failed, tolerance {x.tolerance:g} errors of the mean, "
        f"false-failure rate <= {x.false_failure_rate:.2g}"
        for x in check_rates(table).itertuples()
    ]
    return lines + (failures(table) or ["verify: every check passes"])
