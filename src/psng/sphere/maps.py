"""Beyond the paper: the section 3 tests and the section 4 fit on a user's HEALPix map, on the sphere.

A map entry of the configuration (``maps.<name>``, :class:`MapEntry`) is analysed where it is,
on the sphere, by the filters, regions and fit of the full-sky Monte Carlo
(:mod:`psng.sphere.filters`, :mod:`psng.sphere.regions`, :mod:`psng.sphere.tables`):

- **The kept sky and its regions** (:func:`map_regions`): the pixels at |b| >= ``b_min_deg``
  that the user's mask keeps (> 1/2) and the map observed; its regions are the superpixels of
  ``region_nside`` (4: 214.9 deg^2, about the paper's patch) that lie *wholly* in the kept sky
  (a superpixel with one masked pixel is not a region; its kept pixels still count in the
  whole-sky statistics).
- **The filtering** (:class:`MapAnalysis`): the monopole and dipole fitted over the kept
  pixels are removed, and the masked pixels (the |b| cut, the mask, the unobserved ones) are
  filled with the mean of the kept pixels, so that the mask adds no step of the map's mean or
  dipole to the filtered maps; the filled map is analysed (a_lm to lmax = 3 nside - 1
  with ``iterations`` Jacobi steps, :func:`psng.sphere.filters.analysis`), multiplied by each
  filter's f_l (MHW1-3 at the map's own optimal scales R_opt on the sphere and at R_opt + the
  fit's offsets), and synthesised on the rings that hold kept pixels.  The statistics (k2, k3,
  k4, skewness, kurtosis) are taken on kept pixels only: per region and over the whole kept
  sky (:func:`psng.sphere.regions.region_statistics`).
- **The null** (:func:`simulate_null`): Gaussian full skies processed exactly as the map: the
  CMB a_lm of C_l b_l^2 w_l^2 (b_l w_l = W_l, the map's window; b_l alone for a map declared
  sampled at pixel centres) synthesised at the pixel centres, white noise per pixel of the
  map's rms map (or of the channel's two noise zones), the same mask and fill, the same
  analysis and filters.  Each null sky also gives a *training* sky: itself plus Poisson sources
  of the channel's counts model below the map's flux limit, at exact positions, their a_lm
  times W_l synthesised at the pixel centres (:func:`source_sky`, the Monte Carlo's way), so
  that the combined statistic is trained on skies made and processed as the null.
- **The tests** (:func:`gaussianity`): per filter and statistic (skewness, kurtosis of MHW1-3 at
  R_opt) the map's regions above the null's 1 - significance quantile, and the binomial
  probability of that many or more; the combined row is Table 1's linear discriminant
  (:class:`psng.analysis.power.FisherDiscriminant`), trained, as Table 1 trains it, on half the
  null's regions against the training skies' regions, its threshold from the other half.
- **The fit** (:class:`CumulantFit`): K3, K4 of the sources from the whole kept sky, the GLS of
  section 4.1 (eqs 24-25) over the filter columns: the map's filtered K_m less the null's mean
  (the ``gaussian_total`` estimator), against the design d = A_p^(m-1) int K^m dOmega of each
  column's kernel with the map's own window (:func:`psng.sphere.tables.design_matrix`; A_p the
  paper's (3')^2, so the numbers are the paper's pixel K_ps), the covariance of the columns
  from the null's regions scaled to the kept sky; alpha and A from eqs 32-34.

The flat path that this replaces (gnomonic tiles of the map, a projection onto 3' pixels and an
effective beam gamma_eff for the design) is gone: the design of a projected tile has no exact
kernel (the projection is a resampling, not a filter), and the approximation was 30-66 % off in
K3, K4.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa

from psng.analysis.cumulant_fit import gls_fit
from psng.analysis.power import CombinedTest, exceedance_p_value, optimal_mhw, run_tests, wide_statistics
from psng.config.plan import chunks
from psng.filters.statistics import STATISTICS
from psng.labels import CASE_GAUSSIAN, MHW_FILTERS, TEST_STATISTICS, ConfigError, case_label
from psng.sphere.filters import analysis, healpix_geometry, map_window, synthesis
from psng.sphere.healpix import lmax_of
from psng.sphere.montecarlo import SPHERE_SCHEMA, filter_columns
from psng.sphere.regions import WHOLE_SKY, WHOLE_SKY_ZONE, Regions, region_statistics
from psng.sphere.sources import point_source_alm, source_map, uniform_directions
from psng.theory import powerlaw_from_cumulants
from psng.units import arcmin_to_rad, flux_to_temperature_factor

__all__ = [
    "MAP_SET",
    "NULL_SET",
    "CASE_MAP",
    "SAMPLINGS",
    "MAP_SCHEMA",
    "MapEntry",
    "map_regions",
    "MapAnalysis",
    "statistics_rows",
    "observed_cl",
    "source_sky",
    "simulate_null",
    "read_null",
    "gaussianity",
    "CumulantFit",
    "synthetic_map",
    "read_scales",
    "null_rms",
    "map_provenance",
    "mask_job",
    "analysis_of",
    "scales_job",
    "map_job",
    "null_job",
    "gaussianity_job",
    "cumulants_job",
    "map_figure",
]

#: ``sim_set`` of a map's own rows and of its null's rows.
MAP_SET, NULL_SET = "map", "map_null"
#: The ``case`` of a map's own rows (the null's: ``gaussian``, and its training skies' the
#: flux limit's label, :func:`psng.labels.case_label`).
CASE_MAP = "map"
#: How a map's pixels saw the sky: the mean over the pixel (a Planck map: window b_l w_l) or
#: the beam-convolved sky at the pixel centre (window b_l), as :data:`psng.sphere.sources.MAP_KINDS`.
SAMPLINGS = ("pixel_averaged", "pixel_centres")
#: The rows of a map and of its null: those of the full-sky Monte Carlo
#: (:data:`psng.sphere.montecarlo.SPHERE_SCHEMA`: per filter column, region and the whole kept
#: sky, ``region`` -1; ``sky`` the null's realisation, -1 for the map) plus the map's name.
MAP_SCHEMA = pa.schema(list(SPHERE_SCHEMA) + [pa.field("map", pa.string(), nullable=False)])


@dataclass(frozen=True, eq=False, repr=False)
class MapEntry:
    """One ``maps.<name>`` entry, or the keys of it that one job reads (keys as in config/README.md).

    A job's entry holds only the keys its rule passes (:meth:`from_config` of a slice; a rule
    reruns when one of them changes): reading another raises AttributeError naming it.

    Parameters
    ----------
    name : str
        The entry's name.
    path : str
        The HEALPix FITS map.
    units : str
        ``"K_CMB"`` or ``"dT_T"``, the map's and its rms map's (:data:`psng.sphere.fitsio.UNITS`).
    channel : str
        The channel of ``channels`` the map is analysed as (beam, frequency, counts model).
    flux_limit_jy : float
        The flux limit above which sources are taken as removed from the map (Jy).
    mask : str or None
        A HEALPix mask at the map's nside (kept where > 1/2), or None.
    rms : str or None
        A HEALPix map of the noise rms per pixel (in ``units``), or None: the channel's zones.
    b_min_deg : float
        The Galactic cut: pixels at |b| < b_min_deg are not kept (deg).
    region_nside : int
        The regions are the superpixels of this nside wholly in the kept sky.
    sampling : str
        :data:`SAMPLINGS`: ``pixel_averaged`` (window b_l w_l) or ``pixel_centres`` (b_l).
    iterations : int
        Jacobi iterations of the analysis of the map and of its null (healpy's ``iter``).
    fit_offsets_arcmin : list of float
        The fit's scales R_opt + offset (arcmin), 0 among them (the tests' scale).
    null_realisations : int
        The Gaussian full skies of the map's null (each with its training sky).
    realisations_per_job : int
        The full skies per ``map_null`` job.
    """

    name: str
    path: str
    units: str
    channel: str
    flux_limit_jy: float
    mask: str | None
    rms: str | None
    b_min_deg: float
    region_nside: int
    sampling: str
    iterations: int
    fit_offsets_arcmin: list
    null_realisations: int
    realisations_per_job: int

    @classmethod
    def from_config(cls, name: str, block: dict) -> MapEntry:
        """The entry of a ``maps.<name>`` block, or of the slice of it that a job reads.

        Parameters
        ----------
        name : str
            The entry's name.
        block : dict
            ``maps.<name>`` as validated (the schema's defaults filled in), or a slice of it
            (other keys ignored).

        Returns
        -------
        MapEntry
            The entry, with the fields that ``block`` holds.
        """
        entry = object.__new__(cls)
        object.__setattr__(entry, "name", name)
        for key in cls.__dataclass_fields__:
            if key in block:
                object.__setattr__(entry, key, block[key])
        return entry

    def __getattr__(self, key: str):
        # called only where the entry lacks a field that ``key`` is or a property reads (or a
        # protocol's dunder name: copy and pickle ask for those on an empty instance)
        if key.startswith("__"):
            raise AttributeError(key)
        raise AttributeError(f"map {vars(self)['name']!r}: no {key!r} from this job's keys of the entry ({', '.join(vars(self))})")

    def __repr__(self) -> str:
        return f"MapEntry({', '.join(f'{k}={v!r}' for k, v in vars(self).items())})"

    @property
    def null_chunks(self) -> list[range]:
        """The realisations of each null job: :func:`psng.config.plan.chunks` of the null's realisations.

        Consecutive ranges of ``realisations_per_job``, as a set's patches are cut into jobs.
        """
        return chunks(self.null_realisations, self.realisations_per_job)

    @property
    def pixel_averaged(self) -> bool:
        """Whether the map's window has the pixel window (``sampling`` pixel_averaged)."""
        return self.sampling == SAMPLINGS[0]


# --- the kept sky, its regions and the filtering ----------------------------------------


def map_regions(nside: int, b_min_deg: float, region_nside: int, keep: np.ndarray | None = None) -> Regions:
    """The regions of a map: the kept sky |b| >= b_min AND ``keep``, its superpixels wholly kept.

    :meth:`psng.sphere.regions.Regions.build` of the |b| cut, then restricted to ``keep``: a
    superpixel of ``region_nside`` is a region only if every one of its pixels is kept; the
    kept pixels of the others (and those that straddle the |b| cut) stay in the whole-sky
    statistics.  The order of the kept pixels is the Regions' (region by region, then the rest).

    Parameters
    ----------
    nside : int
        The map's resolution (a power of 2).
    b_min_deg : float
        Galactic cut (deg): pixels at |b| < b_min (pixel centre) are not kept.
    region_nside : int
        The regions' resolution (a power of 2, <= nside).
    keep : numpy.ndarray, optional
        Bool per RING pixel: the user's mask and the map's observed pixels (default all).

    Returns
    -------
    psng.sphere.regions.Regions
        The kept sky (:attr:`~psng.sphere.regions.Regions.order`) and its whole regions.

    Raises
    ------
    ValueError
        If ``keep`` is not one bool per pixel of ``nside``.
    """
    base = Regions.build(nside, b_min_deg, region_nside)
    if keep is None:
        return base
    keep = np.asarray(keep, dtype=bool)
    if keep.shape != (12 * nside * nside,):
        raise ValueError(f"keep has {keep.shape} pixels, the map {12 * nside * nside}")
    side2 = base.region_pixels
    blocks = base.order[: base.n_regions * side2].reshape(base.n_regions, side2)
    whole = keep[blocks].all(axis=1)
    rest = np.concatenate([blocks[~whole].ravel(), base.order[base.n_regions * side2 :]])
    order = np.concatenate([blocks[whole].ravel(), rest[keep[rest]]])
    zones = tuple(z for z, w in zip(base.zones, whole, strict=True) if w)
    return Regions(base.nside, base.region_nside, base.b_min_deg, order, base.superpixels[whole], zones)


#: Pixels per chunk of unit vectors in :meth:`MapAnalysis.monopole_dipole` (4M: 96 MiB of vectors).
_VECTOR_CHUNK = 1 << 22


class MapAnalysis:
    """How a map and its null are filtered and where their statistics are taken (module docstring).

    Parameters
    ----------
    regions : psng.sphere.regions.Regions
        The kept sky and its regions (:func:`map_regions`).
    columns : list of psng.sphere.montecarlo.FilterColumn
        The filters (:func:`psng.sphere.montecarlo.filter_columns`: MHW1-3 at R_opt + offsets,
        with the map's window), one lmax (3 nside - 1).
    iterations : int
        Jacobi iterations of the analysis.
    nthreads : int, optional
        Threads of ducc0 (default 1).

    Examples
    --------
    >>> import numpy as np
    >>> from psng.sphere.filters import map_window
    >>> from psng.sphere.montecarlo import filter_columns
    >>> regions = map_regions(64, 30.0, 4)
    >>> columns = filter_columns({"mhw1": 60.0, "mhw2": 80.0, "mhw3": 100.0}, [0.0], map_window(90.0, 191))
    >>> stats = MapAnalysis(regions, columns, iterations=0).statistics(np.random.default_rng(1).standard_normal(12 * 64**2))
    >>> stats.shape  # columns, regions + the whole kept sky, k2 k3 k4 skewness kurtosis
    (3, 81, 5)
    """

    def __init__(self, regions: Regions, columns: list, iterations: int, nthreads: int = 1):
        lmax = {c.kernel.lmax for c in columns}
        if len(lmax) != 1:
            raise ValueError(f"the filter columns must share one lmax, got {sorted(lmax)}")
        self.regions, self.columns, self.iterations, self.nthreads = regions, list(columns), int(iterations), int(nthreads)
        self.lmax = lmax.pop()
        nside = regions.nside
        self.keep = np.zeros(12 * nside * nside, dtype=bool)
        self.keep[regions.order] = True
        # the rings that hold kept pixels (at b_min = 30 deg: the polar caps, 5/8 of the rings)
        geometry = healpix_geometry(nside)
        ring_of = np.searchsorted(geometry["ringstart"], regions.order, side="right") - 1
        rings = np.unique(ring_of)
        nphi = geometry["nphi"][rings]
        start = np.concatenate([[0], np.cumsum(nphi)[:-1]]).astype(np.uint64)
        self._geometry = dict(theta=geometry["theta"][rings], phi0=geometry["phi0"][rings], nphi=nphi, ringstart=start)
        position = np.empty(geometry["theta"].size, dtype=np.int64)
        position[rings] = start.astype(np.int64)
        self._packed = position[ring_of] + (regions.order - geometry["ringstart"][ring_of].astype(np.int64))

    @property
    def nside(self) -> int:
        """The map's resolution."""
        return self.regions.nside

    def _kept_unit_vectors(self):
        """(slice of the kept pixels, their unit vectors, shape (3, n)) in chunks of
        :data:`_VECTOR_CHUNK` pixels, the kept pixels in RING order (as ``sky[self.keep]``)."""
        import healpy as hp

        pixels = np.flatnonzero(self.keep)
        for a in range(0, pixels.size, _VECTOR_CHUNK):
            yield slice(a, a + _VECTOR_CHUNK), np.array(hp.pix2vec(self.nside, pixels[a : a + _VECTOR_CHUNK]))

    def monopole_dipole(self, sky: np.ndarray) -> np.ndarray:
        """The monopole and dipole of the map over the kept pixels, in the map's units.

        (a, d_x, d_y, d_z) of the least-squares fit a + d . n, n the pixel's unit vector
        (Galactic).

        The sums of the normal equations are numpy's (not BLAS'), so the fit is the same to
        the bit whatever the number of threads.

        Parameters
        ----------
        sky : numpy.ndarray
            The map (RING); only its kept pixels are read.

        Returns
        -------
        numpy.ndarray
            Shape (4,): a, d_x, d_y, d_z.
        """
        kept = np.asarray(sky, dtype=np.float64)[self.keep]
        normal, rhs = np.zeros((4, 4)), np.zeros(4)
        for part, n in self._kept_unit_vectors():
            basis = (np.ones(n.shape[1]), n[0], n[1], n[2])
            for i in range(4):
                rhs[i] += np.sum(basis[i] * kept[part])
                for j in range(i, 4):
                    normal[i, j] += np.sum(basis[i] * basis[j])
        normal = np.triu(normal) + np.triu(normal, 1).T
        return np.linalg.solve(normal, rhs)

    def filled(self, sky: np.ndarray) -> np.ndarray:
        """The map less its monopole and dipole, every pixel outside the kept sky set to the kept mean.

        The monopole and dipole are :meth:`monopole_dipole`'s; the kept mean is then 0 to rounding.

        A map that keeps a dipole (the solar dipole is 3.36 mK) would otherwise step by up to
        that much at the mask's edge, against no step in the null: the filtered maps near the
        edge would make the map non-Gaussian whatever its sources. The CMB's own l <= 1 is
        removed from the map and the null alike.

        Parameters
        ----------
        sky : numpy.ndarray
            The map (RING; any value, NaN included, where not kept).

        Returns
        -------
        numpy.ndarray
            A float64 copy, less its monopole and dipole, filled.

        Raises
        ------
        ValueError
            If the map is not of the analysis' nside or a kept pixel is not finite.
        """
        x = np.array(sky, dtype=np.float64)
        if x.shape != self.keep.shape:
            raise ValueError(f"map of {x.shape} pixels, the analysis is for nside {self.nside}")
        kept = x[self.keep]
        if not np.all(np.isfinite(kept)):
            raise ValueError(f"{int(np.sum(~np.isfinite(kept)))} kept pixels are not finite")
        a, dx, dy, dz = self.monopole_dipole(x)
        for part, n in self._kept_unit_vectors():
            kept[part] -= a + dx * n[0] + dy * n[1] + dz * n[2]
        x[self.keep] = kept
        x[~self.keep] = kept.mean()
        return x

    def alm(self, sky: np.ndarray) -> np.ndarray:
        """The a_lm of the filled map (:meth:`filled`, :func:`psng.sphere.filters.analysis`).

        Parameters
        ----------
        sky : numpy.ndarray
            The map (RING).

        Returns
        -------
        numpy.ndarray
            a_lm, healpy's layout to lmax, in the map's units.
        """
        return analysis(self.filled(sky), self.lmax, self.iterations, self.nthreads)

    def filtered(self, alm: np.ndarray, column) -> np.ndarray:
        """The kept pixels of the map of ``alm`` filtered by ``column``'s f_l.

        Parameters
        ----------
        alm : numpy.ndarray
            a_lm to the analysis' lmax (:meth:`alm`).
        column : psng.sphere.montecarlo.FilterColumn
            The filter.

        Returns
        -------
        numpy.ndarray
            The filtered map at the kept pixels, in :attr:`psng.sphere.regions.Regions.order`.
        """
        import ducc0
        import healpy as hp

        values = ducc0.sht.synthesis(
            alm=hp.almxfl(alm, column.kernel.filter_l)[None, :], lmax=self.lmax, spin=0, nthreads=self.nthreads, **self._geometry
        )[0]
        return values[self._packed]

    def statistics(self, sky: np.ndarray) -> np.ndarray:
        """k2, k3, k4, skewness, kurtosis of the filtered map per column, region and whole kept sky.

        Parameters
        ----------
        sky : numpy.ndarray
            The map (RING, Delta T / T; any value where not kept).

        Returns
        -------
        numpy.ndarray
            Shape (columns, regions + 1, 5): :func:`psng.sphere.regions.region_statistics` of
            each filtered map, the last row of each the whole kept sky ((Delta T / T)^2, ^3, ^4;
            skewness and kurtosis dimensionless).
        """
        alm = self.alm(sky)
        return np.stack([region_statistics(self.filtered(alm, c), self.regions) for c in self.columns])


def statistics_rows(
    stats: np.ndarray,
    analysis: MapAnalysis,
    *,
    map_name: str,
    channel: str,
    sim_set: str,
    case: str,
    sky: int,
    flux_limit_jy: float | None = None,
    n_sources: int | None = None,
) -> pa.Table:
    """The rows of :meth:`MapAnalysis.statistics` in :data:`MAP_SCHEMA`.

    Parameters
    ----------
    stats : numpy.ndarray
        Shape (columns, regions + 1, 5).
    analysis : MapAnalysis
        Its columns and regions.
    map_name, channel : str
        The entry's name and channel.
    sim_set : str
        :data:`MAP_SET` or :data:`NULL_SET`.
    case : str
        :data:`CASE_MAP`, ``gaussian`` or a training flux limit's label.
    sky : int
        The null's realisation (-1 for the map).
    flux_limit_jy : float, optional
        The training skies' flux limit (Jy); None otherwise.
    n_sources : int, optional
        The training sky's sources below the flux limit.

    Returns
    -------
    pyarrow.Table
        Column-major rows: per column, each region then the whole kept sky (``region`` -1,
        ``zone`` all, ``patch`` the row's index within the column).
    """
    regions = analysis.regions
    n_cols, n_rows = stats.shape[:2]
    n = n_cols * n_rows

    def per_column(values, kind):
        return pa.array(np.repeat(np.asarray(values), n_rows).tolist(), type=kind)

    def per_row(values, kind):
        return pa.array(np.tile(np.asarray(values, dtype=object), n_cols).tolist(), type=kind)

    def const(value, kind):
        return pa.array([value] * n, type=kind)

    flat = stats.reshape(n, len(STATISTICS))
    columns = {
        "sim_set": const(sim_set, pa.string()),
        "channel": const(channel, pa.string()),
        "case": const(case, pa.string()),
        "flux_limit_jy": const(flux_limit_jy, pa.float64()),
        "zone": per_row(list(regions.zones) + [WHOLE_SKY_ZONE], pa.string()),
        "patch": per_row(np.arange(n_rows), pa.int32()),
        "half_sky": const(int(sky), pa.int32()),
        "component": const("total", pa.string()),
        "filter": per_column([c.filter for c in analysis.columns], pa.string()),
        "scale_arcmin": per_column([c.scale_arcmin for c in analysis.columns], pa.float64()),
        "scale_offset_arcmin": per_column([c.offset_arcmin for c in analysis.columns], pa.float64()),
        "dwt_level": const(None, pa.int32()),
        "dwt_band": const(None, pa.string()),
        "n_sources": const(n_sources, pa.int32()),
    }
    for k, name in enumerate(STATISTICS):
        columns[name] = pa.array(flat[:, k], type=pa.float64())
    columns |= {
        "region": per_row([int(r) for r in regions.superpixels] + [WHOLE_SKY], pa.int32()),
        "sky": const(int(sky), pa.int32()),
        "nside": const(regions.nside, pa.int32()),
        "n_pixels": per_row([regions.region_pixels] * regions.n_regions + [regions.n_kept], pa.int64()),
        "map": const(map_name, pa.string()),
    }
    return pa.table(columns, schema=MAP_SCHEMA)


# --- the null and its training skies ----------------------------------------------------


def observed_cl(cl: np.ndarray, window_l: np.ndarray) -> np.ndarray:
    """C_l W_l^2 of the CMB as the map saw it, l = 0 ... the window's lmax ((Delta T / T)^2 sr).

    Parameters
    ----------
    cl : numpy.ndarray
        CMB C_l, l = 0 ... at least the window's lmax ((Delta T / T)^2 sr).
    window_l : numpy.ndarray
        W_l = b_l w_l (or b_l), :func:`psng.sphere.filters.map_window`.

    Returns
    -------
    numpy.ndarray
        C_l W_l^2.

    Raises
    ------
    ValueError
        If the C_l stop before the window's lmax.
    """
    lmax = window_l.size - 1
    if cl.size < lmax + 1:
        raise ValueError(f"C_l tabulated to l = {cl.size - 1}, the map's lmax is {lmax}")
    return np.asarray(cl[: lmax + 1], dtype=float) * np.asarray(window_l, dtype=float) ** 2


def source_sky(
    rng: np.random.Generator,
    counts,
    flux_limit_jy: float,
    frequency_ghz: float,
    nside: int,
    *,
    window_l: np.ndarray | None = None,
    fwhm_arcmin: float | None = None,
    kind: str = "window",
    sub_level: int = 2,
    nthreads: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """A full-sky map of Poisson sources of ``counts`` below the flux limit, their fluxes and colatitudes.

    The fluxes are drawn over the whole sphere (:meth:`psng.sky.counts.SourceCounts.sample`), then
    a uniform direction for each (:func:`psng.sphere.sources.uniform_directions`), both from
    ``rng``; those at or above ``flux_limit_jy`` are dropped.  A source of flux S is g S delta on
    the sky (eq. 28), at its exact position.

    Parameters
    ----------
    rng : numpy.random.Generator
        The sources' stream.
    counts : psng.sky.counts.SourceCounts
        dn/dS (Jy^-1 sr^-1), between its S_min and S_max.
    flux_limit_jy : float
        S_lim (Jy).
    frequency_ghz : float
        The channel's frequency (g of eq. 28).
    nside : int
        The map's resolution.
    window_l : numpy.ndarray, optional
        ``kind="window"``: W_l of the map; the map is the synthesis at pixel centres of the
        sources' a_lm times W_l, l <= its lmax (the null's way: C_l W_l^2 is its CMB's).
    fwhm_arcmin : float, optional
        ``kind`` ``pixel_averaged`` or ``pixel_centres``: the Gaussian beam, and the map made by
        :func:`psng.sphere.sources.source_map` (pixel means of the beam-convolved sky, Richardson
        of ``sub_level``; or its values at the pixel centres).
    kind : str, optional
        ``window`` (default), ``pixel_averaged`` or ``pixel_centres``.
    sub_level : int, optional
        The sub-pixel level of ``pixel_averaged`` (default 2).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    sky : numpy.ndarray
        The map (Delta T / T), RING.
    flux : numpy.ndarray
        The fluxes of the sources in it (Jy).
    colatitude : numpy.ndarray
        Their colatitudes (rad; Galactic: |cos| = sin |b|).

    Raises
    ------
    ValueError
        If ``kind`` is unknown or lacks its window or beam.
    """
    flux = counts.sample(rng, 4.0 * np.pi)
    theta, phi = uniform_directions(rng, flux.size)
    below = flux < flux_limit_jy
    flux, theta, phi = flux[below], theta[below], phi[below]
    amplitude = float(flux_to_temperature_factor(frequency_ghz)) * flux
    if kind == "window":
        if window_l is None:
            raise ValueError("kind 'window' needs the map's window_l")
        import healpy as hp

        lmax = window_l.size - 1
        alm = hp.almxfl(point_source_alm(theta, phi, amplitude, lmax, nthreads), window_l)
        return synthesis(alm, nside, lmax, nthreads), flux, theta
    if kind not in SAMPLINGS or fwhm_arcmin is None:
        raise ValueError(f"kind {kind!r}: 'window' (with window_l) or one of {SAMPLINGS} (with fwhm_arcmin)")
    return source_map(theta, phi, amplitude, nside, fwhm_arcmin, kind, sub_level=sub_level, nthreads=nthreads), flux, theta


def simulate_null(
    entry: MapEntry,
    analysis: MapAnalysis,
    cl_observed: np.ndarray,
    rms: np.ndarray,
    seed: int,
    realisations,
    *,
    counts=None,
    frequency_ghz: float | None = None,
    log=None,
) -> pa.Table:
    """The null rows of ``realisations`` (module docstring): Gaussian full skies, and their training skies.

    Realisation r draws from ``stream(seed, map_null, channel, cmb | noise | sources, map name,
    r)`` (:func:`psng.seeds.stream`): the CMB a_lm of ``cl_observed`` at the pixel centres plus
    white noise of ``rms`` (:func:`psng.sphere.healpix.null_sky`), case ``gaussian``; with
    ``counts``, that sky plus the sources of :func:`source_sky` (``kind="window"``) below the
    entry's flux limit, case :func:`psng.labels.case_label` of it.  Both are processed by
    ``analysis``, as the map.

    Parameters
    ----------
    entry : MapEntry
        The map (name, channel, flux limit).
    analysis : MapAnalysis
        The map's processing.
    cl_observed : numpy.ndarray
        C_l W_l^2 to the analysis' lmax (:func:`observed_cl`).
    rms : numpy.ndarray
        Noise rms per pixel (Delta T / T, RING), :func:`null_rms`.
    seed : int
        The workflow's seed.
    realisations : iterable of int
        The skies drawn.
    counts : psng.sky.counts.SourceCounts, optional
        The channel's counts model (None: no training skies).
    frequency_ghz : float, optional
        The channel's frequency, with ``counts``.
    log : callable, optional
        Called with a line per realisation.

    Returns
    -------
    pyarrow.Table
        The rows (:data:`MAP_SCHEMA`, ``sim_set`` :data:`NULL_SET`), realisation after realisation.
    """
    from psng.seeds import stream
    from psng.sphere.healpix import null_sky

    tables = []
    common = dict(map_name=entry.name, channel=entry.channel, sim_set=NULL_SET)
    for r in realisations:
        t0 = time.perf_counter()
        key = dict(seed=seed, purpose=NULL_SET, channel=entry.channel, zone=entry.name, patch=int(r))
        sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), cl_observed, analysis.nside, rms)
        tables.append(statistics_rows(analysis.statistics(sky), analysis, case=CASE_GAUSSIAN, sky=int(r), **common))
        line = f"realisation {r}: gaussian"
        if counts is not None:
            sources, flux, _ = source_sky(
                stream(component="sources", **key),
                counts,
                entry.flux_limit_jy,
                frequency_ghz,
                analysis.nside,
                window_l=analysis.columns[0].kernel.window_l,
                nthreads=analysis.nthreads,
            )
            sky += sources
            rows = statistics_rows(
                analysis.statistics(sky),
                analysis,
                case=case_label(entry.flux_limit_jy),
                sky=int(r),
                flux_limit_jy=entry.flux_limit_jy,
                n_sources=int(flux.size),
                **common,
            )
            tables.append(rows)
            line += f" and + {flux.size} sources below {entry.flux_limit_jy} Jy"
        if log is not None:
            log(f"{line} in {time.perf_counter() - t0:.1f} s")
    return pa.concat_tables(tables)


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
        The columns read (with ``sky`` and ``map``; default all).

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
    null_chunks = entry.null_chunks
    for path in files:
        path = str(path)
        try:
            table = pq.read_table(path, columns=columns if columns is None else sorted(set(columns) | {"sky", "map"}))
        except (pa.ArrowException, OSError) as err:
            raise ValueError(f"{path}: not a readable Parquet file ({err}): delete it and rerun") from None
        held = sorted(set(table.column("sky").to_pylist()))
        names = set(table.column("map").to_pylist())
        if names != {entry.name} or not any(held == list(c) for c in null_chunks):
            raise ValueError(
                f"{path}: holds realisations {held} of map(s) {sorted(names)}, not a null chunk of map {entry.name!r} "
                f"({[list(c) for c in null_chunks]}): delete it and rerun"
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


# --- the tests ------------------------------------------------------------------------------


def _test_table(rows: pd.DataFrame) -> pd.DataFrame:
    """The regions' sample of MHW1-3 at R_opt: index (sky, region), columns (filter, statistic)."""
    tested = rows[(rows["region"] != WHOLE_SKY) & optimal_mhw(rows)]
    wide = wide_statistics(tested, ["sky", "region"], ["filter"])
    return wide[[(f, s) for f in MHW_FILTERS for s in TEST_STATISTICS]]


def gaussianity(map_rows: pd.DataFrame, null_rows: pd.DataFrame, significance: float, flux_limit_jy: float | None = None) -> pd.DataFrame:
    """The tests on a map's regions: per test, the regions above the null's threshold and their p-value.

    Table 1's engine (:func:`psng.analysis.power.run_tests`) with the map as the sample: per
    filter (MHW1-3 at R_opt) and statistic (skewness, kurtosis), the map's regions above the
    null's 1 - significance quantile over all its regions, the binomial probability of at least
    that many (``p_value``, the regions taken as independent,
    :func:`psng.analysis.power.exceedance_p_value`) and ``detected`` (p_value < significance).
    ``null_count_sd``: the spread over the null's skies of their count above the threshold,
    beside the binomial one (``binomial_sd``).  The combined row (filter ``combined``) is Table
    1's (:class:`psng.analysis.power.CombinedTest`): trained on the null's regions of even
    position in their sky against the regions of the training skies at ``flux_limit_jy``, its
    threshold from the null's regions of odd position.

    Parameters
    ----------
    map_rows : pandas.DataFrame
        The map's rows (:data:`MAP_SCHEMA`).
    null_rows : pandas.DataFrame
        The null's rows (``case`` gaussian and, for the combined row, the training case).
    significance : float
        The tests' size, in (0, 1).
    flux_limit_jy : float, optional
        The training skies' flux limit (Jy); None: no combined row.

    Returns
    -------
    pandas.DataFrame
        One row per test, MHW1-3 then ``combined``: ``filter``, ``statistic``, ``n_regions``,
        ``n_above``, ``expected_above``, ``threshold`` (dimensionless), ``n_null``,
        ``null_count_sd``, ``binomial_sd``, ``p_value``, ``detected``, ``trained_at_jy`` (Jy;
        NaN but for the combined row).

    Raises
    ------
    ValueError
        If the training skies are asked for but the null has none.
    """
    on_map = _test_table(map_rows)
    null = _test_table(null_rows[null_rows["case"] == CASE_GAUSSIAN])
    combined = None
    if flux_limit_jy is not None:
        train = null_rows[null_rows["case"] == case_label(flux_limit_jy)]
        if train.empty:
            raise ValueError(f"no training skies at {flux_limit_jy} Jy in the null rows (case {case_label(flux_limit_jy)})")
        combined = CombinedTest.train(null, _test_table(train), group="sky", trained_at_jy=flux_limit_jy)
    out = []
    for result in run_tests(null, on_map, significance=significance, per_zone=False, zone=None, combined=combined):
        n, above = result.n, result.n_exceed
        counts = result.counts("sky", null=True)
        out.append(
            dict(
                filter=result.test[0],
                statistic=result.test[-1],
                n_regions=n,
                n_above=above,
                expected_above=significance * n,
                threshold=result.thresholds["all"],
                n_null=result.n_null,
                null_count_sd=float(counts.std(ddof=1)) if counts.size > 1 else np.nan,
                binomial_sd=float(np.sqrt(n * significance * (1 - significance))),
                p_value=exceedance_p_value(above, n, significance),
                detected=exceedance_p_value(above, n, significance) < significance,
                trained_at_jy=np.nan if result.trained_at_jy is None else result.trained_at_jy,
            )
        )
    return pd.DataFrame(out)


# --- the fit ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class CumulantFit:
    """K3, K4 of a map's sources from its whole kept sky (eqs 24-25), alpha and A (eqs 32-34).

    Built from the ``gaussian`` rows of the map's null (:meth:`from_null`): per m = 3, 4, the
    fit columns' whole-sky K_m of each null sky (their mean is subtracted from the map's: the
    ``gaussian_total`` estimator, so the sample cumulants' own bias cancels), their covariance
    C (the null's regions', times region pixels / kept pixels: the regions of the filtered maps
    are nearly independent, their correlation length a few R far below a region's 14.7 deg)
    and the design d = A_p^(m-1) int K^m dOmega of each column
    (:func:`psng.sphere.tables.design_matrix`, the kernel with the map's own window).  The
    estimate is K_m = w . (x - mean), w = C^-1 d / (d^T C^-1 d).

    Parameters
    ----------
    key : list of tuple
        The fit columns (filter, scale in arcmin), in order.
    design : dict
        m -> d, shape (columns,) (dimensionless: A_p^(m-1) sr^(1-m)).
    null_whole : dict
        m -> pandas.DataFrame, index ``sky``, one column per fit column: each null sky's
        whole-sky K_m ((Delta T / T)^m).
    column_covariance : dict
        m -> C, (columns, columns): of the whole-sky K_m of a Gaussian sky.
    cross_covariance : numpy.ndarray
        (columns, columns): between the whole-sky K3 and K4 of a Gaussian sky.
    frequency_ghz : float
        The channel's frequency (g of eq. 28).
    pixel_area_sr : float
        A_p (sr), the paper's pixel.
    flux_limit_jy : float
        S_lim of eqs 32-34 (Jy).
    """

    key: list
    design: dict
    null_whole: dict
    column_covariance: dict
    cross_covariance: np.ndarray
    frequency_ghz: float
    pixel_area_sr: float
    flux_limit_jy: float

    @classmethod
    def from_null(
        cls,
        null_rows: pd.DataFrame,
        kernels: dict,
        frequency_ghz: float,
        pixel_arcmin: float,
        flux_limit_jy: float,
        design: dict | None = None,
    ) -> CumulantFit:
        """The fit of a map from the ``gaussian`` rows of its null.

        Parameters
        ----------
        null_rows : pandas.DataFrame
            The null's rows (:data:`MAP_SCHEMA`; the ``gaussian`` case is used).
        kernels : dict
            (filter, scale_arcmin) -> :class:`psng.sphere.filters.SphereKernel` of each column
            (with the map's window).
        frequency_ghz : float
            The channel's frequency (GHz).
        pixel_arcmin : float
            The side of the paper's pixel the K_ps are given for (arcmin; A_p its square).
        flux_limit_jy : float
            S_lim of eqs 32-34 (Jy).
        design : dict, optional
            m -> d in place of the kernels' (e.g. a deliberately wrong design, in the tests).

        Returns
        -------
        CumulantFit
            The fit.

        Raises
        ------
        ValueError
            If the null has too few regions for the covariance of the columns, or fewer than two skies.
        """
        from psng.sphere.tables import design_matrix, kept_over_region, whole_sky_values

        gauss = null_rows[(null_rows["case"] == CASE_GAUSSIAN) & null_rows["filter"].isin(MHW_FILTERS)]
        key = sorted(set(zip(gauss["filter"], gauss["scale_arcmin"], strict=True)))
        if design is None:
            frame = design_matrix(pd.DataFrame(key, columns=["filter", "scale_arcmin"]), kernels, pixel_arcmin)
            design = {m: frame[f"d{m}"].to_numpy() for m in (3, 4)}
        regions = gauss[gauss["region"] != WHOLE_SKY]
        wide = regions.pivot_table(index=["sky", "region"], columns=["filter", "scale_arcmin"], values=["k3", "k4"])
        x = np.hstack([wide["k3"][key].to_numpy(), wide["k4"][key].to_numpy()])
        p = len(key)
        if x.shape[0] <= 2 * p + 1:
            raise ValueError(f"{x.shape[0]} null regions cannot give the {2 * p}-column covariance of K3 and K4 (raise null_realisations)")
        cov = np.cov(x, rowvar=False) / kept_over_region(gauss)
        null_whole = {m: whole_sky_values(gauss, f"k{m}", key) for m in (3, 4)}
        if null_whole[3].shape[0] < 2:
            raise ValueError(f"the null has {null_whole[3].shape[0]} sky: its mean and scatter need two or more")
        return cls(
            key,
            {m: np.asarray(design[m], dtype=float) for m in (3, 4)},
            null_whole,
            {3: cov[:p, :p], 4: cov[p:, p:]},
            cov[:p, p:],
            float(frequency_ghz),
            float(arcmin_to_rad(pixel_arcmin)) ** 2,
            float(flux_limit_jy),
        )

    @property
    def null_skies(self) -> int:
        """The null's skies."""
        return int(self.null_whole[3].shape[0])

    def weights(self, m: int) -> np.ndarray:
        """The GLS weights of K_m: w = C^-1 d / (d^T C^-1 d), so that K_m = w . (x - mean).

        Parameters
        ----------
        m : int
            3 or 4.

        Returns
        -------
        numpy.ndarray
            w, shape (columns,) (K_m per unit filtered K_m: A_p^(1-m) sr^(m-1)).
        """
        return gls_fit(np.zeros((1, len(self.key))), self.design[m], self.column_covariance[m]).weights

    @property
    def estimate_covariance(self) -> np.ndarray:
        """The (2, 2) covariance of the (K3, K4) estimates of a Gaussian sky.

        From C and the cross covariance, times (1 + 1 / null skies) for the error of the
        subtracted mean ((Delta T / T)^6, ^7, ^8).
        """
        w3, w4 = self.weights(3), self.weights(4)
        c34 = float(w3 @ self.cross_covariance @ w4)
        cov = np.array([[w3 @ self.column_covariance[3] @ w3, c34], [c34, w4 @ self.column_covariance[4] @ w4]])
        return cov * (1.0 + 1.0 / self.null_skies)

    def estimate(self, rows: pd.DataFrame, leave_out: bool = False) -> pd.DataFrame:
        """K3, K4, alpha and A of each sky of ``rows`` (the map's; skies of the null, or with sources).

        Parameters
        ----------
        rows : pandas.DataFrame
            Rows of one case (:data:`MAP_SCHEMA`): their whole kept sky per fit column.
        leave_out : bool, optional
            Subtract from sky j's values the null's mean without null sky j (for the null's own
            skies, and for training skies, which are null sky j plus sources; default False).

        Returns
        -------
        pandas.DataFrame
            Index ``sky``: ``k3``, ``k4`` ((Delta T / T)^3, ^4 of the A_p pixel map), ``alpha``,
            ``a``, ``excluded`` (:meth:`powerlaw`), ``chi2_k3``, ``chi2_k4`` (the GLS residuals', columns - 1
            degrees of freedom).
        """
        from psng.sphere.tables import whole_sky_values

        out = {}
        for m in (3, 4):
            values = whole_sky_values(rows, f"k{m}", self.key)
            null = self.null_whole[m]
            if leave_out:
                offset = (null.sum().to_numpy() - null.loc[values.index].to_numpy()) / (self.null_skies - 1)
            else:
                offset = null.mean().to_numpy()
            fit = gls_fit(values.to_numpy() - offset, self.design[m], self.column_covariance[m])
            out[f"k{m}"] = fit.estimate
            out[f"chi2_k{m}"] = fit.chi2
        law = self.powerlaw(out["k3"], out["k4"])
        frame = {"k3": out["k3"], "k4": out["k4"], "alpha": law.alpha, "a": law.amplitude, "excluded": law.reason}
        frame |= {"chi2_k3": out["chi2_k3"], "chi2_k4": out["chi2_k4"]}
        return pd.DataFrame(frame, index=values.index)

    def powerlaw(self, k3, k4):
        """alpha and A of eqs 32-34 at the fit's flux limit, NaN with its reason outside their domain.

        Parameters
        ----------
        k3, k4 : array_like
            The pixel K3, K4 ((Delta T / T)^3, ^4, per A_p pixel).

        Returns
        -------
        psng.theory.PowerLaw
            ``alpha`` (dimensionless), ``amplitude`` (A, Jy^(alpha-1) sr^-1), ``reason``
            (:func:`psng.theory.powerlaw_from_cumulants`).
        """
        g = float(flux_to_temperature_factor(self.frequency_ghz))
        return powerlaw_from_cumulants(k3, k4, self.flux_limit_jy, g, self.pixel_area_sr)

    def truth(self, counts) -> dict:
        """The counts' K3, K4 (A_p^(1-m) g^m int_S_min^S_lim S^m dn/dS dS) and the alpha, A that eqs 32-34 give of them.

        Parameters
        ----------
        counts : psng.sky.counts.SourceCounts
            The counts (a power law: its own alpha and A).

        Returns
        -------
        dict
            ``k3``, ``k4``, ``alpha``, ``a``.
        """
        from psng.theory import source_pixel_cumulant

        g = float(flux_to_temperature_factor(self.frequency_ghz))
        k = {m: source_pixel_cumulant(m, counts, self.flux_limit_jy, g, self.pixel_area_sr) for m in (3, 4)}
        law = self.powerlaw(k[3], k[4])
        return {"k3": k[3], "k4": k[4], "alpha": float(law.alpha), "a": float(law.amplitude)}

    def propagate(self, k3: float, k4: float, covariance: np.ndarray) -> tuple[float, float]:
        """The errors of alpha and A at (K3, K4) of a covariance of (K3, K4), to first order.

        Central differences of :meth:`powerlaw`, steps 1e-6 of K3, K4; NaN where alpha is.

        Parameters
        ----------
        k3, k4 : float
            The estimate.
        covariance : numpy.ndarray
            (2, 2) of (K3, K4).

        Returns
        -------
        tuple of float
            The standard errors of alpha and A.
        """
        jac = np.empty((2, 2))
        for j, (d3, d4) in enumerate(((1e-6 * k3, 0.0), (0.0, 1e-6 * k4))):
            hi = np.array(self.powerlaw(k3 + d3, k4 + d4)[:2], dtype=float)
            lo = np.array(self.powerlaw(k3 - d3, k4 - d4)[:2], dtype=float)
            jac[:, j] = (hi - lo) / (2.0 * (d3 + d4))
        sd = np.sqrt(np.diag(jac @ covariance @ jac.T))
        return float(sd[0]), float(sd[1])

    def table(self, map_rows: pd.DataFrame, null_rows: pd.DataFrame, counts=None) -> pd.DataFrame:
        """The map's K3, K4, alpha and A with their errors (cumulants.csv).

        Parameters
        ----------
        map_rows : pandas.DataFrame
            The map's rows.
        null_rows : pandas.DataFrame
            Its null's rows: the ``gaussian`` skies and (for the ``model_*`` columns) the
            training skies at the fit's flux limit.
        counts : psng.sky.counts.SourceCounts, optional
            The counts the training skies were drawn from (``model_truth``).

        Returns
        -------
        pandas.DataFrame
            Rows ``quantity`` k3, k4 ((Delta T / T)^3, ^4 of the paper's A_p pixel map), alpha,
            a (A, Jy^(alpha-1) sr^-1): ``estimate`` (NaN outside the domain of eqs 32-34, and
            ``excluded`` says why: :func:`psng.theory.powerlaw_from_cumulants`); ``gls_error`` (the GLS error of C with the
            null mean's, propagated to alpha and A to first order); ``null_scatter`` (the rms
            over the null's skies of their own estimate, the mean of the others subtracted;
            propagated likewise); ``model_mean``, ``model_scatter``, ``model_truth`` (the
            estimates over the training skies, their rms, and the counts model's value:
            what the chain recovers on skies like the map); ``chi2`` (of K3, K4: the map's fit,
            ``n_columns`` - 1 degrees of freedom), ``n_columns``, ``null_skies``,
            ``model_skies``, ``flux_limit_jy``.
        """
        est = self.estimate(map_rows).iloc[0]
        null = self.estimate(null_rows[null_rows["case"] == CASE_GAUSSIAN], leave_out=True)
        null_cov = np.cov(null[["k3", "k4"]].to_numpy(), rowvar=False)
        gls = self.propagate(est["k3"], est["k4"], self.estimate_covariance)
        scatter = self.propagate(est["k3"], est["k4"], null_cov)
        errors = {
            "gls_error": [*np.sqrt(np.diag(self.estimate_covariance)), *gls],
            "null_scatter": [*np.sqrt(np.diag(null_cov)), *scatter],
        }
        training = null_rows[null_rows["case"] == case_label(self.flux_limit_jy)]
        model = self.estimate(training, leave_out=True) if not training.empty else None
        truth = self.truth(counts) if counts is not None else {}
        rows = []
        for i, q in enumerate(("k3", "k4", "alpha", "a")):
            values = model[q].to_numpy() if model is not None else np.array([])
            values = values[np.isfinite(values)]  # (alpha, A: NaN where a sky is outside the domain of eqs 32-34)
            rows.append(
                dict(
                    quantity=q,
                    estimate=float(est[q]),
                    excluded=str(est["excluded"]) if q in ("alpha", "a") else "",
                    gls_error=float(errors["gls_error"][i]),
                    null_scatter=float(errors["null_scatter"][i]),
                    model_mean=float(np.mean(values)) if values.size else np.nan,
                    model_scatter=float(np.std(values, ddof=1)) if values.size > 1 else np.nan,
                    model_truth=float(truth.get(q, np.nan)),
                    chi2=float(est[f"chi2_{q}"]) if q in ("k3", "k4") else np.nan,
                    n_columns=len(self.key),
                    null_skies=self.null_skies,
                    model_skies=int(values.size),
                    flux_limit_jy=self.flux_limit_jy,
                )
            )
        return pd.DataFrame(rows)


# --- a synthetic map (python -m psng.sphere) -----------------------------------------------------


def synthetic_map(
    cl: np.ndarray,
    pixel_window: np.ndarray,
    fwhm_arcmin: float,
    frequency_ghz: float,
    nside: int,
    rms: np.ndarray | float,
    seed: int,
    counts=None,
    flux_limit_jy: float | None = None,
    sub_level: int = 2,
    nthreads: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """A map to try the analysis on, made as a Planck map is seen: CMB, pixel-averaged sources, noise.

    The CMB is a Gaussian a_lm of C_l b_l^2 w_l^2 at the pixel centres (the null's,
    :func:`psng.sphere.healpix.null_sky`, with white noise of ``rms`` per pixel); the sources
    (``counts`` below ``flux_limit_jy``, uniform on the sphere) are the means over each pixel of
    the beam-convolved sky (:func:`source_sky`, ``pixel_averaged``).  Streams: ``SeedSequence(seed,
    (synthetic_map, cmb | noise | sources))`` via :func:`psng.seeds.stream`.

    Parameters
    ----------
    cl : numpy.ndarray
        CMB C_l to at least 3 nside - 1 ((Delta T / T)^2 sr).
    pixel_window : numpy.ndarray
        w_l of nside to at least 3 nside - 1.
    fwhm_arcmin : float
        Beam FWHM (arcmin).
    frequency_ghz : float
        The channel's frequency (GHz).
    nside : int
        The map's resolution.
    rms : numpy.ndarray or float
        Noise rms per pixel (Delta T / T).
    seed : int
        The map's seed.
    counts : psng.sky.counts.SourceCounts, optional
        The sources' counts (None: no sources).
    flux_limit_jy : float, optional
        S_lim (Jy), with ``counts``.
    sub_level : int, optional
        Sub-pixel level of the pixel averages (default 2).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    sky : numpy.ndarray
        The map (Delta T / T), RING.
    flux : numpy.ndarray
        The sources' fluxes (Jy; empty without sources).
    """
    from psng.seeds import stream
    from psng.sphere.healpix import null_sky

    lmax = lmax_of(nside)
    key = dict(seed=seed, purpose="synthetic_map", channel="map", zone="map", patch=0)
    window_l = map_window(fwhm_arcmin, lmax, pixel_window)
    sky = null_sky(stream(component="cmb", **key), stream(component="noise", **key), observed_cl(cl, window_l), nside, rms)
    if counts is None:
        return sky, np.empty(0)
    sources, flux, _ = source_sky(
        stream(component="sources", **key),
        counts,
        flux_limit_jy,
        frequency_ghz,
        nside,
        fwhm_arcmin=fwhm_arcmin,
        kind="pixel_averaged",
        sub_level=sub_level,
        nthreads=nthreads,
    )
    return sky + sources, flux


# --- the jobs of workflow/rules/maps.smk --------------------------------------------------------


def read_scales(path) -> dict:
    """``mhwN`` -> R_opt (arcmin) from the map's optimal-scale file (rule map_scales).

    Parameters
    ----------
    path : str or pathlib.Path
        The JSON file (:func:`psng.sphere.jobs.sphere_scales`'s record).

    Returns
    -------
    dict
        ``"mhw1"`` ... ``"mhw3"`` -> the scale (arcmin).
    """
    from psng.sphere.jobs import read_sphere_scales

    return read_sphere_scales(path)


def null_rms(
    entry: MapEntry, noise_rms: dict, nside: int, pixel_arcmin: float, rms_file=None, hits_file=None, low_zone_fraction=None
) -> np.ndarray:
    """The noise rms per HEALPix pixel of a map's null, logged.

    The map's rms map where the entry gives one (unobserved pixels 0), else the channel's two
    noise zones (:func:`psng.sphere.healpix.zone_rms_map` of the coarse hit map ``hits_file``).

    Parameters
    ----------
    entry : MapEntry
        The map.
    noise_rms : dict
        The channel's rms per zone per ``pixel_arcmin`` pixel (Delta T / T), ``instrument.<channel>.noise_rms``.
    nside : int
        The map's nside.
    pixel_arcmin : float
        The pixel ``noise_rms`` is given for (arcmin).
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
    from psng.sphere.fitsio import read_map
    from psng.sphere.healpix import zone_rms_map

    if entry.rms:
        rms = np.nan_to_num(read_map(rms_file, entry.units), nan=0.0)
        print(f"noise: the rms map {entry.rms}")
    else:
        rms = zone_rms_map(np.load(hits_file), low_zone_fraction, noise_rms, nside, pixel_arcmin)
        print(f"noise: the {entry.channel} zones, rms per HEALPix pixel {np.unique(rms)}")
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


def mask_job(entry: MapEntry, map_file, mask_file, output) -> Regions:
    """Rule map_mask: the map's kept pixels (|b| >= b_min, the mask > 1/2, observed), saved, logged.

    Parameters
    ----------
    entry : MapEntry
        The map.
    map_file : str or pathlib.Path
        The map (its unobserved pixels: UNSEEN or NaN).
    mask_file : str or pathlib.Path or None
        The entry's mask (None without one).
    output : str or pathlib.Path
        The ``.npy`` written: one bool per RING pixel.

    Returns
    -------
    psng.sphere.regions.Regions
        The map's regions (:func:`map_regions`).

    Raises
    ------
    ConfigError
        If fewer than two regions are wholly kept (naming ``maps.<name>.mask`` / ``b_min_deg``).
    """
    from psng.sphere.fitsio import read_map
    from psng.sphere.healpix import nside_of

    sky = read_map(map_file)
    keep = np.isfinite(sky)
    if mask_file is not None:
        keep &= np.nan_to_num(read_map(mask_file), nan=0.0) > 0.5
    nside = nside_of(sky)
    regions = map_regions(nside, entry.b_min_deg, entry.region_nside, keep)
    print(f"map {entry.name}: nside {nside}, {regions.kept_fraction:.4f} of the sky kept (|b| >= {entry.b_min_deg}, mask, observed)")
    print(f"{regions.n_regions} regions of nside {entry.region_nside} ({regions.region_area_deg2:.1f} deg^2) wholly kept")
    if regions.n_regions < 2:
        raise ConfigError(
            f"config key 'maps.{entry.name}.mask': only {regions.n_regions} superpixels of nside {entry.region_nside} are wholly kept "
            f"at |b| >= {entry.b_min_deg}: check the mask and b_min_deg, or raise region_nside (smaller regions)"
        )
    keep_all = np.zeros(sky.size, dtype=bool)
    keep_all[regions.order] = True
    np.save(output, keep_all)
    return regions


def analysis_of(entry: MapEntry, keep_file, scales_file, fwhm_arcmin: float, window_file=None, nthreads: int = 1) -> MapAnalysis:
    """The map's :class:`MapAnalysis` from the files of its rules.

    Parameters
    ----------
    entry : MapEntry
        The map (b_min_deg, region_nside, sampling, iterations, fit_offsets_arcmin).
    keep_file : str or pathlib.Path
        Its kept pixels (rule map_mask).
    scales_file : str or pathlib.Path
        Its optimal scales (rule map_scales).
    fwhm_arcmin : float
        The channel's beam FWHM (arcmin).
    window_file : str or pathlib.Path, optional
        The pixel window of its nside (rule pixel_window); needed where ``sampling`` is pixel_averaged.
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    MapAnalysis
        The map's processing.
    """
    from psng.sphere.jobs import read_window

    keep = np.load(keep_file)
    nside = int(round(np.sqrt(keep.size / 12)))
    lmax = lmax_of(nside)
    window_l = map_window(fwhm_arcmin, lmax, read_window(window_file, lmax) if entry.pixel_averaged else None)
    regions = map_regions(nside, entry.b_min_deg, entry.region_nside, keep)
    columns = filter_columns(read_scales(scales_file), entry.fit_offsets_arcmin, window_l)
    return MapAnalysis(regions, columns, entry.iterations, nthreads)


def scales_job(entry: MapEntry, files: dict, beam: dict, noise: dict, output) -> dict:
    """Rule map_scales: the optimal scales of MHW1-3 on the sphere for the map (eqs 6-7).

    :func:`psng.sphere.jobs.sphere_scales` with the map's noise (:func:`null_rms`) and window
    (b_l w_l, or b_l for a map sampled at pixel centres), written as JSON.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``map`` (for its nside), ``cl`` (rule sphere_spectrum), ``window`` (rule pixel_window;
        None for pixel_centres), ``rms`` or ``hits``.
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    noise : dict
        ``noise_rms`` (per zone), ``pixel_arcmin``, ``low_zone_fraction`` (None with an rms map).
    output : str or pathlib.Path
        The JSON file.

    Returns
    -------
    dict
        The record (:func:`psng.sphere.jobs.sphere_scales`).
    """
    import json
    from pathlib import Path

    from psng.sky.spectra import read_cl
    from psng.sphere.fitsio import read_header
    from psng.sphere.jobs import read_window, sphere_scales

    nside = read_header(files["map"])["nside"]
    lmax = lmax_of(nside)
    rms = null_rms(entry, noise["noise_rms"], nside, noise["pixel_arcmin"], files.get("rms"), files.get("hits"), noise["low_zone_fraction"])
    window = read_window(files["window"], lmax) if entry.pixel_averaged else None
    record = sphere_scales(read_cl(files["cl"]), window, rms, entry.channel, beam, nside)
    record["sampling"] = entry.sampling
    Path(output).write_text(json.dumps(record, indent=2))
    print(json.dumps(record, indent=2))
    return record


def _removed_dipole_line(name: str, fit: np.ndarray) -> str:
    """The log line of what :meth:`MapAnalysis.filled` removes from a map (uK_CMB).

    ``fit`` is :meth:`MapAnalysis.monopole_dipole`'s (Delta T / T): the monopole, and the
    dipole's amplitude and direction.
    """
    import healpy as hp

    from psng.units import T_CMB_K

    amplitude = float(np.linalg.norm(fit[1:]))
    lon, lat = hp.vec2ang(fit[1:] / amplitude, lonlat=True) if amplitude > 0 else (np.array([np.nan]), np.array([np.nan]))
    return (
        f"map {name}: monopole {fit[0] * T_CMB_K * 1e6:.4g} uK_CMB and dipole {amplitude * T_CMB_K * 1e6:.4g} uK_CMB toward "
        f"(l, b) = ({lon[0]:.1f}, {lat[0]:.1f}) deg over the kept sky, removed before the filters (as from the null's skies)"
    )


def map_job(entry: MapEntry, files: dict, beam: dict, params: dict, output, nthreads: int = 1) -> pa.Table:
    """Rule map_statistics: the map's rows (its regions and whole kept sky per filter column), written.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``map``, ``keep``, ``scales``, ``window`` (None for pixel_centres).
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    params : dict
        The job's params (recorded, :func:`map_provenance`).
    output : str or pathlib.Path
        The Parquet file (:data:`MAP_SCHEMA`).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    pyarrow.Table
        The rows written.
    """
    from psng.io import write_table
    from psng.sphere.fitsio import read_map

    setup = analysis_of(entry, files["keep"], files["scales"], beam["fwhm_arcmin"], files.get("window"), nthreads)
    t0 = time.perf_counter()
    sky = read_map(files["map"], entry.units)
    print(_removed_dipole_line(entry.name, setup.monopole_dipole(sky)))
    table = statistics_rows(
        setup.statistics(sky), setup, map_name=entry.name, channel=entry.channel, sim_set=MAP_SET, case=CASE_MAP, sky=-1
    )
    print(f"map {entry.name}: {len(setup.columns)} filters, {setup.regions.n_regions} regions, in {time.perf_counter() - t0:.1f} s")
    write_table(table, output, map_provenance(params, entry, setup.nside), schema=MAP_SCHEMA)
    return table


def null_job(entry: MapEntry, files: dict, beam: dict, noise: dict, params: dict, realisations, output, nthreads: int = 1) -> pa.Table:
    """Rule map_null: the null skies of one chunk and their training skies (:func:`simulate_null`), written.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``keep``, ``scales``, ``cl``, ``window`` (None for pixel_centres), ``counts`` (the
        channel's counts model, JSON), ``rms`` or ``hits``.
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    noise : dict
        ``noise_rms``, ``pixel_arcmin``, ``low_zone_fraction``.
    params : dict
        The job's params (``seed``; recorded).
    realisations : iterable of int
        The chunk's realisations (one of :attr:`MapEntry.null_chunks`).
    output : str or pathlib.Path
        The Parquet file (:data:`MAP_SCHEMA`).
    nthreads : int, optional
        Threads of ducc0.

    Returns
    -------
    pyarrow.Table
        The rows written.
    """
    import json
    from pathlib import Path

    from psng.io import write_table
    from psng.sky.counts import from_json_dict
    from psng.sky.spectra import read_cl

    setup = analysis_of(entry, files["keep"], files["scales"], beam["fwhm_arcmin"], files.get("window"), nthreads)
    rms = null_rms(
        entry, noise["noise_rms"], setup.nside, noise["pixel_arcmin"], files.get("rms"), files.get("hits"), noise["low_zone_fraction"]
    )
    cl_observed = observed_cl(read_cl(files["cl"]), setup.columns[0].kernel.window_l)
    counts = from_json_dict(json.loads(Path(files["counts"]).read_text()))
    realisations = [int(r) for r in realisations]
    table = simulate_null(
        entry, setup, cl_observed, rms, int(params["seed"]), realisations, counts=counts, frequency_ghz=beam["frequency_ghz"], log=print
    )
    write_table(table, output, map_provenance(params, entry, setup.nside, realisations), schema=MAP_SCHEMA)
    return table


def gaussianity_job(entry: MapEntry, map_file, null_files, significance: float, output) -> pd.DataFrame:
    """Rule map_gaussianity: :func:`gaussianity` of the map's rows against its null's, written as CSV.

    Parameters
    ----------
    entry : MapEntry
        The map (its flux limit: the training skies of the combined row).
    map_file : str or pathlib.Path
        The map's rows (rule map_statistics).
    null_files : list
        Its null's files (rule map_null).
    significance : float
        ``tests.significance``.
    output : str or pathlib.Path
        The CSV written.

    Returns
    -------
    pandas.DataFrame
        The table, the map's name first.
    """
    columns = ["case", "sky", "region", "component", "filter", "scale_offset_arcmin", *TEST_STATISTICS]
    table = gaussianity(
        pd.read_parquet(map_file, columns=columns), read_null(null_files, entry, columns), significance, entry.flux_limit_jy
    )
    table.insert(0, "map", entry.name)
    print(table.to_string())
    table.to_csv(output, index=False, float_format="%.6g")
    return table


def cumulants_job(entry: MapEntry, files: dict, null_files, beam: dict, pixel_arcmin: float, output) -> pd.DataFrame:
    """Rule map_cumulants: :meth:`CumulantFit.table` of the map against its null, written as CSV.

    Parameters
    ----------
    entry : MapEntry
        The map.
    files : dict
        ``rows`` (the map's, rule map_statistics), ``keep``, ``scales``, ``window`` (None for
        pixel_centres), ``counts``.
    null_files : list
        The null's files (rule map_null).
    beam : dict
        ``frequency_ghz``, ``fwhm_arcmin``.
    pixel_arcmin : float
        The paper's pixel (A_p of the K_ps).
    output : str or pathlib.Path
        The CSV written.

    Returns
    -------
    pandas.DataFrame
        The table, the map's name first.
    """
    import json
    from pathlib import Path

    from psng.sky.counts import from_json_dict
    from psng.sphere.jobs import read_window

    scales = read_scales(files["scales"])
    nside = int(round(np.sqrt(np.load(files["keep"], mmap_mode="r").size / 12)))
    lmax = lmax_of(nside)
    window_l = map_window(beam["fwhm_arcmin"], lmax, read_window(files["window"], lmax) if entry.pixel_averaged else None)
    kernels = {(c.filter, c.scale_arcmin): c.kernel for c in filter_columns(scales, entry.fit_offsets_arcmin, window_l)}
    null = read_null(null_files, entry)
    fit = CumulantFit.from_null(null, kernels, beam["frequency_ghz"], pixel_arcmin, entry.flux_limit_jy)
    window = "b_l w_l" if entry.pixel_averaged else "b_l"
    print(f"eq. 14 design: int K^m dOmega of {len(kernels)} kernels f_l W_l, W_l = {window} (nside {nside})")
    counts = from_json_dict(json.loads(Path(files["counts"]).read_text()))
    table = fit.table(pd.read_parquet(files["rows"]), null, counts)
    table.insert(0, "map", entry.name)
    print(table.to_string())
    table.to_csv(output, index=False, float_format="%.6g")
    return table


def map_figure(name: str, rows_file, gaussianity_file, path) -> None:
    """A map's regions on a Mollweide view, coloured by MHW2 kurtosis at R_opt.

    The regions above the null's threshold (:func:`gaussianity`) are marked; the kept sky
    outside the regions is grey.  Written to ``path`` (120 dpi).

    Parameters
    ----------
    name : str
        The map's name (``maps.<name>``).
    rows_file : str or pathlib.Path
        Its rows (rule map_statistics, Parquet).
    gaussianity_file : str or pathlib.Path
        Its tests (rule map_gaussianity, CSV).
    path : str or pathlib.Path
        The figure's file.
    """
    import healpy as hp
    import matplotlib.pyplot as plt

    rows = pd.read_parquet(rows_file, filters=[("filter", "==", "mhw2"), ("scale_offset_arcmin", "==", 0.0)])
    regions = rows[rows["region"] != WHOLE_SKY]
    tests = pd.read_csv(gaussianity_file)
    cut = float(tests[(tests["filter"] == "mhw2") & (tests.statistic == "kurtosis")].threshold.iloc[0])
    region_nside = int(rows["nside"].iloc[0]) // int(round(np.sqrt(regions["n_pixels"].iloc[0])))  # (nside / region_nside)^2 pixels
    view = np.full(12 * region_nside**2, hp.UNSEEN)
    view[regions["region"].to_numpy()] = regions["kurtosis"].to_numpy()
    hp.mollview(
        view, nest=True, title=f"map {name}: MHW2 kurtosis per region (null 95 % threshold {cut:.3f})", unit="kurtosis", cmap="viridis"
    )
    above = regions[regions["kurtosis"] > cut]
    lon, lat = hp.pix2ang(region_nside, above["region"].to_numpy(), nest=True, lonlat=True)
    hp.projscatter(lon, lat, lonlat=True, marker="x", color="red", s=40, label="above threshold")
    hp.graticule()
    plt.legend(loc="lower right")
    plt.savefig(path, dpi=120, bbox_inches="tight")
    plt.close("all")
    print(f"{len(regions)} regions, {len(above)} above the MHW2 kurtosis threshold {cut:.4g}")
