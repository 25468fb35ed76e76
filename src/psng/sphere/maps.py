"""A user's HEALPix map on the sphere: its entry, its kept sky and regions, its filtering and its rows.

The null and training skies are in :mod:`psng.sphere.null`, the tests and the fit beside the
sphere's Tables 1, 3, 5 (:mod:`psng.sphere.tables`), the rules' jobs in :mod:`psng.sphere.map_jobs`.
The model: ``docs/models.md``, "A user's HEALPix map".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from psng.config.plan import chunks
from psng.filters.statistics import STATISTICS
from psng.sphere.filters import analysis, healpix_geometry
from psng.sphere.montecarlo import SPHERE_SCHEMA
from psng.sphere.regions import WHOLE_SKY, WHOLE_SKY_ZONE, Regions, region_statistics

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
