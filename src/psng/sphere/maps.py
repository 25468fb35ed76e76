"""Beyond the paper: the section 3 tests and the section 4 fit on a user's HEALPix map.

A map entry of the configuration (``maps.<name>``, :class:`MapEntry`) is cut into gnomonic
patches of the simulations' geometry on a tiling of the kept sky (:mod:`psng.sphere.healpix`).
Each patch gets the rows of the simulations' ``fit`` set for the observed total map
(:func:`map_products`): the map itself (filter ``beam``), MHW1-3 at R_opt - 1', R_opt and
R_opt + 1' of the channel, and the Daubechies detail bands.  The null is a set of Gaussian
full skies (CMB at the map's nside with beam and pixel window, noise per HEALPix pixel)
projected and filtered the same way (:func:`psng.sphere.healpix.null_sky`); it gives

- the 95 % thresholds of each test (:func:`gaussianity`): per filter and statistic, the
  number of patches above it, and the binomial probability of that many or more among
  ``n`` patches if the map were Gaussian (the patches taken as independent); the combined
  statistic is Table 1's linear discriminant, trained on the channel's flat gaussian and fit
  sets at the flux limit nearest the map's, its threshold taken from the map's null;
- C, D and the mean Gaussian K3, K4 of the fit of eqs 24-25 (:func:`fit_cumulants`,
  estimator ``gaussian_total``: the null's mean total filtered K3, K4 is subtracted, so the
  finite-patch bias of the sample K4 cancels), from which eqs 32-34 give alpha and A.

The design factors of eq. 14 take the beam as the map saw it: the Gaussian beam broadened by
the HEALPix pixel (its window) and the nearest-pixel projection (a zero-order hold), each a
top hat of the pixel side a, so gamma_eff^2 = gamma^2 + a^2 / 6 (:func:`effective_channel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
import pyarrow as pa

from psng.analysis.cumulant_fit import fit_columns, fit_design, fit_matrix, gls_estimate
from psng.analysis.power import FisherDiscriminant, threshold
from psng.analysis.power_table import COMBINED, COMBINED_STATISTIC, TEST_COLUMNS, combined_columns, test_statistics
from psng.config.plan import chunks
from psng.filters.statistics import STATISTICS, cumulants, from_moments
from psng.filters.wavelets import mhw_transfer
from psng.flatsky import FlatPatch, forward, inverse
from psng.io import PATCH_SCHEMA
from psng.labels import CASE_GAUSSIAN, MHW_ORDERS, ConfigError
from psng.simulation.simulate import DWT_BANDS, Product, dwt_levels, dwt_moments
from psng.sky.instrument import Channel
from psng.sphere.healpix import nside_of, pixel_side_arcmin
from psng.theory import powerlaw_from_cumulants
from psng.units import arcmin_to_rad, flux_to_temperature_factor

__all__ = [
    "MAP_SET",
    "NULL_SET",
    "MAP_ZONE",
    "MAP_SCHEMA",
    "MapEntry",
    "map_products",
    "patch_statistics",
    "rows_table",
    "effective_channel",
    "nearest_flux_limit",
    "train_combined",
    "read_null",
    "null_observed_cl",
    "tile_map",
    "map_rows",
    "simulate_null",
    "gaussianity",
    "fit_cumulants",
    "TOTAL_ROWS",
    "GAUSSIANITY_COLUMNS",
    "read_scales",
    "tile_map_files",
    "map_patch_rows",
    "null_rms",
    "map_provenance",
    "map_gaussianity",
    "map_cumulants",
    "map_figure",
]

#: ``sim_set`` of a map's own rows and of its null's rows; their ``case``.
MAP_SET, NULL_SET = "map", "map_null"
#: The null pools every tile of the map (zones of the noise are in the null skies themselves).
MAP_ZONE = "sky"

#: The rows of the flat sets' patch files that train a map's combined statistic (``read_patches``
#: filters): the total maps.
TOTAL_ROWS = [("component", "==", "total")]
#: The columns of the rows that the tests on a map read: the tests' own, and the flux limit (the
#: fit-set case the combined statistic is trained on).
GAUSSIANITY_COLUMNS = [*TEST_COLUMNS, "flux_limit_jy"]

#: The contract columns of ``results/patches`` plus where each patch lies on the sky.
MAP_SCHEMA = pa.schema(
    list(PATCH_SCHEMA)
    + [
        pa.field("map", pa.string(), nullable=False),  # the maps.<name> entry
        pa.field("tile", pa.int32(), nullable=False),  # index of the tile in the map's tiling
        pa.field("realisation", pa.int32()),  # null skies: which full sky; null for the map
        pa.field("lon_deg", pa.float64(), nullable=False),  # Galactic longitude of the patch centre
        pa.field("lat_deg", pa.float64(), nullable=False),  # Galactic latitude of the patch centre
        pa.field("kept_fraction", pa.float64(), nullable=False),  # pixels of the patch inside the mask
    ]
)


@dataclass(frozen=True)
class MapEntry:
    """One ``maps.<name>`` entry (keys as in config/README.md).

    Parameters
    ----------
    name : str
        The entry's name.
    path : str
        The HEALPix FITS map.
    units : str
        ``"K_CMB"`` or ``"dT_T"``, the map's and its rms map's (:data:`psng.sphere.healpix.UNITS`).
    channel : str
        The channel of ``channels`` the map is analysed as.
    flux_limit_jy : float
        The flux limit above which sources are taken as removed from the map (Jy).
    mask : str or None
        A HEALPix mask at the map's nside (kept where > 1/2), or None.
    rms : str or None
        A HEALPix map of the noise rms per pixel (in ``units``), or None: the channel's zones.
    b_min_deg : float
        The lowest Galactic latitude |b| of the patches (deg).
    max_masked_fraction : float
        The largest fraction of a used patch's pixels outside the kept sky.
    null_realisations : int
        The Gaussian full skies of the map's null.
    realisations_per_job : int
        The full skies per ``map_null`` job.
    border_pixels : int
        Pixels left out at each side of the MHW statistics of the patches.
    """

    name: str
    path: str
    units: str
    channel: str
    flux_limit_jy: float
    mask: str | None
    rms: str | None
    b_min_deg: float
    max_masked_fraction: float
    null_realisations: int
    realisations_per_job: int
    border_pixels: int

    @classmethod
    def from_config(cls, name: str, block: dict) -> MapEntry:
        """The entry of a ``maps.<name>`` block.

        Parameters
        ----------
        name : str
            The entry's name.
        block : dict
            ``maps.<name>``, validated (every field but ``name``; other keys ignored).

        Returns
        -------
        MapEntry
            The entry.
        """
        return cls(name, **{k: block[k] for k in cls.__dataclass_fields__ if k != "name"})

    @property
    def null_chunks(self) -> list[range]:
        """The realisations of each null job: :func:`psng.config.plan.chunks` of the null's realisations.

        Consecutive ranges of ``realisations_per_job``, as a set's patches are cut into jobs.
        """
        return chunks(self.null_realisations, self.realisations_per_job)


def map_products(scales: dict, daubechies, npix: int) -> list[Product]:
    """The rows of each map patch: the fit set's rows of the observed total map.

    The map itself (``beam``), MHW1-3 at each fit scale, and the DWT bands of each wavelet.

    Parameters
    ----------
    scales : dict
        ``"mhw1"`` .. ``"mhw3"`` -> ``scale_arcmin`` (R_opt) and ``fit_scales_arcmin`` (arcmin),
        the channel's optimal scales (:func:`read_scales`).
    daubechies : sequence of str
        The Daubechies wavelets of the tests (PyWavelets names).
    npix : int
        The patch side (pixels), which sets the DWTs' number of levels.

    Returns
    -------
    list of psng.simulation.simulate.Product
        The rows, in order.
    """
    out = [Product("total", "beam")]
    for n in MHW_ORDERS:
        entry = scales[f"mhw{n}"]
        r_opt = float(entry["scale_arcmin"])
        out += [Product("total", f"mhw{n}", float(r), round(float(r) - r_opt, 9)) for r in entry["fit_scales_arcmin"]]
    for wavelet in daubechies:
        for level in range(1, dwt_levels(npix, wavelet) + 1):
            out += [Product("total", wavelet, dwt_level=level, dwt_band=band) for band in DWT_BANDS]
    return out


def patch_statistics(patches: np.ndarray, products: list[Product], patch: FlatPatch, border: int) -> np.ndarray:
    """k2, k3, k4, skewness, kurtosis of each row of each projected patch.

    The map (``beam``) and its MHW maps with ``border`` pixels left out per side (the patches
    are not periodic: the filters wrap at their edges), the DWT bands whole (as the map's null,
    which is processed the same way, so the thresholds account for the edges).

    Parameters
    ----------
    patches : numpy.ndarray
        Shape (n, npix, npix): the projected patches (Delta T / T).
    products : list of psng.simulation.simulate.Product
        The rows (:func:`map_products`).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    border : int
        Pixels left out at each side of the map and MHW statistics.

    Returns
    -------
    numpy.ndarray
        Shape (n, rows, 5): k2, k3, k4 ((Delta T / T)^2, ^3, ^4), skewness and kurtosis
        (dimensionless), :data:`psng.filters.statistics.STATISTICS`.
    """
    transfers = {
        i: mhw_transfer(patch.ell, p.mhw_order, float(arcmin_to_rad(p.scale_arcmin))) for i, p in enumerate(products) if p.mhw_order
    }
    stats = np.empty((patches.shape[0], len(products), len(STATISTICS)))
    for row, sky in enumerate(patches):
        spectrum = forward(sky)
        dwt = {}
        for i, p in enumerate(products):
            if p.is_dwt:
                if p.filter not in dwt:
                    dwt[p.filter] = dwt_moments(sky, p.filter)
                stats[row, i] = from_moments(dwt[p.filter][p.dwt_level, p.dwt_band])
            elif i in transfers:
                stats[row, i] = cumulants(inverse(transfers[i] * spectrum, patch.npix), border)
            else:
                stats[row, i] = cumulants(sky, border)
    return stats


def rows_table(
    products: list[Product],
    stats: np.ndarray,
    *,
    entry: MapEntry,
    sim_set: str,
    tiles: np.ndarray,
    lon_deg: np.ndarray,
    lat_deg: np.ndarray,
    kept_fraction: np.ndarray,
    realisation: np.ndarray | None = None,
    n_tiles: int | None = None,
) -> pa.Table:
    """The rows of :func:`patch_statistics` in :data:`MAP_SCHEMA`.

    ``patch`` is the tile for the map and realisation x ``n_tiles`` (the tiling's size) + tile
    for the null (unique per set).

    Parameters
    ----------
    products : list of psng.simulation.simulate.Product
        The rows of each patch.
    stats : numpy.ndarray
        Shape (n, rows, 5): :func:`patch_statistics`.
    entry : MapEntry
        The map.
    sim_set : str
        :data:`MAP_SET` or :data:`NULL_SET`.
    tiles : numpy.ndarray
        Shape (n,): each patch's tile.
    lon_deg, lat_deg : numpy.ndarray
        Shape (n,): each patch's centre (Galactic; deg).
    kept_fraction : numpy.ndarray
        Shape (n,): the fraction of each patch's pixels inside the kept sky.
    realisation : numpy.ndarray, optional
        Shape (n,): the null's full sky of each patch (default None: the map's rows).
    n_tiles : int, optional
        The tiling's size, needed with ``realisation``.

    Returns
    -------
    pyarrow.Table
        Patch-major rows in :data:`MAP_SCHEMA`.

    Raises
    ------
    ValueError
        If ``realisation`` is given without ``n_tiles``.
    """
    n_patch, n_prod = stats.shape[:2]
    n = n_patch * n_prod

    def per_patch(values):
        return np.repeat(np.asarray(values), n_prod)

    def per_row(attr):
        return np.tile(np.array([getattr(p, attr) for p in products], dtype=object), n_patch).tolist()

    tiles = np.asarray(tiles, dtype=np.int64)
    if realisation is None:
        patch_index, real = tiles, pa.nulls(n, pa.int32())
    else:
        if n_tiles is None:
            raise ValueError("the null's rows need n_tiles, the size of the tiling, to number their patches")
        patch_index = np.asarray(realisation) * n_tiles + tiles
        real = pa.array(per_patch(realisation), type=pa.int32())
    columns = {
        "sim_set": pa.array([sim_set] * n, type=pa.string()),
        "channel": pa.array([entry.channel] * n, type=pa.string()),
        "case": pa.array([MAP_SET if sim_set == MAP_SET else CASE_GAUSSIAN] * n, type=pa.string()),
        "flux_limit_jy": pa.nulls(n, pa.float64()),
        "zone": pa.array([MAP_ZONE] * n, type=pa.string()),
        "patch": pa.array(per_patch(patch_index), type=pa.int32()),
        "half_sky": pa.nulls(n, pa.int32()),
        "component": pa.array(per_row("component"), type=pa.string()),
        "filter": pa.array(per_row("filter"), type=pa.string()),
        "scale_arcmin": pa.array(per_row("scale_arcmin"), type=pa.float64()),
        "scale_offset_arcmin": pa.array(per_row("scale_offset_arcmin"), type=pa.float64()),
        "dwt_level": pa.array(per_row("dwt_level"), type=pa.int32()),
        "dwt_band": pa.array(per_row("dwt_band"), type=pa.string()),
        "n_sources": pa.nulls(n, pa.int32()),
    }
    flat = stats.reshape(n, len(STATISTICS))
    for k, name in enumerate(STATISTICS):
        columns[name] = pa.array(flat[:, k], type=pa.float64())
    columns |= {
        "map": pa.array([entry.name] * n, type=pa.string()),
        "tile": pa.array(per_patch(tiles), type=pa.int32()),
        "realisation": real,
        "lon_deg": pa.array(per_patch(lon_deg), type=pa.float64()),
        "lat_deg": pa.array(per_patch(lat_deg), type=pa.float64()),
        "kept_fraction": pa.array(per_patch(kept_fraction), type=pa.float64()),
    }
    return pa.table(columns, schema=MAP_SCHEMA)


def effective_channel(channel: Channel, nside: int) -> Channel:
    """The channel with the beam the map's patches saw: gamma_eff^2 = gamma^2 + a^2 / 6.

    a is the HEALPix pixel side (the pixel's top hat and the nearest-pixel projection's,
    a^2 / 12 each).

    Parameters
    ----------
    channel : psng.sky.instrument.Channel
        The channel as configured.
    nside : int
        The map's nside.

    Returns
    -------
    psng.sky.instrument.Channel
        The channel with ``fwhm_arcmin`` = gamma_eff sqrt(8 ln 2) (arcmin).
    """
    a = pixel_side_arcmin(nside)
    gamma_eff = math.sqrt(channel.gamma_arcmin**2 + a * a / 6.0)
    return replace(channel, fwhm_arcmin=gamma_eff * math.sqrt(8.0 * math.log(2.0)))


def nearest_flux_limit(flux_limits, flux_limit_jy: float) -> float:
    """The simulated flux limit nearest ``flux_limit_jy`` (the lower one on a tie).

    Parameters
    ----------
    flux_limits : iterable of float
        The simulated flux limits (Jy).
    flux_limit_jy : float
        The map's flux limit (Jy).

    Returns
    -------
    float
        The nearest of ``flux_limits`` (Jy).

    Raises
    ------
    ValueError
        If ``flux_limits`` is empty.
    """
    fluxes = np.unique(np.asarray(list(flux_limits), dtype=float))
    if fluxes.size == 0:
        raise ValueError("no simulated flux limit to train the combined statistic on")
    return float(fluxes[np.argmin(np.abs(fluxes - flux_limit_jy))])


def train_combined(flat_null_rows: pd.DataFrame, flat_fit_rows: pd.DataFrame, flux_limit_jy: float) -> tuple[FisherDiscriminant, float]:
    """Table 1's combined statistic for a map, trained on the channel's flat sets.

    The discriminant between the channel's flat gaussian set and its fit set at the simulated
    flux limit nearest ``flux_limit_jy``.

    Parameters
    ----------
    flat_null_rows : pandas.DataFrame
        The total rows of the channel's flat gaussian set.
    flat_fit_rows : pandas.DataFrame
        The total rows of its fit set (column ``flux_limit_jy``, Jy).
    flux_limit_jy : float
        The map's flux limit (Jy).

    Returns
    -------
    fisher : psng.analysis.power.FisherDiscriminant
        The discriminant (of the MHW skewness and kurtosis at the optimal scales).
    trained_at : float
        The flux limit it was trained at (Jy), :func:`nearest_flux_limit`.
    """
    trained_at = nearest_flux_limit(flat_fit_rows["flux_limit_jy"].dropna(), flux_limit_jy)
    null = test_statistics(flat_null_rows)
    alt = test_statistics(flat_fit_rows[np.isclose(flat_fit_rows["flux_limit_jy"], trained_at)])
    cols = combined_columns(null)
    return FisherDiscriminant.fit(null[cols].to_numpy(), alt[cols].to_numpy()), trained_at


def gaussianity(map_rows: pd.DataFrame, null_rows: pd.DataFrame, significance: float, combined=None) -> pd.DataFrame:
    """The tests on a map's patches: per test, the patches above the null's threshold and their p-value.

    Per test (filter, DWT level and band, statistic): patches, patches above the null's
    1 - significance quantile, the binomial probability of at least that many (``p_value``),
    and ``detected`` (p_value < significance).  ``null_count_sd``: the spread of the count
    above the threshold over the null's full skies, beside the binomial one
    (``binomial_sd``): where it is larger, neighbouring patches are correlated and the
    binomial p-value is too small.  The null's ``patch`` is realisation x tiles + tile, as
    :func:`rows_table` numbers it.

    Parameters
    ----------
    map_rows : pandas.DataFrame
        The map's rows (:data:`GAUSSIANITY_COLUMNS`).
    null_rows : pandas.DataFrame
        The null's rows; without a ``realisation`` column (e.g. a flat set) they give no
        ``null_count_sd``.
    significance : float
        The tests' size, in (0, 1).
    combined : tuple, optional
        (discriminant, trained_at) of :func:`train_combined`: adds the combined statistic's
        row (default None: none).

    Returns
    -------
    pandas.DataFrame
        One row per test, MHW1-3 first and the combined statistic last: ``filter``,
        ``dwt_level``, ``dwt_band``, ``statistic``, ``n_patches``, ``n_above``,
        ``expected_above``, ``threshold`` (the statistic's units, dimensionless),
        ``n_null``, ``null_count_sd``, ``binomial_sd``, ``p_value``, ``detected`` and
        ``trained_at_jy`` (Jy; NaN but for the combined statistic).
    """
    from scipy.stats import binom

    wide_map, wide_null = test_statistics(map_rows), test_statistics(null_rows)
    columns = [c for c in wide_map.columns if c in wide_null.columns]
    values = {c: (wide_map[c].to_numpy(), wide_null[c].to_numpy()) for c in columns}
    trained = {}
    if combined is not None:
        fisher, trained_at = combined
        cols = combined_columns(wide_null)
        key = (COMBINED, -1, "", COMBINED_STATISTIC)
        values[key] = (fisher(wide_map[cols].to_numpy()), fisher(wide_null[cols].to_numpy()))
        trained[key] = trained_at
    # the full sky of each null patch (realisation x tiles + tile): the spread over the null's
    # skies of their count above the threshold shows how far the patches are from independent
    sky_of = None
    if "realisation" in null_rows.columns:
        sky = null_rows.drop_duplicates("patch").set_index("patch")["realisation"]
        sky_of = pd.factorize(sky.loc[wide_null.index.get_level_values("patch")].to_numpy())[0]
    rows = []
    for key, (on_map, on_null) in values.items():
        filt, level, band, statistic = key
        cut = threshold(on_null, significance)
        n, above = on_map.size, int(np.sum(on_map > cut))
        p = float(binom.sf(above - 1, n, significance))
        counts = np.bincount(sky_of, weights=on_null > cut) if sky_of is not None else np.array([])
        rows.append(
            dict(
                filter=filt,
                dwt_level=None if level < 0 else int(level),
                dwt_band=band or None,
                statistic=statistic,
                n_patches=n,
                n_above=above,
                expected_above=significance * n,
                threshold=cut,
                n_null=on_null.size,
                null_count_sd=float(counts.std(ddof=1)) if counts.size > 1 else np.nan,
                binomial_sd=float(np.sqrt(n * significance * (1 - significance))),
                p_value=p,
                detected=p < significance,
                trained_at_jy=trained.get(key, np.nan),
            )
        )
    out = pd.DataFrame(rows)
    order = {"mhw1": 0, "mhw2": 1, "mhw3": 2, COMBINED: 9}
    out["_o"] = out["filter"].map(lambda f: order.get(f, 5))
    out = out.sort_values(["_o", "filter", "dwt_level", "dwt_band", "statistic"], na_position="first").drop(columns="_o")
    return out.reset_index(drop=True)


def fit_cumulants(
    map_rows: pd.DataFrame, null_rows: pd.DataFrame, scales: dict, channel: Channel, patch: FlatPatch, flux_limit_jy: float
) -> pd.DataFrame:
    """K3, K4 of the map's sources (eqs 24-25), then alpha and A (eqs 32-34) from their means.

    GLS of eqs 24-25 per patch, C, D and the subtracted mean from the null; the estimate is
    the mean over patches; then alpha and A at ``flux_limit_jy`` from the mean K3, K4.

    Errors: delete-one jackknife over the patches (for the K means, the patch scatter over
    sqrt(n)), so patch-to-patch correlations of the sky are not assumed away beyond what a
    jackknife does; for K3, K4 the error of the null's mean, common to every patch, is added
    in quadrature.

    Parameters
    ----------
    map_rows : pandas.DataFrame
        The map's rows.
    null_rows : pandas.DataFrame
        Its null's rows.
    scales : dict
        The channel's optimal scales (:func:`read_scales`).
    channel : psng.sky.instrument.Channel
        The channel with the beam the patches saw, :func:`effective_channel`.
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    flux_limit_jy : float
        The map's flux limit S_lim (Jy).

    Returns
    -------
    pandas.DataFrame
        Rows (``quantity``) ``k3`` ((Delta T / T)^3), ``k4`` ((Delta T / T)^4), ``alpha``
        (dimensionless) and ``a`` (A, Jy^(alpha-1) sr^-1; alpha and A NaN where K3 or K4 <= 0
        or alpha >= 4); columns ``estimate``, ``error``, ``n_patches``, ``jackknife_error``,
        ``null_mean_error`` and ``flux_limit_jy`` (Jy).

    Raises
    ------
    ValueError
        If the null has too few patches for the covariance of the fit's columns.
    """
    null_total = null_rows[null_rows["component"] == "total"]
    columns = tuple(fit_columns(null_total))
    per_patch, null_error = {}, {}
    for m, stat in ((3, "k3"), (4, "k4")):
        x_null = fit_matrix(null_rows, "total", stat, columns).to_numpy()
        x_map = fit_matrix(map_rows, "total", stat, columns).to_numpy()
        if x_null.shape[0] <= len(columns) + 1:
            raise ValueError(f"{x_null.shape[0]} null patches cannot give a {len(columns)}-column covariance (raise null_realisations)")
        offset, cov = x_null.mean(axis=0), np.cov(x_null, rowvar=False)
        design = fit_design(m, scales, channel, patch.pixel_rad, columns)
        k, se = gls_estimate(x_map - offset, design, cov)
        w = np.linalg.solve(cov, design) * se**2
        per_patch[stat] = k
        null_error[stat] = float(np.sqrt(w @ (cov / x_null.shape[0]) @ w))
    n = per_patch["k3"].size
    g = flux_to_temperature_factor(channel.frequency_ghz)

    def powerlaw(k3, k4):
        alpha, amp = powerlaw_from_cumulants(k3, k4, flux_limit_jy, g, patch.pixel_area_sr)
        ok = (k3 > 0) & (k4 > 0) & (alpha < 4)
        return np.where(ok, alpha, np.nan), np.where(ok, amp, np.nan)

    k3, k4 = per_patch["k3"], per_patch["k4"]
    alpha, amp = powerlaw(k3.mean(), k4.mean())
    # delete-one jackknife: the means without patch i
    k3_i, k4_i = (k3.sum() - k3) / (n - 1), (k4.sum() - k4) / (n - 1)
    alpha_i, amp_i = powerlaw(k3_i, k4_i)

    def jackknife(values):
        values = np.asarray(values, dtype=float)
        if np.isnan(values).any():
            return np.nan
        return float(np.sqrt((n - 1) / n * np.sum((values - values.mean()) ** 2)))

    rows = []
    for quantity, estimate, jk, null_err in (
        ("k3", k3.mean(), jackknife(k3_i), null_error["k3"]),
        ("k4", k4.mean(), jackknife(k4_i), null_error["k4"]),
        ("alpha", float(alpha), jackknife(alpha_i), np.nan),
        ("a", float(amp), jackknife(amp_i), np.nan),
    ):
        total = jk if np.isnan(null_err) else float(np.hypot(jk, null_err))
        rows.append(
            dict(
                quantity=quantity,
                estimate=float(estimate),
                error=total,
                n_patches=n,
                jackknife_error=jk,
                null_mean_error=null_err,
                flux_limit_jy=flux_limit_jy,
            )
        )
    return pd.DataFrame(rows)


def null_observed_cl(cl: np.ndarray, fwhm_arcmin: float, window: np.ndarray, nside: int) -> np.ndarray:
    """C_l b_l^2 w_l^2 of the null's CMB, l up to min(3 nside - 1, the C_l's and the window's).

    Parameters
    ----------
    cl : numpy.ndarray
        The CMB C_l for l = 0, 1, ... ((Delta T / T)^2 sr).
    fwhm_arcmin : float
        The channel's beam FWHM (arcmin).
    window : numpy.ndarray
        The pixel window w_l (:func:`psng.sphere.healpix.pixel_window`).
    nside : int
        The map's nside.

    Returns
    -------
    numpy.ndarray
        C_l b_l^2 w_l^2, l = 0 ... lmax ((Delta T / T)^2 sr).
    """
    from psng.sphere.healpix import beam_window

    lmax = min(3 * nside - 1, cl.size - 1, window.size - 1)
    return cl[: lmax + 1] * (beam_window(fwhm_arcmin, lmax) * window[: lmax + 1]) ** 2


def read_null(files, entry: MapEntry, columns=None) -> pd.DataFrame:
    """The null rows of a map from its job files, each checked to hold its chunk's realisations.

    A file that does not hold the realisations of a chunk (or holds a realisation twice) is
    refused: the error names the file.

    Parameters
    ----------
    files : iterable of str or pathlib.Path
        The map's null job files (Parquet, :data:`MAP_SCHEMA`).
    entry : MapEntry
        The map (its name and :attr:`MapEntry.null_chunks`).
    columns : sequence of str, optional
        The columns read (with ``realisation`` and ``map``; default all).

    Returns
    -------
    pandas.DataFrame
        The rows of every file, in the order of ``files``.

    Raises
    ------
    ValueError
        If a file is unreadable, is not a null chunk of the map, repeats a realisation, or a
        realisation is missing.
    """
    import pyarrow.parquet as pq

    frames, seen = [], {}
    chunks = entry.null_chunks
    for path in files:
        path = str(path)
        try:
            table = pq.read_table(path, columns=columns if columns is None else sorted(set(columns) | {"realisation", "map"}))
        except (pa.ArrowException, OSError) as err:
            raise ValueError(f"{path}: not a readable Parquet file ({err}): delete it and rerun") from None
        held = sorted(set(table.column("realisation").to_pylist()))
        names = set(table.column("map").to_pylist())
        if names != {entry.name} or not any(held == list(c) for c in chunks):
            raise ValueError(
                f"{path}: holds realisations {held} of map(s) {sorted(names)}, not a null chunk of map {entry.name!r} "
                f"({[list(c) for c in chunks]}): delete it and rerun"
            )
        for r in held:
            if r in seen:
                raise ValueError(f"{path}: realisation {r} is also in {seen[r]}: delete the file that does not belong and rerun")
            seen[r] = path
        frames.append(table.to_pandas())
    missing = sorted(set(range(entry.null_realisations)) - set(seen))
    if missing:
        raise ValueError(f"map {entry.name!r}: null realisations {missing} missing from the files read")
    return pd.concat(frames, ignore_index=True)


def tile_map(entry: MapEntry, sky: np.ndarray, mask: np.ndarray | None, patch: FlatPatch) -> tuple[pd.DataFrame, np.ndarray]:
    """The tiling of the map's kept sky and the pixels analysed.

    Parameters
    ----------
    entry : MapEntry
        The map (``b_min_deg``, ``max_masked_fraction``).
    sky : numpy.ndarray
        The map (RING; NaN where unobserved).
    mask : numpy.ndarray or None
        The user's mask (RING), or None.
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    tiling : pandas.DataFrame
        Columns ``tile``, ``lon_deg``, ``lat_deg`` (Galactic; deg), ``kept_fraction`` and
        ``used``.
    keep : numpy.ndarray
        Bool (RING): the pixels analysed (|b| >= b_min, the mask, the map's observed pixels).
    """
    from psng.sphere.healpix import keep_mask, tiling_of

    nside = nside_of(sky)
    keep = keep_mask(nside, entry.b_min_deg, mask, np.isfinite(sky))
    tiling, _ = tiling_of(nside, entry.b_min_deg, patch, keep, entry.max_masked_fraction)
    frame = pd.DataFrame(
        dict(
            tile=np.arange(tiling.n_tiles),
            lon_deg=tiling.lon_deg,
            lat_deg=tiling.lat_deg,
            kept_fraction=tiling.kept_fraction,
            used=tiling.used,
        )
    )
    return frame, keep


def _patch_rows(entry, sky, patch, scales, daubechies, tiling, keep, sim_set, realisation=None, pixels=None):
    from psng.sphere.healpix import project, tile_pixels

    used = tiling[tiling.used]
    nside = nside_of(keep)
    if pixels is None:
        pixels = tile_pixels(used.lon_deg, used.lat_deg, patch, nside)
    products = map_products(scales, daubechies, patch.npix)
    stats = patch_statistics(project(sky, pixels, keep), products, patch, entry.border_pixels)
    return rows_table(
        products,
        stats,
        entry=entry,
        sim_set=sim_set,
        tiles=used.tile.to_numpy(),
        lon_deg=used.lon_deg.to_numpy(),
        lat_deg=used.lat_deg.to_numpy(),
        kept_fraction=used.kept_fraction.to_numpy(),
        realisation=None if realisation is None else np.full(len(used), realisation),
        n_tiles=len(tiling),
    )


def map_rows(
    entry: MapEntry, sky: np.ndarray, patch: FlatPatch, scales: dict, daubechies, tiling: pd.DataFrame, keep: np.ndarray
) -> pa.Table:
    """The rows of the map's used tiles.

    Parameters
    ----------
    entry : MapEntry
        The map.
    sky : numpy.ndarray
        The map (Delta T / T, RING).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    scales : dict
        The channel's optimal scales (:func:`read_scales`).
    daubechies : sequence of str
        The Daubechies wavelets of the tests.
    tiling : pandas.DataFrame
        The tiling (:func:`tile_map`).
    keep : numpy.ndarray
        Bool (RING): the pixels analysed (:func:`tile_map`).

    Returns
    -------
    pyarrow.Table
        The rows (:data:`MAP_SCHEMA`, ``sim_set`` :data:`MAP_SET`).
    """
    return _patch_rows(entry, sky, patch, scales, daubechies, tiling, keep, MAP_SET)


def simulate_null(
    entry: MapEntry,
    channel: Channel,
    patch: FlatPatch,
    scales: dict,
    daubechies,
    tiling: pd.DataFrame,
    keep: np.ndarray,
    cl_observed: np.ndarray,
    rms: np.ndarray,
    seed: int,
    realisations,
    log=None,
) -> pa.Table:
    """The null rows of ``realisations``: each a Gaussian full sky through the map's tiling, mask and projection.

    Each sky is :func:`psng.sphere.healpix.null_sky`, streams keyed by (seed, map_null,
    channel, cmb | noise, map name, realisation).

    Parameters
    ----------
    entry : MapEntry
        The map.
    channel : psng.sky.instrument.Channel
        Its channel (its name, in the streams' key).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    scales : dict
        The channel's optimal scales (:func:`read_scales`).
    daubechies : sequence of str
        The Daubechies wavelets of the tests.
    tiling : pandas.DataFrame
        The map's tiling (:func:`tile_map`).
    keep : numpy.ndarray
        Bool (RING): the pixels analysed; its size gives the nside.
    cl_observed : numpy.ndarray
        C_l b_l^2 w_l^2 of the CMB ((Delta T / T)^2 sr), :func:`null_observed_cl`.
    rms : numpy.ndarray
        The noise rms per HEALPix pixel (Delta T / T, RING), :func:`null_rms`.
    seed : int
        The workflow's seed.
    realisations : iterable of int
        The full skies drawn.
    log : callable, optional
        Called with a line per realisation (default None: silent).

    Returns
    -------
    pyarrow.Table
        The rows (:data:`MAP_SCHEMA`, ``sim_set`` :data:`NULL_SET`), realisation after
        realisation.
    """
    import time

    from psng.seeds import stream
    from psng.sphere.healpix import null_sky, tile_pixels

    used = tiling[tiling.used]
    nside = nside_of(keep)
    pixels = tile_pixels(used.lon_deg, used.lat_deg, patch, nside)
    tables = []
    for r in realisations:
        t0 = time.perf_counter()
        key = dict(seed=seed, purpose=NULL_SET, channel=channel.name, zone=entry.name, patch=int(r))
        sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), cl_observed, nside, rms)
        tables.append(_patch_rows(entry, sky, patch, scales, daubechies, tiling, keep, NULL_SET, int(r), pixels))
        if log is not None:
            log(f"realisation {r}: {len(used)} patches in {time.perf_counter() - t0:.1f} s (l_max {cl_observed.size - 1})")
    return pa.concat_tables(tables)


def read_scales(path) -> dict:
    """The optimal scales of a channel (the file of rule optimal_scales).

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file (:func:`psng.config.models.scales_record`).

    Returns
    -------
    dict
        The record: ``"mhwN"`` -> ``scale_arcmin``, ``fit_scales_arcmin`` (arcmin) ..., and the
        channel's beam and noise.
    """
    import json

    with open(path) as f:
        return json.load(f)


def tile_map_files(entry: MapEntry, map_file, mask_file, patch: FlatPatch) -> tuple[pd.DataFrame, np.ndarray]:
    """:func:`tile_map` of the map's files (rule map_tiling), logged.

    Fewer than two patches to use is an error naming ``maps.<name>.max_masked_fraction``.

    Parameters
    ----------
    entry : MapEntry
        The map.
    map_file, mask_file : str or pathlib.Path
        The map, and its mask (None: ``entry.mask`` is not given).
    patch : psng.flatsky.FlatPatch
        The patch geometry.

    Returns
    -------
    tiling : pandas.DataFrame
        The tiles (:func:`tile_map`: tile, lon_deg, lat_deg in degrees, kept_fraction, used).
    keep : numpy.ndarray
        The pixels analysed (bool, RING).

    Raises
    ------
    ConfigError
        If fewer than two tiles are used.
    """
    from psng.sphere.healpix import read_map

    sky = read_map(map_file)
    tiling, keep = tile_map(entry, sky, read_map(mask_file) if entry.mask else None, patch)
    used = int(tiling.used.sum())
    print(f"map {entry.name}: nside {nside_of(sky)}, {keep.mean():.4f} of the sky kept")
    dropped = len(tiling) - used
    print(f"{len(tiling)} tiles at |b| >= {entry.b_min_deg}, {used} used, {dropped} dropped (over {entry.max_masked_fraction} masked)")
    if used < 2:
        raise ConfigError(
            f"config key 'maps.{entry.name}.max_masked_fraction': {entry.max_masked_fraction}: only {used} of {len(tiling)} patches "
            "have so few masked pixels (check the mask, b_min_deg, or raise max_masked_fraction)"
        )
    return tiling, keep


def map_patch_rows(entry: MapEntry, map_file, patch: FlatPatch, scales_file, daubechies, tiling_file, keep_file) -> tuple[pa.Table, int]:
    """:func:`map_rows` of the map's files (rule map_patches), logged with its time.

    Parameters
    ----------
    entry : MapEntry
        The map.
    map_file : str or pathlib.Path
        The map (in ``entry.units``).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    scales_file : str or pathlib.Path
        The channel's optimal scales (:func:`read_scales`).
    daubechies : list of str
        The Daubechies wavelets of the tests.
    tiling_file, keep_file : str or pathlib.Path
        The map's tiling (Parquet) and kept pixels (``.npy``), :func:`tile_map_files`.

    Returns
    -------
    table : pyarrow.Table
        The rows of the map's used tiles (:data:`MAP_SCHEMA`).
    nside : int
        The map's nside.
    """
    import time

    from psng.sphere.healpix import read_map

    scales = read_scales(scales_file)
    sky = read_map(map_file, entry.units)
    nside = nside_of(sky)
    t0 = time.perf_counter()
    table = map_rows(entry, sky, patch, scales, daubechies, pd.read_parquet(tiling_file), np.load(keep_file))
    print(f"{len(set(table.column('tile').to_pylist()))} patches of map {entry.name} (nside {nside}) in {time.perf_counter() - t0:.1f} s")
    return table, nside


def null_rms(
    entry: MapEntry, channel: Channel, nside: int, patch: FlatPatch, rms_file=None, hits_file=None, low_zone_fraction=None
) -> np.ndarray:
    """The noise rms per HEALPix pixel of a map's null (rule map_null), logged.

    The map's rms map where the entry gives one (unobserved pixels 0), else the channel's two
    noise zones (:func:`psng.sphere.healpix.zone_rms_map` of the coarse hit map ``hits_file``).

    Parameters
    ----------
    entry : MapEntry
        The map.
    channel : psng.sky.instrument.Channel
        Its channel (the zones' rms).
    nside : int
        The map's nside.
    patch : psng.flatsky.FlatPatch
        The patch geometry (the pixel the zones' rms is given for).
    rms_file : str or pathlib.Path, optional
        The entry's rms map (in ``entry.units``).
    hits_file : str or pathlib.Path, optional
        The coarse hit map (rule hit_map), where the entry gives no rms map.
    low_zone_fraction : float, optional
        ``noise.scanning.low_zone_fraction``, with ``hits_file``.

    Returns
    -------
    numpy.ndarray
        rms per pixel (Delta T / T, RING).
    """
    from psng.sphere.healpix import read_map, zone_rms_map

    if entry.rms:
        rms = np.nan_to_num(read_map(rms_file, entry.units), nan=0.0)
        print(f"noise: the rms map {entry.rms}")
    else:
        rms = zone_rms_map(np.load(hits_file), low_zone_fraction, channel.noise_rms, nside, patch.pixel_arcmin)
        print(f"noise: the {channel.name} zones, rms per HEALPix pixel {np.unique(rms)}")
    return rms


def map_provenance(params: dict, entry: MapEntry, nside: int, realisations=None) -> dict:
    """What a map's rows file records of its job (``psng.params`` of :func:`psng.io.write_table`).

    Parameters
    ----------
    params : dict
        The job's params.
    entry : MapEntry
        The map (its name).
    nside : int
        The map's nside.
    realisations : iterable of int, optional
        The null job's realisations (default None: the map's own rows).

    Returns
    -------
    dict
        ``params`` with ``map``, ``nside`` and, for a null job, ``realisations`` (list).
    """
    identity = {"map": entry.name, "nside": nside}
    if realisations is not None:
        identity["realisations"] = list(realisations)
    return {**params, **identity}


def map_gaussianity(
    entry: MapEntry, on_map: pd.DataFrame, null: pd.DataFrame, flat_null: pd.DataFrame, flat_fit: pd.DataFrame, significance: float
) -> pd.DataFrame:
    """The section 3 tests on a map's patches, thresholds from its null (rule map_gaussianity).

    :func:`gaussianity`, with the combined statistic trained on the channel's flat sets
    (:func:`train_combined`).

    Parameters
    ----------
    entry : MapEntry
        The map.
    on_map, null : pandas.DataFrame
        The :data:`GAUSSIANITY_COLUMNS` of the map's rows and of its null's (:func:`read_null`).
    flat_null, flat_fit : pandas.DataFrame
        Those of the channel's flat gaussian set and of its fit set (the case nearest the map's
        flux limit), :data:`TOTAL_ROWS`.
    significance : float
        The tests' significance, in (0, 1).

    Returns
    -------
    pandas.DataFrame
        The rows of :func:`gaussianity`, the map's name first.
    """
    fisher, trained_at = train_combined(flat_null, flat_fit, entry.flux_limit_jy)
    table = gaussianity(on_map, null, significance, (fisher, trained_at))
    table.insert(0, "map", entry.name)
    return table


def map_cumulants(
    entry: MapEntry, on_map: pd.DataFrame, null: pd.DataFrame, scales: dict, channel: Channel, patch: FlatPatch, nside: int
) -> pd.DataFrame:
    """The source cumulants K3, K4 of a map (eqs 24-25) and its counts' alpha, A (eqs 32-34).

    Rule map_cumulants: :func:`fit_cumulants` with the beam the map's patches saw
    (:func:`effective_channel`, logged).

    Parameters
    ----------
    entry : MapEntry
        The map.
    on_map, null : pandas.DataFrame
        The map's rows and its null's (:func:`read_null`).
    scales : dict
        The channel's optimal scales (:func:`read_scales`).
    channel : psng.sky.instrument.Channel
        The map's channel as configured.
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    nside : int
        The map's nside.

    Returns
    -------
    pandas.DataFrame
        The rows of :func:`fit_cumulants`, the map's name first.
    """
    channel = effective_channel(channel, nside)
    print(f"eq. 14 design with the effective beam FWHM {channel.fwhm_arcmin:.3f}' (nside {nside})")
    table = fit_cumulants(on_map, null, scales, channel, patch, entry.flux_limit_jy)
    table.insert(0, "map", entry.name)
    return table


def map_figure(name: str, patches_file, gaussianity_file, patch: FlatPatch, path) -> None:
    """A map's kept patches on a Mollweide view (nside 128), coloured by MHW2 kurtosis.

    Those above the null's threshold (:func:`gaussianity`) are marked; written to ``path``
    (120 dpi).

    Parameters
    ----------
    name : str
        The map's name (``maps.<name>``).
    patches_file : str or pathlib.Path
        Its rows (:func:`map_rows`, Parquet).
    gaussianity_file : str or pathlib.Path
        Its tests (:func:`map_gaussianity`, CSV).
    patch : psng.flatsky.FlatPatch
        The patch geometry.
    path : str or pathlib.Path
        The figure's file.
    """
    import healpy as hp
    import matplotlib.pyplot as plt

    from psng.sphere.healpix import tile_pixels

    rows = pd.read_parquet(patches_file, filters=[("filter", "==", "mhw2"), ("scale_offset_arcmin", "==", 0.0)])
    tests = pd.read_csv(gaussianity_file)
    cut = float(tests[(tests["filter"] == "mhw2") & (tests.statistic == "kurtosis")].threshold.iloc[0])
    nside = 128
    view = np.full(hp.nside2npix(nside), hp.UNSEEN)
    pixels = tile_pixels(rows.lon_deg, rows.lat_deg, patch, nside)
    for pix, value in zip(pixels, rows["kurtosis"], strict=True):
        view[np.unique(pix)] = value
    hp.mollview(view, title=f"map {name}: MHW2 kurtosis per patch (null 95 % threshold {cut:.3f})", unit="kurtosis", cmap="viridis")
    above = rows[rows["kurtosis"] > cut]
    hp.projscatter(above.lon_deg.to_numpy(), above.lat_deg.to_numpy(), lonlat=True, marker="x", color="red", s=30, label="above threshold")
    hp.graticule()
    plt.legend(loc="lower right")
    plt.savefig(path, dpi=120, bbox_inches="tight")
    print(f"{len(rows)} patches, {len(above)} above the MHW2 kurtosis threshold {cut:.4g}")
