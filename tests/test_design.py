"""Eq. 14 against the source maps (psng.analysis.cumulant_fit.design_against_sources, the results/fit/
{channel}_design.csv of rule cumulant_fit) and the rows of Table 2
(psng.analysis.cumulant_fit.component_cumulants), on synthetic rows with known answers."""

import numpy as np
import pandas as pd
import pytest

from psng.analysis.cumulant_fit import FitInputs, component_cumulants, design_against_sources
from psng.labels import NOISE_ZONES

COLUMNS = (("mhw1", -1.0), ("mhw1", 0.0), ("mhw2", 0.0), ("mhw3", 1.0))
DESIGN = {3: np.array([0.9, 0.8, 0.5, 0.3]), 4: np.array([0.7, 0.6, 0.3, 0.1])}


def _inputs():
    return FitInputs(columns=COLUMNS, offset={}, covariance={}, design=DESIGN, n_null={}, offset_covariance={})


def _source_rows(rng, factor):
    """Source rows of 5 patches at 0.5 and 1 Jy: random pixel K3, K4 and filtered K_m =
    factor(flux) x design x pixel K_m of the same patch; plus total-map rows of junk at the
    same filters, which the check must not read."""
    rows = []
    for flux in (0.5, 1.0):
        for patch in range(5):
            pixel = dict(k3=rng.uniform(1, 2) * 1e-15, k4=rng.uniform(1, 2) * 1e-19)
            rows.append(dict(component="sources", filter="pixel", scale_offset_arcmin=np.nan, flux_limit_jy=flux, patch=patch, **pixel))
            for i, (filt, offset) in enumerate(COLUMNS):
                filtered = {s: factor[flux] * DESIGN[m][i] * pixel[s] for m, s in ((3, "k3"), (4, "k4"))}
                for comp, values in (("sources", filtered), ("total", dict(k3=1.0, k4=1.0))):
                    rows.append(dict(component=comp, filter=filt, scale_offset_arcmin=offset, flux_limit_jy=flux, patch=patch, **values))
    return pd.DataFrame(rows)


def test_design_against_sources_is_the_ratio_of_filtered_to_pixel_cumulants():
    """Eq. 14: a Poisson source map's filtered K_m is g^i (m = 3) or h^i (m = 4) times its
    pixel K_m.  Rows built to obey it exactly at 1 Jy give simulated = design and ratio 1 (to
    rounding of the means, 1e-12); rows at 0.5 Jy built with 1.1 x the design give ratio 1.1.
    One row per order, fit column and flux limit, in that order; the total-map rows are
    ignored."""
    rows = _source_rows(np.random.default_rng(4), {0.5: 1.1, 1.0: 1.0})
    out = design_against_sources(rows, _inputs())
    assert list(out.columns) == ["m", "filter", "scale_offset_arcmin", "flux_limit_jy", "design_eq14", "simulated", "ratio"]
    assert len(out) == 2 * len(COLUMNS) * 2
    assert list(out.m) == [3] * 8 + [4] * 8
    order = list(zip(out["filter"], out.scale_offset_arcmin, out.flux_limit_jy, strict=True))
    assert order[:8] == [(f, o, s) for f, o in COLUMNS for s in (0.5, 1.0)] == order[8:]
    at1 = out[out.flux_limit_jy == 1.0]
    np.testing.assert_allclose(at1.ratio, 1.0, rtol=1e-12)
    np.testing.assert_allclose(at1.simulated, at1.design_eq14, rtol=1e-12)
    np.testing.assert_allclose(out[out.flux_limit_jy == 0.5].ratio, 1.1, rtol=1e-12)
    for m in (3, 4):
        assert list(out[(out.m == m) & (out.flux_limit_jy == 1.0)].design_eq14) == list(DESIGN[m])


def _component_rows():
    """Fit-set rows of 2 half skies x 3 patches, cases 500mJy and 1000mJy: noise (pixel) per
    zone, CMB and foregrounds (beam) with K3 = half sky + 1 (so half-sky means 1 and 2), the
    same in both cases, and sources (beam) with K3 = flux limit x (half sky + 1)."""
    rows = []
    for case, flux in (("500mJy", 0.5), ("1000mJy", 1.0)):
        for half in (0, 1):
            for patch in range(3):
                base = dict(case=case, flux_limit_jy=flux, half_sky=half, patch=patch)
                v = half + 1.0
                for zone in NOISE_ZONES:
                    rows.append(dict(base, zone=zone, component="noise", filter="pixel", k3=v, k4=2 * v))
                rows.append(dict(base, zone="high", component="cmb", filter="beam", k3=v, k4=2 * v))
                rows.append(dict(base, zone="high", component="foregrounds", filter="beam", k3=v, k4=2 * v))
                rows.append(dict(base, zone="high", component="sources", filter="beam", k3=flux * v, k4=flux * 2 * v))
    return pd.DataFrame(rows)


def test_table2_rows_are_the_flux_limits_asked_for_and_simulated():
    """Table 2 (component_cumulants): one row per noise zone, the CMB, the foregrounds and the
    sources below each flux limit of ``flux_limits`` (reporting.flux_limits_jy) that was
    simulated (1 Jy here; 0.1 Jy is not simulated, 0.5 Jy not asked for); each the mean and
    rms (ddof = 1) over half skies of the half-sky means: half-sky K3 = 1 and 2 give mean 1.5
    and rms 1/sqrt(2) (exact values).  The flux limits have no default: Table 2's rows come
    from the configuration only."""
    rows = _component_rows()
    table = component_cumulants(rows, [1.0, 0.1]).set_index("component")
    assert list(table.index) == ["noise_high", "noise_low", "cmb", "galactic_foregrounds", "point_sources_1.0jy"]
    assert table.loc["cmb", "k3_mean"] == pytest.approx(1.5, rel=1e-12)
    assert table.loc["cmb", "k3_rms"] == pytest.approx(np.sqrt(0.5), rel=1e-12)
    assert table.loc["point_sources_1.0jy", "k4_mean"] == pytest.approx(3.0, rel=1e-12)
    assert (table.n_half_skies == 2).all()
    assert "point_sources_0.5jy" in set(component_cumulants(rows, [0.5]).component)
    with pytest.raises(TypeError):
        component_cumulants(rows)
