"""The known-answer check of section 4 (Tables 3 and 5): an exact power law dn/dS = A S^-alpha through the GLS fit and eqs 32-34.

Rule simulate_powerlaw runs :func:`powerlaw_job`, rule powerlaw_check :func:`judge_powerlaw`;
:func:`powerlaw_recovery` does both in memory.  The simulating half imports neither pandas nor scipy (job
start-up).  The method and its errors: ``docs/models.md``, "Point-source cumulants and the power law", Known answer.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from psng.labels import NOISE_ZONES, case_label
from psng.simulation.inputs import SimJob, SkyInputs
from psng.simulation.simulate import simulate_chunk
from psng.sky.counts import SourceCounts, power_law
from psng.theory import powerlaw_k3, powerlaw_k4
from psng.units import flux_to_temperature_factor

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "powerlaw_counts",
    "powerlaw_job",
    "simulate_powerlaw",
    "judge_powerlaw",
    "recovery_report",
    "powerlaw_recovery",
    "judge_recovery",
    "judge_pooled_powerlaw",
    "law_offset_errors",
    "with_law_offset_errors",
]

#: The purpose of the check's random streams: a sky of its own, apart from the fit set's.
STREAM_PURPOSE = "powerlaw_check"


def powerlaw_counts(check: dict, s_min_jy: float, s_max_jy: float) -> SourceCounts:
    """The check's counts dn/dS = A S^-alpha (eq. 26; ``check``: the ``powerlaw_check`` block,
    ``amplitude`` A and ``alpha``) between ``s_min_jy`` and ``s_max_jy`` (``source_counts``)."""
    return power_law(check["amplitude"], check["alpha"], s_min_jy, s_max_jy, name="powerlaw_check")


def powerlaw_job(flux_limit_jy: float, zone: str, half_skies: int, patches_per_half_sky: int) -> SimJob:
    """One job of the check: ``half_skies`` half skies of ``patches_per_half_sky`` patches of
    one noise zone (those of the fit set, ``sets.fit.<zone>``) at one flux limit, drawn as the
    fit set's but from the streams of purpose ``powerlaw_check``."""
    return SimJob(
        "fit",
        case_label(flux_limit_jy),
        zone,
        range(half_skies * patches_per_half_sky),
        half_sky_size=patches_per_half_sky,
        stream_purpose=STREAM_PURPOSE,
    )


#: The rows of the check's patches: those its fit reads (the total at the fit scales, the sources'
#: pixel cumulants K_ps), and the sources after the beam; the fit set's other components are
#: drawn (the same sky) but not recorded.
POWERLAW_OUTPUTS = {"total": "fit", "sources": None}


def simulate_powerlaw(job: SimJob, channel, patch, sky: SkyInputs, counts: SourceCounts, seed: int):
    """The rows of one job of the check (:func:`powerlaw_job`): :data:`POWERLAW_OUTPUTS` of its
    fit-set patches, with the sources drawn from the power law ``counts``
    (:func:`powerlaw_counts`) instead of ``sky.counts``."""
    return simulate_chunk(job, channel, patch, replace(sky, counts=counts), seed, outputs=POWERLAW_OUTPUTS)


def judge_powerlaw(rows: pd.DataFrame, fit_inputs, channel, patch, *, amplitude: float, alpha: float, tolerance: float) -> pd.DataFrame:
    """Estimate K3, K4 (eqs 24-25), alpha and A (eqs 32-34) from the rows of the check's jobs
    (:func:`simulate_powerlaw`, one channel, every flux limit and zone) and judge them against
    the truth: K3, K4 of the power law from eqs 30-31, and (alpha, A) themselves
    (:func:`judge_recovery`).  ``fit_inputs``: C, D and the noise means from the gaussian set
    (:func:`psng.analysis.cumulant_fit.fit_inputs`)."""
    import pandas as pd

    from psng.analysis.cumulant_fit import estimate_patches, half_sky_summary, powerlaw_half_skies

    g = flux_to_temperature_factor(channel.frequency_ghz)
    patches = estimate_patches(rows, fit_inputs)
    _, per_half = half_sky_summary(patches)
    _, pl = powerlaw_half_skies(per_half, channel, patch.pixel_area_sr)
    truth = {
        flux: {
            "k3": powerlaw_k3(amplitude, alpha, flux, g, patch.pixel_area_sr),
            "k4": powerlaw_k4(amplitude, alpha, flux, g, patch.pixel_area_sr),
            "alpha": alpha,
            "a": amplitude,
        }
        for flux in rows["flux_limit_jy"].unique()
    }
    # the error of one half-sky mean of K3, K4 from the scatter of its patches
    sizes = patches.groupby(["estimator", "flux_limit_jy", "half_sky"]).size().unique()
    if sizes.size != 1:
        raise ValueError(f"{channel.name}: the half skies of the power-law check hold different numbers of patches ({sorted(sizes)})")
    per_half_sky = int(sizes[0])
    floor = patches.groupby(["estimator", "flux_limit_jy"])[["k3", "k4", "k3_ps", "k4_ps"]].std() / np.sqrt(per_half_sky)
    pl = with_law_offset_errors(pl, g, patch.pixel_area_sr)
    out = judge_recovery(pl, truth, tolerance, floor)
    pooled = judge_pooled_powerlaw(pl, truth, tolerance, g, patch.pixel_area_sr)
    out = pd.concat([out, pooled], ignore_index=True)
    out.insert(0, "channel", channel.name)
    return out


def _law(k3, k4, flux, g_sr_per_jy, pixel_area_sr):
    """(alpha, A) of eqs 32-34 as float arrays (NaN outside their domain, :func:`psng.theory.powerlaw_from_cumulants`)."""
    from psng.theory import powerlaw_from_cumulants

    law = powerlaw_from_cumulants(k3, k4, flux, g_sr_per_jy, pixel_area_sr)
    return {"alpha": np.asarray(law.alpha, dtype=float), "a": np.asarray(law.amplitude, dtype=float)}


def law_offset_errors(block: pd.DataFrame, source: str, flux: float, g_sr_per_jy: float, pixel_area_sr: float) -> dict:
    """The errors of alpha and A that the subtracted gaussian-set means make, common to every half sky.

    Eqs 32-34 at the half skies' mean K3, K4 moved up and down by K3's ``k3{source}_offset_error``
    (then K4's): half the difference, a central difference, which the curvature of eqs 32-34
    leaves right to second order (a one-sided step of 3 % in K3 at 70 GHz, 1 Jy gives alpha's
    change 8 % short); a side without a solution leaves the other side's step.  The two changes
    add in quadrature (the two offsets' errors taken as independent, as the rows give no
    covariance).  Zero where the rows carry no offset error (the source-only maps subtract
    nothing).

    Parameters
    ----------
    block : pandas.DataFrame
        One estimator and flux limit's half skies (``k3{source}``, ``k4{source}`` and, optionally,
        their ``_offset_error`` columns).
    source : str
        ``""`` (the MHWF estimates) or ``"_ps"`` (the source-only maps).
    flux : float
        The flux limit (Jy).
    g_sr_per_jy, pixel_area_sr : float
        g(x) (sr Jy^-1) and A_p (sr) of eqs 32-34.

    Returns
    -------
    dict
        ``{"alpha": error, "a": error}`` (alpha's unit 1, A's Jy^-1 sr^-1).
    """
    k3, k4 = float(block[f"k3{source}"].mean()), float(block[f"k4{source}"].mean())
    centre = _law(k3, k4, flux, g_sr_per_jy, pixel_area_sr)
    parts = {"alpha": 0.0, "a": 0.0}
    for m in ("k3", "k4"):
        col = f"{m}{source}_offset_error"
        delta = float(block[col].mean()) if col in block.columns else 0.0
        if delta == 0.0:
            continue
        side = {}
        for sign in (1.0, -1.0):
            moved = {"k3": k3, "k4": k4}
            moved[m] += sign * delta
            side[sign] = _law(moved["k3"], moved["k4"], flux, g_sr_per_jy, pixel_area_sr)
        for q in parts:
            up, down = float(side[1.0][q]), float(side[-1.0][q])
            if np.isfinite(up) and np.isfinite(down):
                step = 0.5 * (up - down)
            else:  # one side has no solution of eqs 32-34: the other side's step (NaN if neither)
                step = up - float(centre[q]) if np.isfinite(up) else float(centre[q]) - down
            parts[q] += step**2
    return {q: float(np.sqrt(v)) for q, v in parts.items()}


def with_law_offset_errors(per_half: pd.DataFrame, g_sr_per_jy: float, pixel_area_sr: float) -> pd.DataFrame:
    """``per_half`` with ``alpha_offset_error``, ``a_offset_error`` and their ``_ps`` twins
    (:func:`law_offset_errors` per estimator and flux limit), which :func:`judge_recovery` adds
    to the mean of the half skies' alphas and As in quadrature."""
    from psng.analysis.verify import POOLED_SOURCES

    out = per_half.copy()
    for (_, flux), block in per_half.groupby(["estimator", "flux_limit_jy"]):
        for source in POOLED_SOURCES:
            errors = law_offset_errors(block, source, flux, g_sr_per_jy, pixel_area_sr)
            for q, error in errors.items():
                out.loc[block.index, f"{q}{source}_offset_error"] = error
    return out


def judge_pooled_powerlaw(per_half: pd.DataFrame, truth: dict, tolerance: float, g_sr_per_jy: float, pixel_area_sr: float):
    """alpha and A from eqs 32-34 of the *mean* K3, K4 over the half skies, against the truth.

    Eqs 32-34 are nonlinear: where one half sky's K4 / K3 is noisy (70 GHz), the mean of the
    half skies' alphas is biased and heavy-tailed (a few half skies near c = 1 give alpha far
    off), so it is no test of the chain.  Applied to the means, the bias is of second order in
    their errors.  The error is the jackknife over half skies (the leave-one-out means through
    eqs 32-34) with, in quadrature, the change that the subtracted gaussian-set means' errors
    (``k3_offset_error``, ``k4_offset_error``, common to every half sky) make.

    Parameters
    ----------
    per_half : pandas.DataFrame
        As :func:`judge_recovery` (``k3``, ``k4``, ``k3_ps``, ``k4_ps`` per half sky).
    truth : dict
        Flux limit -> {``alpha``, ``a``: the law's own}.
    tolerance : float
        Errors of the mean within which a value is ``recovered``.
    g_sr_per_jy, pixel_area_sr : float
        g(x) (sr Jy^-1) and A_p (sr) of eqs 32-34.

    Returns
    -------
    pandas.DataFrame
        The columns of :func:`judge_recovery`, one row per estimator, flux limit, quantity
        (``alpha``, ``a``) and source (:data:`psng.analysis.verify.POOLED_SOURCES`); ``rms`` is NaN.
    """
    import pandas as pd

    from psng.analysis.verify import POOLED_SOURCES, within

    out = []
    for (estimator, flux), block in per_half.groupby(["estimator", "flux_limit_jy"]):
        for source, label in POOLED_SOURCES.items():
            k3, k4 = block[f"k3{source}"].to_numpy(float), block[f"k4{source}"].to_numpy(float)
            n = k3.size
            value = _law(k3.mean(), k4.mean(), flux, g_sr_per_jy, pixel_area_sr)
            loo = _law((k3.sum() - k3) / (n - 1), (k4.sum() - k4) / (n - 1), flux, g_sr_per_jy, pixel_area_sr)
            offset = law_offset_errors(block, source, flux, g_sr_per_jy, pixel_area_sr)
            for quantity in ("alpha", "a"):
                true, mean = truth[flux][quantity], float(value[quantity])
                jack = float(np.sqrt((n - 1) / n * np.sum((loo[quantity] - loo[quantity].mean()) ** 2)))
                error = float(np.hypot(jack, offset[quantity]))
                with np.errstate(divide="ignore", invalid="ignore"):
                    pull = float(np.float64(mean - true) / error)  # +-inf or nan where the error is 0 (exact inputs)
                out.append(
                    dict(
                        estimator=estimator,
                        flux_limit_jy=flux,
                        quantity=quantity,
                        source=label,
                        truth=true,
                        mean=mean,
                        rms=np.nan,
                        n_half_skies=n,
                        n_excluded=0,
                        half_sky_error=error * np.sqrt(n),
                        error_of_mean=error,
                        bias_pct=100 * (mean - true) / true,
                        offset_in_errors=pull,
                        recovered=within(mean, true, error, tolerance),
                    )
                )
    return pd.DataFrame(out)


def recovery_report(result: pd.DataFrame) -> str:
    """The check's verdicts as text for the job's log, 200 characters wide.

    Parameters
    ----------
    result : pandas.DataFrame
        :func:`judge_powerlaw`.

    Returns
    -------
    str
        Every row, every column.
    """
    import pandas as pd

    with pd.option_context("display.width", 200):
        return result.to_string()


def powerlaw_recovery(
    *,
    amplitude: float,
    alpha: float,
    flux_limits_jy,
    half_skies: int,
    patches_per_zone: dict,
    fit_inputs,
    channel,
    patch,
    sky: SkyInputs,
    seed: int,
    s_min_jy: float,
    s_max_jy: float,
    tolerance: float,
) -> pd.DataFrame:
    """The whole check in memory, as the workflow runs it in two steps (rules simulate_powerlaw
    and powerlaw_check): every job of :func:`powerlaw_job` (flux limits descending, zones
    high then low), then :func:`judge_powerlaw`.  ``patches_per_zone``: patches per half sky
    and zone (e.g. 84 high, 42 low); ``sky``: the CMB, scales, noise and foregrounds (its
    counts are replaced by the power law)."""
    import pandas as pd

    counts = powerlaw_counts({"amplitude": amplitude, "alpha": alpha}, s_min_jy, s_max_jy)
    tables = [
        simulate_powerlaw(powerlaw_job(flux, zone, half_skies, patches_per_zone[zone]), channel, patch, sky, counts, seed).to_pandas()
        for flux in sorted(flux_limits_jy, reverse=True)
        for zone in NOISE_ZONES
        if zone in patches_per_zone
    ]
    rows = pd.concat(tables, ignore_index=True)
    return judge_powerlaw(rows, fit_inputs, channel, patch, amplitude=amplitude, alpha=alpha, tolerance=tolerance)


def judge_recovery(per_half: pd.DataFrame, truth: dict, tolerance: float, half_sky_floor: pd.DataFrame | None = None) -> pd.DataFrame:
    """Each recovered quantity's mean over half skies against its truth, in errors of the mean.

    ``per_half``: one row per (estimator, flux_limit_jy, half_sky) with the columns ``k3``,
    ``k4``, ``alpha``, ``a`` (MHWF) and their ``_ps`` twins (source only); ``truth``: flux
    limit -> {quantity: true value}; ``half_sky_floor``: optional lower bound on one half
    sky's error per (estimator, flux_limit_jy) and column; a column ``<col>_offset_error``
    (the error of the subtracted gaussian-set mean, common to every half sky) is added to
    the error of the mean in quadrature.  Returns one row per estimator,
    flux limit, quantity and source with the mean, the half-sky rms, the error of the mean
    rms / sqrt(n), the bias in those errors (``offset_in_errors``) and ``recovered``
    (|bias| <= ``tolerance`` errors)."""
    import pandas as pd

    from psng.analysis.verify import within

    out = []
    for (estimator, flux), block in per_half.groupby(["estimator", "flux_limit_jy"]):
        for quantity, true in truth[flux].items():
            for source in ("", "_ps"):
                col = f"{quantity}{source}"
                values = block[col].dropna().to_numpy()
                mean, rms = (values.mean(), values.std(ddof=1)) if values.size > 1 else (np.nan, np.nan)
                half_sky_error = rms
                if half_sky_floor is not None and col in half_sky_floor.columns:
                    half_sky_error = max(rms, float(half_sky_floor.loc[(estimator, flux), col]))
                error = half_sky_error / np.sqrt(values.size) if values.size else np.nan
                if f"{col}_offset_error" in block.columns:  # the subtracted gaussian-set mean, common to all
                    error = float(np.hypot(error, block[f"{col}_offset_error"].mean()))
                with np.errstate(divide="ignore", invalid="ignore"):
                    offset = (mean - true) / error  # +-inf where the error is 0 (exact inputs), nan at 0 / 0
                out.append(
                    dict(
                        estimator=estimator,
                        flux_limit_jy=flux,
                        quantity=quantity,
                        source="mhwf" if source == "" else "source_only",
                        truth=true,
                        mean=mean,
                        rms=rms,
                        n_half_skies=values.size,
                        n_excluded=len(block) - values.size,
                        half_sky_error=half_sky_error,
                        error_of_mean=error,
                        bias_pct=100 * (mean - true) / true,
                        offset_in_errors=offset,
                        recovered=within(mean, true, error, tolerance),
                    )
                )
    return pd.DataFrame(out)
