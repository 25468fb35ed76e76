"""Section 4.1: the point-source cumulants K3, K4 from wavelet-filtered maps (Tables 2-4).

The GLS fit of eqs 24-25 of the nine MHW1-3 cumulants of a patch to the eq. 14 factors, and its two estimators
(:data:`ESTIMATORS`).  The derivation: ``docs/models.md``, "Point-source cumulants and the power law", Table 3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from psng.io import pivot_unique
from psng.labels import MHW_FILTERS, NOISE_ZONES, TABLE2_CMB, TABLE2_FOREGROUNDS, mhw_order, table2_noise_row, table2_sources_row
from psng.sky.instrument import Channel
from psng.theory import mhw_cumulant_factor, powerlaw_from_cumulants
from psng.units import arcmin_to_rad, flux_to_temperature_factor

__all__ = [
    "mean_rms",
    "ESTIMATORS",
    "GLSFit",
    "gls_fit",
    "gls_error",
    "fit_design",
    "fit_columns",
    "fit_matrix",
    "design_against_sources",
    "FitInputs",
    "fit_inputs",
    "fit_inputs_report",
    "design_report",
    "estimate_patches",
    "half_sky_summary",
    "fit_bias",
    "estimator_order",
    "COMPONENT_COLUMNS",
    "COMPONENT_ROWS",
    "component_cumulants",
    "powerlaw_half_skies",
    "unsolvable_counts",
]

_ORDER = {3: "k3", 4: "k4"}
#: what each estimator subtracts from a patch's filtered K3, K4 before the fit: the gaussian
#: set's mean of this component, per zone and fit column
ESTIMATORS = {
    "gaussian_total": "total",  # CMB + noise, with the finite-patch bias of the sample cumulants
    "noise_only": "noise",  # the paper's: the mean noise contribution
}


@dataclass(frozen=True)
class GLSFit:
    """The GLS fit of one amplitude to each row of values (eqs 24-25): :func:`gls_fit`.

    ``estimate`` (n,): K per row; ``error``: its standard error 1 / sqrt(g^T C^-1 g);
    ``weights`` (p,): w = C^-1 g / g^T C^-1 g, so that K = w . values; ``chi2`` (n,): each
    row's residual chi^2 (eq. 24 at K, p - 1 degrees of freedom).
    """

    estimate: np.ndarray
    error: float
    weights: np.ndarray
    chi2: np.ndarray


def gls_fit(values: np.ndarray, design: np.ndarray, covariance: np.ndarray) -> GLSFit:
    """Generalised least squares for one amplitude (eqs 24-25): values (n, p) = design (p) x K + noise of covariance (p, p).

    The one fit of Tables 3 and 5 on every geometry: the flat patches (design :func:`fit_design`),
    the sphere's kept skies and a user's map (:func:`psng.sphere.tables.design_matrix`).

    Parameters
    ----------
    values : numpy.ndarray
        c (or d), shape (n, p) or (p,): the filtered K3 (K4) of each fit column, the Gaussian
        part subtracted.
    design : numpy.ndarray
        g (or h), shape (p,): the eq. 14 factors of the columns.
    covariance : numpy.ndarray
        C (or D), shape (p, p): of the values over Gaussian skies.

    Returns
    -------
    GLSFit

    Raises
    ------
    ValueError
        If the shapes do not match or g^T C^-1 g is not positive.

    Examples
    --------
    >>> import numpy as np
    >>> from psng.analysis.cumulant_fit import gls_fit
    >>> fit = gls_fit(np.array([[2.0, 4.0]]), np.array([1.0, 2.0]), np.eye(2))
    >>> float(fit.estimate[0]), float(fit.chi2[0]), round(float(fit.error) ** 2, 12)
    (2.0, 0.0, 0.2)
    """
    values, design = np.atleast_2d(np.asarray(values, dtype=float)), np.asarray(design, dtype=float)
    cov = np.asarray(covariance, dtype=float)
    if cov.shape != (design.size, design.size) or values.shape[1] != design.size:
        raise ValueError(f"GLS shapes do not match: values {values.shape}, design {design.shape}, covariance {cov.shape}")
    w = np.linalg.solve(cov, design)  # C^-1 g
    info = float(design @ w)  # g^T C^-1 g
    if not info > 0:
        raise ValueError(f"GLS information g^T C^-1 g = {info} is not positive: covariance not positive definite?")
    error = 1.0 / np.sqrt(info)
    estimate = values @ w / info
    resid = values - np.outer(estimate, design)
    chi2 = np.einsum("ij,ji->i", resid, np.linalg.solve(cov, resid.T))
    return GLSFit(estimate, error, w * error**2, chi2)


def gls_error(design: np.ndarray, covariance: np.ndarray) -> float:
    """The standard error of the GLS amplitude (eqs 24-25), 1 / sqrt(g^T C^-1 g).

    Parameters
    ----------
    design : numpy.ndarray
        g (or h), shape (p,): the eq. 14 factors of the fit columns (dimensionless).
    covariance : numpy.ndarray
        C (or D), shape (p, p): the covariance of the filtered K3 (K4) over the gaussian set
        ((Delta T / T)^6 or ^8).

    Returns
    -------
    float
        The error of one patch's K3 (K4) estimate, in the units of K3 (K4) of the pixel map.
    """
    return gls_fit(np.zeros((1, np.size(design))), design, covariance).error


def fit_columns(rows: pd.DataFrame) -> list[tuple[str, float]]:
    """The (filter, scale offset) columns of the fit, in a fixed order."""
    sel = rows[rows["filter"].isin(MHW_FILTERS)]
    return sorted({(f, float(o)) for f, o in zip(sel["filter"], sel["scale_offset_arcmin"], strict=True)})


def fit_design(m: int, scales: dict, channel: Channel, pixel_rad: float, columns) -> np.ndarray:
    """g^i (m = 3) or h^i (m = 4): eq. 14 for MHWn at each fit scale (``scales``: the
    optimal-scale file; ``columns``: (filter, offset) pairs)."""
    gamma = channel.gamma_rad
    out = []
    for filt, offset in columns:
        entry = scales[filt]
        r = [s for s in entry["fit_scales_arcmin"] if np.isclose(s - entry["scale_arcmin"], offset)]
        if len(r) != 1:
            raise ValueError(f"{channel.name}: no fit scale of {filt} at offset {offset:+g}' in the scales file")
        out.append(mhw_cumulant_factor(m, mhw_order(filt), float(arcmin_to_rad(r[0])), pixel_rad, gamma))
    return np.array(out)


def fit_matrix(rows: pd.DataFrame, component: str, stat: str, columns) -> pd.DataFrame:
    """One row per (zone, patch[, case, half_sky]), one column per fit (filter, offset)."""
    sel = rows[(rows["component"] == component) & rows["filter"].isin(MHW_FILTERS)]
    index = [c for c in ("case", "flux_limit_jy", "zone", "half_sky", "patch") if c in sel.columns and sel[c].notna().any()]
    wide = pivot_unique(sel, index, ["filter", "scale_offset_arcmin"], stat)
    return wide[list(columns)]


@dataclass(frozen=True)
class FitInputs:
    """What the fit of one channel needs from the gaussian set: per estimator, zone and order
    m, the mean contribution it subtracts (vector over the fit columns; :data:`ESTIMATORS`),
    per zone and m the covariance C (m = 3) or D (m = 4); and the designs g, h."""

    columns: tuple
    offset: dict  # (estimator, zone, m) -> (p,)
    covariance: dict  # (zone, m) -> (p, p)
    design: dict  # m -> (p,)
    n_null: dict  # zone -> number of gaussian patches
    offset_covariance: dict  # (estimator, zone, m) -> (p, p): of the mean subtracted (a Monte Carlo estimate too)


def fit_inputs(null_rows: pd.DataFrame, scales, channel: Channel, pixel_rad: float) -> FitInputs:
    """C, D and the mean contributions to subtract (every estimator) from the gaussian set of
    one channel.

    Parameters
    ----------
    null_rows : pandas.DataFrame
        The gaussian set's patch rows of the channel.
    scales : dict or str or path
        The channel's optimal scales (rule optimal_scales): the file's dict, or the JSON file.
    channel : Channel
        The channel (its beam, gamma of eq. 4).
    pixel_rad : float
        The pixel side (radians).

    Returns
    -------
    FitInputs
    """
    if not isinstance(scales, dict):
        import json

        with open(scales) as f:
            scales = json.load(f)
    columns = tuple(fit_columns(null_rows[null_rows["component"] == "total"]))
    offset, offset_cov, covariance, n_null = {}, {}, {}, {}
    for m, stat in _ORDER.items():
        wide = {comp: fit_matrix(null_rows, comp, stat, columns) for comp in set(ESTIMATORS.values())}
        total = wide["total"]
        for zone in NOISE_ZONES:
            t = total.xs(zone, level="zone").to_numpy()
            if t.shape[0] <= len(columns) + 1:
                raise ValueError(
                    f"{channel.name}, {zone} zone: {t.shape[0]} gaussian patches cannot give a {len(columns)} x {len(columns)} "
                    f"covariance matrix (C, D need more than {len(columns) + 1}; raise sets.gaussian.{zone})"
                )
            for estimator, comp in ESTIMATORS.items():
                sub = wide[comp].xs(zone, level="zone").to_numpy()
                offset[(estimator, zone, m)] = sub.mean(axis=0)
                offset_cov[(estimator, zone, m)] = np.cov(sub, rowvar=False) / sub.shape[0]
            covariance[(zone, m)] = np.cov(t, rowvar=False)
            n_null[zone] = t.shape[0]
    design = {m: fit_design(m, scales, channel, pixel_rad, columns) for m in _ORDER}
    return FitInputs(columns, offset, covariance, design, n_null, offset_cov)


def fit_inputs_report(channel: str, inputs: FitInputs) -> str:
    """The log lines of a channel's fit inputs: patches per zone and fit columns, and per zone
    and order the covariance's condition number and the GLS error of one patch (:func:`gls_error`).

    Parameters
    ----------
    channel : str
        The channel's name.
    inputs : FitInputs
        :func:`fit_inputs` of the channel.

    Returns
    -------
    str
        One line per (zone, order m) after a header line.
    """
    lines = [f"{channel}: gaussian patches per zone {inputs.n_null}; fit columns {inputs.columns}"]
    for (zone, m), cov in sorted(inputs.covariance.items()):
        error = gls_error(inputs.design[m], cov)
        lines.append(f"  {zone} K{m}: covariance condition number {np.linalg.cond(cov):.3g}, GLS error {error:.3g}")
    return "\n".join(lines)


def design_report(design: pd.DataFrame) -> str:
    """One log line: the range of the ratios of :func:`design_against_sources` (1 where eq. 14 holds).

    Parameters
    ----------
    design : pandas.DataFrame
        :func:`design_against_sources` (column ``ratio``, dimensionless).

    Returns
    -------
    str
        ``"design vs simulation: ratio <min> - <max>"``.
    """
    return f"design vs simulation: ratio {design.ratio.min():.4f} - {design.ratio.max():.4f}"


def design_against_sources(fit_rows: pd.DataFrame, inputs: FitInputs) -> pd.DataFrame:
    """Eq. 14 against the simulated source maps: per order m (3: g^i, 4: h^i), fit column
    (filter, scale offset) and flux limit, the fit set's mean filtered source K_m over its mean
    pixel source K_m (``simulated``), the design coefficient of eq. 14 (``design_eq14``) and
    their ratio (1 where eq. 14 holds).  ``fit_rows``: the fit set's rows of one channel;
    ``inputs``: its :func:`fit_inputs` (columns and designs)."""
    src = fit_rows[fit_rows.component == "sources"]
    rows = []
    for m, stat in _ORDER.items():
        for (filt, offset), g in zip(inputs.columns, inputs.design[m], strict=True):
            for flux, block in src.groupby("flux_limit_jy"):
                filtered = block[(block["filter"] == filt) & np.isclose(block.scale_offset_arcmin, offset)][stat].mean()
                pixel = block[block["filter"] == "pixel"][stat].mean()
                rows.append(
                    dict(
                        m=m,
                        filter=filt,
                        scale_offset_arcmin=offset,
                        flux_limit_jy=flux,
                        design_eq14=g,
                        simulated=filtered / pixel,
                        ratio=filtered / pixel / g,
                    )
                )
    return pd.DataFrame(rows)


def estimate_patches(fit_rows: pd.DataFrame, inputs: FitInputs) -> pd.DataFrame:
    """Per patch of the fit set and estimator (column ``estimator``, :data:`ESTIMATORS`): the
    GLS K3, K4 (eqs 24-25) with their standard errors, and the source-only pixel cumulants
    K3_ps, K4_ps of the same patch."""
    src = fit_rows[(fit_rows["component"] == "sources") & (fit_rows["filter"] == "pixel")]
    wides = {m: fit_matrix(fit_rows, "total", stat, inputs.columns) for m, stat in _ORDER.items()}
    out = []
    for estimator in ESTIMATORS:
        est = None
        for m, stat in _ORDER.items():
            wide = wides[m]
            parts = []
            for zone in NOISE_ZONES:
                block = wide.xs(zone, level="zone", drop_level=False)
                values = block.to_numpy() - inputs.offset[(estimator, zone, m)]
                cov = inputs.covariance[(zone, m)]
                fit = gls_fit(values, inputs.design[m], cov)
                # the error of the subtracted mean, common to every patch of the zone: the GLS
                # weights applied to the covariance of that mean
                w = fit.weights
                offset_se = float(np.sqrt(w @ inputs.offset_covariance[(estimator, zone, m)] @ w))
                frame = {stat: fit.estimate, f"{stat}_se": fit.error, f"{stat}_offset_se": offset_se}
                parts.append(pd.DataFrame(frame, index=block.index))
            part = pd.concat(parts)
            est = part if est is None else est.join(part)
        ps = src.set_index(list(est.index.names))[["k3", "k4"]].rename(columns={"k3": "k3_ps", "k4": "k4_ps"})
        out.append(est.join(ps).reset_index().assign(estimator=estimator))
    return pd.concat(out, ignore_index=True)


def mean_rms(frame: pd.DataFrame, by, cols) -> pd.DataFrame:
    """Mean and rms (ddof=1) of ``cols`` over the rows of each group of ``by`` (columns
    ``<col>_mean``, ``<col>_rms``), as the paper's tables give them over half skies."""
    agg = frame.groupby(by)[list(cols)].agg(["mean", "std"])
    agg.columns = [f"{c}_{'mean' if s == 'mean' else 'rms'}" for c, s in agg.columns]
    return agg


def half_sky_summary(patches: pd.DataFrame) -> pd.DataFrame:
    """Table 3 per estimator and flux limit: half-sky means (126 patches) of K3, K4, K3_ps,
    K4_ps and the relative errors |K - K_ps| / K_ps (percent) of each half sky; then mean and
    rms (ddof=1) over the half skies."""
    cols = ["k3", "k4", "k3_ps", "k4_ps"]
    by = ["estimator", "flux_limit_jy"]
    per_half = patches.groupby(by + ["half_sky"])[cols].mean()
    per_half["dk3"] = 100 * (per_half.k3 - per_half.k3_ps).abs() / per_half.k3_ps
    per_half["dk4"] = 100 * (per_half.k4 - per_half.k4_ps).abs() / per_half.k4_ps
    # the subtracted mean's error, common to every patch of a zone: in a half-sky mean each
    # zone enters with its share of the patches, (sum_z (n_z / n)^2 se_z^2)^1/2
    for m in ("k3", "k4"):
        if f"{m}_offset_se" in patches.columns:
            zones = patches.groupby(by + ["half_sky", "zone"])[f"{m}_offset_se"].agg(["size", "first"])
            share = zones["size"] / zones.groupby(level=by + ["half_sky"])["size"].transform("sum")
            per_half[f"{m}_offset_error"] = np.sqrt(((share * zones["first"]) ** 2).groupby(level=by + ["half_sky"]).sum())
    agg = mean_rms(per_half, by, per_half.columns)
    agg["n_half_skies"] = per_half.groupby(by).size()
    return agg.reset_index(), per_half.reset_index()


def fit_bias(per_half: pd.DataFrame) -> pd.DataFrame:
    """Table 3 from the half-sky means: mean and rms over half skies of K3, K3_ps, dK3, K4,
    K4_ps, dK4 per estimator and flux limit, and the bias of the fit, the mean over half
    skies of K - K_ps, in errors of that mean.  That error has two parts: the scatter of the
    half skies, rms(K - K_ps) / sqrt(n), and the error of the gaussian-set mean that every
    half sky subtracted (``<m>_offset_error``, common to all of them, so not reduced by
    sqrt(n)); ``<m>_bias_error`` is their quadrature sum."""
    by = ["estimator", "flux_limit_jy"]
    frame = per_half.assign(k3_bias=per_half.k3 - per_half.k3_ps, k4_bias=per_half.k4 - per_half.k4_ps)
    agg = mean_rms(frame, by, ["k3", "k3_ps", "dk3", "k4", "k4_ps", "dk4", "k3_bias", "k4_bias"])
    n = frame.groupby(by).size()
    agg["n_half_skies"] = n
    for m in ("k3", "k4"):
        offset = frame.groupby(by)[f"{m}_offset_error"].mean() if f"{m}_offset_error" in frame.columns else 0.0
        agg[f"{m}_offset_error"] = offset
        agg[f"{m}_bias_error"] = np.sqrt(agg[f"{m}_bias_rms"] ** 2 / n + offset**2)
        agg[f"{m}_bias_in_errors"] = agg[f"{m}_bias_mean"] / agg[f"{m}_bias_error"]
    return agg.reset_index()


def estimator_order(default: str):
    """A ``sort_values`` key: the ``default`` estimator first, other columns as they are."""

    def key(col: pd.Series) -> pd.Series:
        return (col != default).astype(int) if col.name == "estimator" else col

    return key


#: The patch columns that :func:`component_cumulants` reads (Table 2).
COMPONENT_COLUMNS = ("channel", "case", "flux_limit_jy", "zone", "patch", "half_sky", "component", "filter", "k3", "k4")
#: The rows it reads, as a filter of the Parquet readers: the pixel (unfiltered) and beam rows.
COMPONENT_ROWS = [("filter", "in", ["pixel", "beam"])]


def component_cumulants(fit_rows: pd.DataFrame, flux_limits) -> pd.DataFrame:
    """Table 2: K3, K4 of each component (noise per zone unfiltered; CMB, foregrounds and
    sources below each of ``flux_limits`` that was simulated, after the beam), mean of each half
    sky, then mean and rms over the half skies.  ``flux_limits``: the table's source rows
    (``reporting.flux_limits_jy``; the paper's: 1, 0.5, 0.1 Jy).  CMB, noise and foregrounds
    are shared by the flux-limit cases of a patch, so they are taken from one case."""
    first = fit_rows["case"].iloc[0]
    one_case = fit_rows[fit_rows["case"] == first]
    pieces = []
    for zone in NOISE_ZONES:
        sel = one_case[(one_case.component == "noise") & (one_case["filter"] == "pixel") & (one_case.zone == zone)]
        pieces.append((table2_noise_row(zone), sel))
    for comp, label in (("cmb", TABLE2_CMB), ("foregrounds", TABLE2_FOREGROUNDS)):
        sel = one_case[(one_case.component == comp) & (one_case["filter"] == "beam")]
        if len(sel):
            pieces.append((label, sel))
    for flux in flux_limits:
        sel = fit_rows[(fit_rows.component == "sources") & (fit_rows["filter"] == "beam") & np.isclose(fit_rows.flux_limit_jy, flux)]
        if len(sel):
            pieces.append((table2_sources_row(flux), sel))
    out = []
    for label, sel in pieces:
        per_half = sel.groupby("half_sky")[["k3", "k4"]].mean()
        out.append(
            dict(
                component=label,
                k3_mean=per_half.k3.mean(),
                k3_rms=per_half.k3.std(ddof=1),
                k4_mean=per_half.k4.mean(),
                k4_rms=per_half.k4.std(ddof=1),
                n_half_skies=len(per_half),
            )
        )
    return pd.DataFrame(out)


def powerlaw_half_skies(per_half: pd.DataFrame, channel: Channel, pixel_area_sr: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Table 5: alpha and A per half sky from eqs 32-34, from the MHWF estimates and from the
    source-only cumulants, with relative errors (percent); then mean and rms over half skies,
    per estimator and flux limit.

    A half sky outside the domain of eqs 32-34 (:func:`psng.theory.powerlaw_from_cumulants`:
    K3 <= 0, K4 <= 0 or c >= 1) gives NaN and is counted, never dropped silently: per half sky
    ``excluded`` names why ('' if kept), and per group :func:`unsolvable_counts`."""
    g = flux_to_temperature_factor(channel.frequency_ghz)
    rows = per_half.copy()
    for suffix, k3, k4 in (("", "k3", "k4"), ("_ps", "k3_ps", "k4_ps")):
        law = powerlaw_from_cumulants(rows[k3].to_numpy(), rows[k4].to_numpy(), rows.flux_limit_jy.to_numpy(), g, pixel_area_sr)
        rows[f"alpha{suffix}"] = law.alpha
        rows[f"a{suffix}"] = law.amplitude
        rows[f"excluded{suffix}"] = law.reason
    rows["dalpha"] = 100 * (rows.alpha - rows.alpha_ps).abs() / rows.alpha_ps
    rows["da"] = 100 * (rows.a - rows.a_ps).abs() / rows.a_ps
    cols = ["alpha", "alpha_ps", "dalpha", "a", "a_ps", "da"]
    by = ["estimator", "flux_limit_jy"]
    agg = mean_rms(rows, by, cols).join(unsolvable_counts(rows, by, "half_sky"))
    return agg.reset_index(), rows


def unsolvable_counts(samples: pd.DataFrame, by, sample: str) -> pd.DataFrame:
    """Per group of ``by``: the samples eqs 32-34 solve and those they exclude, with why.

    The one count of Table 5's unsolvable samples, the flat half skies' and the sphere's skies'.

    Parameters
    ----------
    samples : pandas.DataFrame
        One row per sample: ``alpha`` (NaN where excluded), ``excluded`` (the reason of
        :func:`psng.theory.powerlaw_from_cumulants`, '' if solved) and the ``sample`` column.
    by : list of str
        The group columns.
    sample : str
        The column naming a sample (``half_sky``; a sphere's ``sky``, whose kept sky is a half sky).

    Returns
    -------
    pandas.DataFrame
        Index ``by``: ``n_defined``, ``n_excluded`` and ``excluded_half_skies`` ("<sample>:<reason>"
        separated by spaces).
    """
    groups = samples.groupby(by)
    out = pd.DataFrame({"n_defined": groups.alpha.count()})
    out["n_excluded"] = groups.excluded.apply(lambda e: int((e != "").sum()))
    out["excluded_half_skies"] = groups.apply(
        lambda b: " ".join(f"{int(h)}:{r}" for h, r in zip(b[sample], b.excluded, strict=True) if r), include_groups=False
    )
    return out
