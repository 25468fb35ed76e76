"""Galactic foregrounds on the whole sphere: the flat model's synchrotron, free-free and dust as HEALPix maps.

The model of :mod:`psng.sky.foregrounds` on the full sky in Galactic coordinates (RING, pixel
centres): per component a Gaussian field of its C_l from ``ell_min`` (:func:`foreground_fields`),
its power scaled per pixel by the latitude law, log-normal, scaled by its SED and the channel's
calibration (:func:`foreground_map`), and its a_lm (:func:`foreground_alm`).  The lowest multipole
and the Galactic mask: ``docs/models.md``, "Foregrounds on the sphere".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psng.flatsky import FlatPatch
from psng.seeds import stream
from psng.sky.foregrounds import ForegroundComponent, latitude_power, lognormal_fluctuation
from psng.sphere.filters import analysis, healpix_geometry, synthesis
from psng.sphere.healpix import gaussian_alm
from psng.units import T_CMB_K

__all__ = [
    "SPHERE_ZONE",
    "field_cl",
    "field_rms_uk",
    "flat_matched_ell_min",
    "FullSkyFields",
    "foreground_fields",
    "pixel_latitude_power",
    "foreground_map",
    "foreground_alm",
    "sky_foregrounds",
]

#: The label of the full sky in the fields' random streams, in the place of the flat region's name:
#: ``stream(seed, "foregrounds", "sky", component, SPHERE_ZONE, sky)``.
SPHERE_ZONE = "full_sky"


def field_cl(component: ForegroundComponent, ell_min: int, lmax: int) -> np.ndarray:
    """The component's C_l at its reference frequency on ell_min <= l <= lmax, zero elsewhere.

    Parameters
    ----------
    component : psng.sky.foregrounds.ForegroundComponent
        The component.
    ell_min : int
        The lowest multipole of the field, >= 1.
    lmax : int
        The highest multipole, >= ``ell_min``.

    Returns
    -------
    numpy.ndarray
        C_l for l = 0 ... lmax (uK^2 sr, in the amplitude's ``units`` at nu_c).

    Raises
    ------
    ValueError
        If not 1 <= ``ell_min`` <= ``lmax``.
    """
    if not 1 <= int(ell_min) <= int(lmax):
        raise ValueError(f"need 1 <= ell_min <= lmax, got ell_min={ell_min!r}, lmax={lmax!r}")
    ell = np.arange(int(lmax) + 1, dtype=float)
    return np.where(ell >= int(ell_min), component.cl_uk2(ell), 0.0)


def field_rms_uk(component: ForegroundComponent, ell_min: int, lmax: int) -> float:
    """The rms sigma_c at the reference frequency of the component's field on ell_min <= l <= lmax.

    sigma_c^2 = sum_l (2l + 1) / (4 pi) C_l, the pixel variance of an isotropic field of the
    component's C_l (:func:`field_cl`) sampled at points: what the flat
    :meth:`psng.flatsky.FlatPatch.variance_of` is on a periodic box.

    Parameters
    ----------
    component : psng.sky.foregrounds.ForegroundComponent
        The component.
    ell_min : int
        The lowest multipole, >= 1.
    lmax : int
        The highest multipole, >= ``ell_min``.

    Returns
    -------
    float
        sigma_c (uK, in the amplitude's ``units`` at nu_c), for the sky fraction ``f_sky``.

    Raises
    ------
    ValueError
        As :func:`field_cl`.
    """
    cl = field_cl(component, ell_min, lmax)
    ell = np.arange(cl.size, dtype=float)
    return float(np.sqrt(np.sum((2 * ell + 1) / (4 * np.pi) * cl)))


def flat_matched_ell_min(components: list[ForegroundComponent], patch: FlatPatch, box_factor: int, lmax: int) -> int:
    """The lowest multipole with which the sphere's field rms is the flat box's.

    The integer ell_min that minimises max_c |ln(sigma_c^2 / sigma_flat,c^2)| over the
    components, sigma_c the sphere's (:func:`field_rms_uk` to ``lmax``) and sigma_flat,c^2 the
    variance of the C_l on the periodic box of :meth:`psng.sky.foregrounds.RegionFields.draw`
    (``box_factor`` patch sides, :meth:`psng.flatsky.FlatPatch.variance_of`): the region maps'
    rms.  About 0.71 x 2 pi / (box side) for 2.5 <= alpha <= 3.5 (``docs/models.md``, "Foregrounds on
    the sphere").

    Parameters
    ----------
    components : list of psng.sky.foregrounds.ForegroundComponent
        The components.
    patch : psng.flatsky.FlatPatch
        The flat patch geometry.
    box_factor : int
        Side of the flat model's periodic box, in patch sides, >= 1.
    lmax : int
        The sphere fields' highest multipole, >= 1.

    Returns
    -------
    int
        ell_min, in [1, lmax].

    Raises
    ------
    ValueError
        If ``box_factor`` < 1, ``lmax`` < 1 or no component is given.
    """
    if box_factor < 1 or lmax < 1 or not components:
        raise ValueError(f"need box_factor >= 1, lmax >= 1 and a component; got {box_factor!r}, {lmax!r}, {len(components)}")
    box = FlatPatch(patch.npix * int(box_factor), patch.pixel_arcmin)
    ell = np.arange(int(lmax) + 1, dtype=float)
    worst = np.zeros(int(lmax))
    for comp in components:
        terms = (2 * ell + 1) / (4 * np.pi) * comp.cl_uk2(ell)
        from_ell = np.cumsum(terms[::-1])[::-1][1:]  # sum over l' >= l, for l = 1 ... lmax
        worst = np.maximum(worst, np.abs(np.log(from_ell / box.variance_of(comp.cl_uk2(box.ell)))))
    return int(np.argmin(worst)) + 1


@dataclass(frozen=True)
class FullSkyFields:
    """The unit-variance Gaussian fields behind the full-sky foreground maps, drawn once per sky.

    The sphere's :class:`psng.sky.foregrounds.RegionFields`: one RING map at the pixel centres
    of ``nside`` per component, of the component's C_l shape on ``ell_min`` <= l <= ``lmax``;
    :func:`foreground_map` makes them the foreground map of any channel.

    Parameters
    ----------
    components : tuple of psng.sky.foregrounds.ForegroundComponent
        The components, in the order of the first axis of ``gaussian``.
    nside : int
        The HEALPix resolution.
    lmax : int
        The fields' highest multipole.
    ell_min : int
        The fields' lowest multipole.
    gaussian : numpy.ndarray
        Shape (n_components, 12 nside^2), float64, RING: the fields (dimensionless, unit
        variance in expectation).

    Raises
    ------
    ValueError
        If ``gaussian`` is not one map of 12 nside^2 pixels per component.
    """

    components: tuple
    nside: int
    lmax: int
    ell_min: int
    gaussian: np.ndarray

    def __post_init__(self):
        if self.gaussian.shape != (len(self.components), 12 * self.nside * self.nside):
            raise ValueError(
                f"full-sky fields: gaussian has shape {self.gaussian.shape}, expected "
                f"({len(self.components)}, {12 * self.nside * self.nside}) for {len(self.components)} components at nside {self.nside}"
            )

    @property
    def sigma_uk(self) -> np.ndarray:
        """Each field's rms at its component's reference frequency (uK, :func:`field_rms_uk`), shape (n_components,)."""
        return np.array([field_rms_uk(c, self.ell_min, self.lmax) for c in self.components])


def foreground_fields(
    seed: int | np.random.Generator,
    components: list[ForegroundComponent],
    nside: int,
    lmax: int,
    *,
    ell_min: int,
    sky: int = 0,
    nthreads: int = 1,
) -> FullSkyFields:
    """Draw the unit-variance Gaussian full-sky field of every component.

    Component c's a_lm have variance C_l / sigma_c^2 on ``ell_min`` <= l <= ``lmax``
    (:func:`field_cl`, :func:`field_rms_uk`; :func:`psng.sphere.healpix.gaussian_alm`), zero
    elsewhere, and its field is their synthesis at the pixel centres
    (:func:`psng.sphere.filters.synthesis`): unit variance per pixel in expectation.  With an
    integer seed, component c comes from the stream
    ``(seed, "foregrounds", "sky", c, SPHERE_ZONE, sky)``: the same whatever the channel, the
    other components or their order; with a Generator, the components are drawn from it one
    after the other.

    Parameters
    ----------
    seed : int or numpy.random.Generator
        The run's master seed (>= 0), or the stream to draw from.
    components : list of psng.sky.foregrounds.ForegroundComponent
        The components (``foregrounds.components``, :meth:`ForegroundComponent.from_config`).
    nside : int
        The HEALPix resolution.
    lmax : int
        The highest multipole (3 nside - 1 is healpy's default).
    ell_min : int
        The lowest multipole (:func:`flat_matched_ell_min` for the flat model's rms), >= 1.
    sky : int, optional
        The index of the foreground sky (>= 0, default 0), with an integer seed.
    nthreads : int, optional
        Threads of ducc0 (default 1).

    Returns
    -------
    FullSkyFields
        The fields (dimensionless, RING).

    Raises
    ------
    ValueError
        If not 1 <= ``ell_min`` <= ``lmax`` (:func:`field_cl`), or the seed or ``sky`` is negative.
    """
    npix = 12 * int(nside) ** 2
    gaussian = np.empty((len(components), npix))
    for i, comp in enumerate(components):
        cl = field_cl(comp, ell_min, lmax)
        sigma = field_rms_uk(comp, ell_min, lmax)
        rng = seed if isinstance(seed, np.random.Generator) else stream(int(seed), "foregrounds", "sky", comp.name, SPHERE_ZONE, int(sky))
        gaussian[i] = synthesis(gaussian_alm(rng, cl / sigma**2, int(lmax)), int(nside), int(lmax), nthreads)
    return FullSkyFields(tuple(components), int(nside), int(lmax), int(ell_min), gaussian)


def pixel_latitude_power(nside: int, f_sky: float, exponent: float, b_min_deg: float) -> np.ndarray:
    """The latitude law P(b) at every pixel centre, frozen at its |b| = b_min value inside the mask.

    P(max(|b|, b_min)) of :func:`psng.sky.foregrounds.latitude_power` (csc^(2p)|b| over its
    mean on the measured sky fraction), evaluated once per HEALPix ring.

    Parameters
    ----------
    nside : int
        The HEALPix resolution (RING).
    f_sky : float
        The sky fraction of the amplitude's measurement (dimensionless), in (0, 1).
    exponent : float
        p of power ∝ csc^(2p)|b| (dimensionless).
    b_min_deg : float
        The Galactic mask's edge |b| = b_min (deg), in (0, 90).

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,): P at each pixel (dimensionless).

    Raises
    ------
    ValueError
        If ``b_min_deg`` is not in (0, 90) (the law diverges at b = 0), or ``f_sky`` is not in
        (0, 1).
    """
    if not 0 < b_min_deg < 90:
        raise ValueError(f"b_min_deg must be in (0, 90) (csc|b| diverges at b = 0), got {b_min_deg!r}")
    geometry = healpix_geometry(int(nside))
    b_ring = np.abs(90.0 - np.degrees(geometry["theta"]))
    power = latitude_power(np.maximum(b_ring, float(b_min_deg)), f_sky, exponent)
    return np.repeat(power, geometry["nphi"].astype(np.int64))


def foreground_map(fields: FullSkyFields, frequency_ghz: float, b_min_deg: float, calibration: dict | None = None) -> np.ndarray:
    """The foreground map of a channel on the full sky (Delta T / T, pixel centres, before the beam).

    sum_c (dT_CMB / dT_c) a sigma_c sqrt(P_c(b)) (I - <I>) / sigma_I of G_c: the per-pixel form
    of :meth:`psng.sky.foregrounds.RegionFields.maps` (``docs/models.md``), with
    ``thermodynamic_ratio`` for the SED, :func:`pixel_latitude_power` for P (frozen inside the
    mask |b| < b_min) and :func:`~psng.sky.foregrounds.lognormal_fluctuation` with contrast
    c_c.  With a calibration (model ``paper_table2``), its ``contrast`` for every component and
    its ``amplitude_factor`` a; without (``literature``), each component's contrast and a = 1.

    Parameters
    ----------
    fields : FullSkyFields
        The fields (:func:`foreground_fields`).
    frequency_ghz : float
        The channel's frequency (GHz).
    b_min_deg : float
        The Galactic mask's edge (deg), in (0, 90): ``foregrounds.regions.b_min_deg``.
    calibration : dict, optional
        The channel's calibration record (:func:`psng.sky.foreground_calibration.model_calibration`
        of the model and ``results/foregrounds/{channel}_calibration.json``): ``contrast``
        (dimensionless, >= 0), ``amplitude_factor`` (dimensionless) and, where present,
        ``frequency_ghz`` (GHz, checked against the channel's); default None: the literature
        model.

    Returns
    -------
    numpy.ndarray
        Shape (12 nside^2,): the map (Delta T / T), RING, Galactic.

    Raises
    ------
    KeyError
        If ``calibration`` lacks ``contrast`` or ``amplitude_factor``.
    ValueError
        If the calibration is another frequency's, its contrast is negative, or ``b_min_deg``
        or a component's ``f_sky`` is out of range (:func:`pixel_latitude_power`).
    """
    contrast, factor = None, 1.0
    if calibration is not None:
        contrast, factor = float(calibration["contrast"]), float(calibration["amplitude_factor"])
        if "frequency_ghz" in calibration and not np.isclose(float(calibration["frequency_ghz"]), float(frequency_ghz)):
            raise ValueError(f"the calibration is for {calibration['frequency_ghz']} GHz, the map for {frequency_ghz} GHz")
        if contrast < 0:
            raise ValueError(f"calibrated contrast must be >= 0, got {contrast!r}")
    out = np.zeros(fields.gaussian.shape[1])
    for comp, gaussian, sigma in zip(fields.components, fields.gaussian, fields.sigma_uk, strict=True):
        to_map = comp.thermodynamic_ratio(frequency_ghz) * 1e-6 / T_CMB_K * sigma * factor  # uK at nu_c -> Delta T / T
        scale = np.sqrt(pixel_latitude_power(fields.nside, comp.f_sky, comp.latitude_exponent, b_min_deg))
        scale *= to_map
        scale *= lognormal_fluctuation(gaussian, comp.contrast if contrast is None else contrast)
        out += scale
    return out


def foreground_alm(sky: np.ndarray, lmax: int, iterations: int = 3, window_l: np.ndarray | None = None, nthreads: int = 1) -> np.ndarray:
    """The a_lm of a full-sky foreground map, optionally times the map's window W_l.

    :func:`psng.sphere.filters.analysis` (quadrature refined by ``iterations`` Jacobi steps), so
    that the caller applies the beam and the pixel window in harmonic space.  The log-normal map
    is not band-limited (exp of a band-limited field): its power above ``lmax`` aliases into the
    a_lm as for any map sampled at pixel centres.

    Parameters
    ----------
    sky : numpy.ndarray
        A RING map (Delta T / T; :func:`foreground_map`).
    lmax : int
        The highest multipole.
    iterations : int, optional
        Jacobi iterations of the analysis (healpy's ``iter``; default 3).
    window_l : numpy.ndarray, optional
        W_l for l = 0 ... at least lmax (dimensionless; e.g. :func:`psng.sphere.filters.map_window`),
        multiplied into the a_lm; default None (none).
    nthreads : int, optional
        Threads of ducc0 (default 1).

    Returns
    -------
    numpy.ndarray
        The a_lm, complex, healpy's layout of ``lmax`` (Delta T / T sr^1/2 as healpy's).

    Raises
    ------
    ValueError
        If ``window_l`` stops below ``lmax``.
    """
    alm = analysis(sky, int(lmax), int(iterations), nthreads)
    if window_l is not None:
        import healpy as hp

        window_l = np.asarray(window_l, dtype=float)
        if window_l.size < lmax + 1:
            raise ValueError(f"window_l tabulated to l = {window_l.size - 1}, lmax is {lmax}")
        alm = hp.almxfl(alm, window_l[: int(lmax) + 1])
    return alm


def sky_foregrounds(
    block: dict,
    frequency_ghz: float,
    calibration: dict | None,
    patch: dict,
    nside: int,
    lmax: int,
    b_min_deg: float,
    seed: int,
    nthreads: int = 1,
):
    """The foregrounds of the full-sky Monte Carlo: sky index -> the channel's map before the beam.

    The components of the ``foregrounds`` block (:meth:`ForegroundComponent.from_config`), their
    fields from l = :func:`flat_matched_ell_min` (the flat box of ``regions.box_factor`` patch
    sides: the model as it was calibrated) drawn from ``seed`` and the sky
    (:func:`foreground_fields`: the same fields for every channel), made into the channel's map
    by :func:`foreground_map` with ``calibration``.

    Parameters
    ----------
    block : dict
        ``regions`` (its ``box_factor``) and ``components`` of the configuration's ``foregrounds``.
    frequency_ghz : float
        The channel's frequency (GHz).
    calibration : dict or None
        The channel's calibration record (:func:`psng.sky.foreground_calibration.model_calibration`),
        None for the components as configured.
    patch : dict
        The ``patch`` block (the flat geometry the fields are matched to).
    nside, lmax : int
        The map's resolution and the fields' highest multipole.
    b_min_deg : float
        The Galactic mask (the latitude law is frozen at |b| = b_min inside it).
    seed : int
        The run's seed.
    nthreads : int, optional
        Threads of the syntheses.

    Returns
    -------
    callable
        ``f(sky) -> numpy.ndarray``: the map (Delta T / T, RING, Galactic) of sky ``sky``.
    """
    components = [ForegroundComponent.from_config(name, spec) for name, spec in block["components"].items()]
    ell_min = flat_matched_ell_min(components, FlatPatch.from_config(patch), int(block["regions"]["box_factor"]), lmax)

    def make(sky: int) -> np.ndarray:
        # one component's field at a time (each has its own stream, and the map is the sum of the
        # components' maps in their order: the same bits as all fields at once, a third the memory)
        out = None
        for comp in components:
            fields = foreground_fields(int(seed), [comp], nside, lmax, ell_min=ell_min, sky=int(sky), nthreads=nthreads)
            part = foreground_map(fields, frequency_ghz, b_min_deg, calibration)
            del fields
            if out is None:
                out = part
            else:
                out += part
        return out

    return make
