"""Galactic foregrounds: a synthetic high-latitude sky of synchrotron, free-free and dust.

The stand-in for the paper's Planck Reference Sky patches (section 3): per component a power-law
C_l, latitude regions weighted by area, a log-normal transform, an SED to each channel; every
number from the configuration's ``foregrounds`` block.  The model and its sources:
``docs/models.md``, "Galactic foregrounds".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psng.flatsky import FlatPatch, inverse
from psng.integrity import load_npz, save_npz
from psng.seeds import stream
from psng.units import H_PLANCK, K_BOLTZMANN, T_CMB_K, dimensionless_frequency

__all__ = [
    "rj_to_thermodynamic",
    "ForegroundComponent",
    "Region",
    "high_latitude_regions",
    "latitude_power_factor",
    "latitude_power",
    "lognormal_fluctuation",
    "lognormal_moments",
    "RegionFields",
    "region_maps",
    "ForegroundPool",
]


def rj_to_thermodynamic(frequency_ghz, t_cmb_k=T_CMB_K):
    """The conversion dT_CMB / dT_RJ = (e^x - 1)^2 / (x^2 e^x) from antenna to thermodynamic temperature.

    x = h nu / k T_CMB: the thermodynamic temperature fluctuation per unit of antenna
    temperature (1.133 at 70 GHz, 1.287 at 100).

    Parameters
    ----------
    frequency_ghz : float or array_like
        Frequency nu (GHz).
    t_cmb_k : float, optional
        CMB monopole temperature (K); default :data:`psng.units.T_CMB_K`.

    Returns
    -------
    float or numpy.ndarray
        dT_CMB / dT_RJ (dimensionless: K_CMB per K_RJ).
    """
    x = dimensionless_frequency(frequency_ghz, t_cmb_k)
    return np.expm1(x) ** 2 / (x**2 * np.exp(x))


@dataclass(frozen=True)
class ForegroundComponent:
    """One emission mechanism of the Galactic foregrounds: its spectrum, amplitude, SED and contrast.

    The model, the numbers and their sources: ``docs/models.md``, "Galactic foregrounds"
    (the numbers are in ``config/config.yaml``).

    ``amplitude``: ``{"d_ell_uk2": D, "ell_pivot": l_*}`` or ``{"rms_uk": s, "fwhm_deg": f,
    "ell_min": l_0}`` (rms over l >= l_0 after a Gaussian beam of FWHM f), with ``"units":
    "K_CMB"`` or ``"K_RJ"`` and ``"f_sky"``, the sky fraction the amplitude describes.
    ``sed``: ``{"kind": "power_law", "beta": b}`` (T_A ∝ nu^b) or
    ``{"kind": "modified_blackbody", "beta": b, "t_dust_k": T}``.  Every key is read as given:
    the optional ones (``ell_min``, ``latitude_exponent``) get their defaults from the schema
    (``workflow/schemas/config.schema.yaml``) when the configuration is validated.

    Parameters
    ----------
    name : str
        The component's name (``synchrotron``, ``freefree``, ``dust``: its key in the
        configuration), also a label of its random streams.
    frequency_ghz : float
        Reference frequency nu_c of the amplitude (GHz), > 0.
    alpha : float
        Slope of the angular spectrum, C_l ∝ l^(-alpha) (dimensionless).
    amplitude : dict
        The normalisation, as above: ``d_ell_uk2`` (uK^2) and ``ell_pivot``, or ``rms_uk``
        (uK), ``fwhm_deg`` (deg) and ``ell_min``; ``units`` (``K_CMB`` or ``K_RJ``) and
        ``f_sky`` (dimensionless).
    sed : dict
        The frequency scaling, as above: ``kind``, ``beta`` (dimensionless) and for a modified
        black body ``t_dust_k`` (K).
    contrast : float
        c = sigma_I / <I> of the log-normal intensity (dimensionless), >= 0 (0: Gaussian).
    latitude_exponent : float
        p of the power's latitude dependence csc^(2p)|b| (dimensionless).

    Raises
    ------
    ValueError
        If ``frequency_ghz`` <= 0, ``contrast`` < 0, or ``amplitude`` or ``sed`` lacks a key
        or has an unknown ``units`` or ``kind``.
    """

    name: str
    frequency_ghz: float
    alpha: float
    amplitude: dict
    sed: dict
    contrast: float
    latitude_exponent: float

    def __post_init__(self):
        if not self.frequency_ghz > 0:
            raise ValueError(f"foreground {self.name!r}: frequency_ghz must be > 0, got {self.frequency_ghz!r}")
        if self.contrast < 0:
            raise ValueError(f"foreground {self.name!r}: contrast must be >= 0, got {self.contrast!r}")
        missing = [k for k in ("units", "f_sky") if k not in self.amplitude]
        if missing:
            raise ValueError(f"foreground {self.name!r}: amplitude needs {' and '.join(missing)}; got {sorted(self.amplitude)}")
        if self.amplitude["units"] not in ("K_CMB", "K_RJ"):
            raise ValueError(f"foreground {self.name!r}: amplitude units must be K_CMB or K_RJ, got {self.amplitude['units']!r}")
        if not ({"d_ell_uk2", "ell_pivot"} <= set(self.amplitude) or {"rms_uk", "fwhm_deg", "ell_min"} <= set(self.amplitude)):
            raise ValueError(
                f"foreground {self.name!r}: amplitude needs d_ell_uk2 and ell_pivot, or rms_uk, fwhm_deg and ell_min; "
                f"got {sorted(self.amplitude)}"
            )
        if "kind" not in self.sed:
            raise ValueError(f"foreground {self.name!r}: sed needs kind (power_law or modified_blackbody); got {sorted(self.sed)}")
        if self.sed["kind"] not in ("power_law", "modified_blackbody"):
            raise ValueError(f"foreground {self.name!r}: unknown sed kind {self.sed['kind']!r} (power_law or modified_blackbody)")

    @classmethod
    def from_config(cls, name: str, spec: dict) -> ForegroundComponent:
        """The component of a ``foregrounds.components.<name>`` block of the configuration.

        Parameters
        ----------
        name : str
            The component's name (the block's key).
        spec : dict
            ``frequency_ghz`` (GHz), ``alpha``, ``amplitude``, ``sed``, ``contrast`` and
            ``latitude_exponent``, as :class:`ForegroundComponent` takes them.

        Returns
        -------
        ForegroundComponent
            The component.

        Raises
        ------
        KeyError
            If a key is missing.
        ValueError
            As :class:`ForegroundComponent`.
        """
        return cls(
            name=name,
            frequency_ghz=float(spec["frequency_ghz"]),
            alpha=float(spec["alpha"]),
            amplitude=dict(spec["amplitude"]),
            sed=dict(spec["sed"]),
            contrast=float(spec["contrast"]),
            latitude_exponent=float(spec["latitude_exponent"]),
        )

    @property
    def f_sky(self) -> float:
        """The sky fraction the amplitude was measured on (dimensionless)."""
        return float(self.amplitude["f_sky"])

    def cl_uk2(self, ell) -> np.ndarray:
        """The angular power spectrum C_l at the reference frequency; zero at l = 0.

        In the amplitude's units squared (uK^2), for the sky fraction ``f_sky``.

        Parameters
        ----------
        ell : float or array_like
            Multipoles l (rad^-1 on a flat grid), >= 0.

        Returns
        -------
        numpy.ndarray
            C_l (uK^2 sr, in the amplitude's ``units``: K_CMB or K_RJ at nu_c), the shape of
            ``ell``.
        """
        ell = np.asarray(ell, dtype=float)
        safe = np.where(ell > 0, ell, 1.0)
        out = self._cl_at_unit_pivot() * safe ** (-self.alpha)
        return np.where(ell > 0, out, 0.0)

    def _cl_at_unit_pivot(self) -> float:
        """C_* for C_l = C_* l^(-alpha)."""
        a = self.amplitude
        if "d_ell_uk2" in a:
            lp = float(a["ell_pivot"])
            return 2 * np.pi * float(a["d_ell_uk2"]) / (lp * (lp + 1)) * lp**self.alpha
        # rms in a Gaussian beam: sigma^2 = sum_l (2l+1)/(4 pi) C_l B_l^2, l >= ell_min
        sigma_b = np.radians(float(a["fwhm_deg"])) / np.sqrt(8 * np.log(2))
        ell = np.arange(int(a["ell_min"]), 20001, dtype=float)
        per_unit = np.sum((2 * ell + 1) / (4 * np.pi) * ell ** (-self.alpha) * np.exp(-ell * (ell + 1) * sigma_b**2))
        return float(a["rms_uk"]) ** 2 / per_unit

    def antenna_ratio(self, frequency_ghz) -> float:
        """The SED in antenna (Rayleigh-Jeans) temperature, T_A(nu) / T_A(nu_c).

        Parameters
        ----------
        frequency_ghz : float
            Frequency nu (GHz).

        Returns
        -------
        float
            T_A(nu) / T_A(nu_c) (dimensionless).
        """
        nu, nu0 = float(frequency_ghz), self.frequency_ghz
        beta = float(self.sed["beta"])
        if self.sed["kind"] == "power_law":
            return (nu / nu0) ** beta
        # modified black body: I_nu ∝ nu^beta B_nu(T_d), T_A ∝ I_nu / nu^2
        t = float(self.sed["t_dust_k"])

        def planck_shape(f):
            return f**3 / np.expm1(H_PLANCK * f * 1e9 / (K_BOLTZMANN * t))

        return (nu / nu0) ** (beta - 2) * planck_shape(nu) / planck_shape(nu0)

    def thermodynamic_ratio(self, frequency_ghz) -> float:
        """Delta T_CMB at the channel per unit of the amplitude's temperature at nu_c.

        Parameters
        ----------
        frequency_ghz : float
            The channel's frequency (GHz).

        Returns
        -------
        float
            K_CMB at ``frequency_ghz`` per K of the amplitude's ``units`` (K_CMB or K_RJ) at
            nu_c (dimensionless).
        """
        ratio = self.antenna_ratio(frequency_ghz) * rj_to_thermodynamic(frequency_ghz)
        if self.amplitude["units"] == "K_CMB":
            ratio /= rj_to_thermodynamic(self.frequency_ghz)
        return float(ratio)


@dataclass(frozen=True)
class Region:
    """A latitude band of one hemisphere: |b| in [b_low, b_high] deg, and its area weight.

    Parameters
    ----------
    name : str
        The region's name (``north_b30-40``), a label of its random streams.
    b_low_deg, b_high_deg : float
        The band's bounds in Galactic latitude |b| (deg).
    weight : float
        The band's share of the high-latitude area (dimensionless; all regions sum to 1).
    """

    name: str
    b_low_deg: float
    b_high_deg: float
    weight: float


def high_latitude_regions(b_min_deg: float, band_deg: float) -> list[Region]:
    """The latitude bands of the high-latitude sky, north and south, weighted by area.

    Bands of ``band_deg`` from ``b_min_deg`` to the pole (the last one narrower where
    ``band_deg`` does not divide the range), weighted by area (the "representativeness" of each
    region).

    Parameters
    ----------
    b_min_deg : float
        The lowest Galactic latitude |b| of the regions (deg), in [0, 90).
    band_deg : float
        The width of a band (deg), > 0.

    Returns
    -------
    list of Region
        The north bands from low to high latitude, then the south ones; weights sum to 1.

    Raises
    ------
    ValueError
        If ``b_min_deg`` is not in [0, 90) or ``band_deg`` is not positive.
    """
    if not 0 <= b_min_deg < 90:
        raise ValueError(f"b_min_deg must be in [0, 90), got {b_min_deg!r}")
    if not band_deg > 0:
        raise ValueError(f"band_deg must be > 0, got {band_deg!r}")
    edges = np.append(np.arange(b_min_deg, 90.0 - 1e-9, band_deg), 90.0)
    area = np.diff(np.sin(np.radians(edges)))
    regions = []
    for hemi in ("north", "south"):
        for lo, hi, a in zip(edges[:-1], edges[1:], area, strict=True):
            regions.append(Region(f"{hemi}_b{lo:g}-{hi:g}", float(lo), float(hi), float(a / (2 * area.sum()))))
    return regions


def _measured_sin_b(f_sky: float) -> float:
    """sin b_0 = 1 - f_sky of the sky |b| > b_0 that an amplitude was measured on, ``f_sky`` checked."""
    if not 0 < f_sky < 1:
        if f_sky == 1:
            raise ValueError("f_sky = 1 includes the Galactic plane, where csc|b| diverges: give the measurement's sky fraction")
        raise ValueError(f"f_sky must be in (0, 1), got {f_sky!r}")
    return 1.0 - f_sky


def _mean_csc_power(s_low: float, s_high: float, p: float) -> float:
    """Mean of (sin b)^(-2p) for sin b uniform in [s_low, s_high] (uniform on the sphere)."""
    if np.isclose(2 * p, 1.0):
        return float(np.log(s_high / s_low) / (s_high - s_low))
    return float((s_high ** (1 - 2 * p) - s_low ** (1 - 2 * p)) / ((1 - 2 * p) * (s_high - s_low)))


def latitude_power_factor(region: Region, f_sky: float, exponent: float) -> float:
    """The power of a region relative to the mean power over the sky the amplitude was measured on.

    The measurement's sky fraction ``f_sky`` is taken as |b| > b_0, sin b_0 = 1 - f_sky, for
    power ∝ csc^(2 exponent)|b|.

    Parameters
    ----------
    region : Region
        The latitude band.
    f_sky : float
        The sky fraction of the amplitude's measurement (dimensionless), in (0, 1).
    exponent : float
        p of power ∝ csc^(2p)|b| (dimensionless).

    Returns
    -------
    float
        The ratio of the region's mean power to the measured sky's (dimensionless).

    Raises
    ------
    ValueError
        If ``f_sky`` is not in (0, 1) (1 would include the Galactic plane).
    """
    s0 = _measured_sin_b(f_sky)
    s_lo, s_hi = np.sin(np.radians([region.b_low_deg, region.b_high_deg]))
    return _mean_csc_power(s_lo, s_hi, exponent) / _mean_csc_power(s0, 1.0, exponent)


def latitude_power(b_deg, f_sky: float, exponent: float) -> np.ndarray:
    """The power at Galactic latitude b relative to the mean power over the sky the amplitude was measured on.

    P(b) = csc^(2p)|b| / <csc^(2p)|b|>, the mean over the measurement's sky |b| > b_0,
    sin b_0 = 1 - ``f_sky`` (sin b uniform, as on the sphere): the law whose mean over a
    region's band is :func:`latitude_power_factor`, per direction (the full-sky maps of
    :mod:`psng.sphere.foregrounds`).

    Parameters
    ----------
    b_deg : float or array_like
        Galactic latitude b (deg), |b| in (0, 90].
    f_sky : float
        The sky fraction of the amplitude's measurement (dimensionless), in (0, 1).
    exponent : float
        p of power ∝ csc^(2p)|b| (dimensionless).

    Returns
    -------
    numpy.ndarray
        P(b) (dimensionless), the shape of ``b_deg``.

    Raises
    ------
    ValueError
        If ``f_sky`` is not in (0, 1), or a latitude is 0 (where csc|b| diverges).
    """
    s0 = _measured_sin_b(f_sky)
    s = np.abs(np.sin(np.radians(np.asarray(b_deg, dtype=float))))
    if np.any(s == 0):
        raise ValueError("latitude_power: csc|b| diverges at b = 0; freeze the law below a latitude > 0")
    return s ** (-2.0 * exponent) / _mean_csc_power(s0, 1.0, exponent)


def lognormal_moments(contrast: float) -> tuple[float, float]:
    """The skewness and excess kurtosis of a log-normal of relative rms ``contrast``.

    Parameters
    ----------
    contrast : float
        c = sigma_I / <I> (dimensionless).

    Returns
    -------
    skewness : float
        c^3 + 3c (dimensionless).
    excess_kurtosis : float
        c^8 + 6c^6 + 15c^4 + 16c^2 (dimensionless).
    """
    c2 = contrast**2
    return contrast**3 + 3 * contrast, c2**4 + 6 * c2**3 + 15 * c2**2 + 16 * c2


def lognormal_fluctuation(gaussian: np.ndarray, contrast: float) -> np.ndarray:
    """The log-normal fluctuation (I - <I>) / sigma_I of a Gaussian field.

    I / <I> = exp(s G - s^2/2), s^2 = ln(1 + contrast^2): zero mean and unit variance in
    expectation when G has unit variance.

    Parameters
    ----------
    gaussian : numpy.ndarray
        G, a field of unit variance (dimensionless).
    contrast : float
        c = sigma_I / <I> (dimensionless), >= 0; 0 returns G itself (as a float copy).

    Returns
    -------
    numpy.ndarray
        (I - <I>) / sigma_I (dimensionless), the shape of ``gaussian``.
    """
    if contrast == 0:
        return np.array(gaussian, dtype=float)
    s = np.sqrt(np.log1p(contrast**2))
    return np.expm1(s * gaussian - 0.5 * s**2) / contrast


@dataclass(frozen=True)
class RegionFields:
    """The unit-variance Gaussian fields behind the region maps, drawn once.

    ``gaussian`` of shape (n_components, n_maps, npix, npix) and each field's rms at its component's reference
    frequency, ``sigma_uk`` (n_components, n_maps), region-major (n_maps = regions x
    realisations).  :meth:`maps` turns them into foreground maps at a channel; the contrast and
    an overall amplitude factor can be changed there without drawing again (the
    ``paper_table2`` calibration, :mod:`psng.sky.foreground_calibration`).

    Parameters
    ----------
    components : tuple of ForegroundComponent
        The components, in the order of the first axis.
    regions : tuple of Region
        The regions, region-major on the second axis.
    realisations : int
        Maps per region.
    gaussian : numpy.ndarray
        Shape (n_components, n_maps, npix, npix): the unit-variance fields (dimensionless).
    sigma_uk : numpy.ndarray
        Shape (n_components, n_maps): each field's rms at its component's reference frequency
        (uK, in the amplitude's ``units``), for its region.
    """

    components: tuple
    regions: tuple
    realisations: int
    gaussian: np.ndarray
    sigma_uk: np.ndarray

    @classmethod
    def draw(
        cls,
        components: list[ForegroundComponent],
        regions: list[Region],
        patch: FlatPatch,
        seed: int,
        realisations: int,
        box_factor: int,
    ) -> RegionFields:
        """Draw the fields of every component, region and realisation.

        Each field is drawn on a periodic box ``box_factor`` times the patch side (same
        pixels) and the patch is its central block: with ``box_factor`` > 1 the modes larger
        than the patch (down to l = 360 deg / (box_factor * side)) enter as gradients, as they
        do in a patch cut from the sky, and the foreground map is not periodic on the patch
        (the periodic filters then see a step at its edges, as they would on a cut-out of real
        data).  The field of (component, region, realisation) comes from the stream
        ``(seed, "foregrounds", "sky", component, region)``: the same for every channel.

        Parameters
        ----------
        components : list of ForegroundComponent
            The components.
        regions : list of Region
            The regions, e.g. :func:`high_latitude_regions`.
        patch : psng.flatsky.FlatPatch
            The patch the maps cover.
        seed : int
            The run's master seed.
        realisations : int
            Maps per region.
        box_factor : int
            Side of the periodic box the fields are drawn on, in patch sides, >= 1.

        Returns
        -------
        RegionFields
            The fields and their rms (uK).

        Raises
        ------
        ValueError
            If ``box_factor`` < 1, or a component's ``f_sky`` is not in (0, 1)
            (:func:`latitude_power_factor`).
        """
        if box_factor < 1:
            raise ValueError(f"box_factor must be an integer >= 1, got {box_factor!r}")
        box = FlatPatch(patch.npix * int(box_factor), patch.pixel_arcmin)
        start = (box.npix - patch.npix) // 2
        cut = (slice(start, start + patch.npix), slice(start, start + patch.npix))
        n_maps = len(regions) * realisations
        gaussian = np.empty((len(components), n_maps, patch.npix, patch.npix))
        sigma_uk = np.empty((len(components), n_maps))
        for i, comp in enumerate(components):
            cl = comp.cl_uk2(box.ell)
            sigma_full = np.sqrt(box.variance_of(cl))  # uK, for the amplitude's sky fraction
            unit = np.sqrt(cl) / sigma_full
            for r, region in enumerate(regions):
                sigma = sigma_full * np.sqrt(latitude_power_factor(region, comp.f_sky, comp.latitude_exponent))
                for k in range(realisations):
                    rng = stream(seed, "foregrounds", "sky", comp.name, region.name, k)
                    gaussian[i, r * realisations + k] = inverse(box.gaussian_field_spectrum(rng, unit), box.npix)[cut]
                    sigma_uk[i, r * realisations + k] = sigma
        return cls(tuple(components), tuple(regions), int(realisations), gaussian, sigma_uk)

    @property
    def weights(self) -> np.ndarray:
        """Probability of each map: its region's weight, shared by its realisations."""
        return np.repeat([r.weight for r in self.regions], self.realisations) / self.realisations

    @property
    def names(self) -> tuple:
        """The name ``<region>/<realisation>`` of each map."""
        return tuple(f"{r.name}/{k}" for r in self.regions for k in range(self.realisations))

    def maps(self, frequency_ghz: float, contrast: float | None = None, amplitude_factor: float = 1.0) -> np.ndarray:
        """The foreground maps at a channel's frequency (Delta T / T, pixel level, before the beam).

        The sum over components of rms x ``amplitude_factor`` x the log-normal fluctuation of
        each field with the component's contrast, or ``contrast`` for every component.

        Parameters
        ----------
        frequency_ghz : float
            The channel's frequency (GHz).
        contrast : float, optional
            c = sigma_I / <I> for every component (dimensionless), >= 0; default each
            component's own.
        amplitude_factor : float, optional
            A factor on every component's rms (dimensionless, default 1).

        Returns
        -------
        numpy.ndarray
            Shape (n_maps, npix, npix), region-major (Delta T / T).

        Raises
        ------
        ValueError
            If ``contrast`` is negative.
        """
        if contrast is not None and contrast < 0:
            raise ValueError(f"contrast must be >= 0, got {contrast!r}")
        out = np.zeros(self.gaussian.shape[1:])
        for i, comp in enumerate(self.components):
            to_map = comp.thermodynamic_ratio(frequency_ghz) * 1e-6 / T_CMB_K
            c = comp.contrast if contrast is None else float(contrast)
            for j in range(out.shape[0]):
                out[j] += to_map * self.sigma_uk[i, j] * amplitude_factor * lognormal_fluctuation(self.gaussian[i, j], c)
        return out


def region_maps(
    components: list[ForegroundComponent],
    regions: list[Region],
    frequency_ghz: float,
    patch: FlatPatch,
    seed: int,
    realisations: int,
    box_factor: int,
) -> np.ndarray:
    """The foreground maps of each region at a channel's frequency (Delta T / T, before the beam).

    Pixel level, shape (len(regions) * realisations, npix, npix), region-major; the fields as
    in :meth:`RegionFields.draw`, each component with its own contrast.

    Parameters
    ----------
    components, regions, patch, seed, realisations, box_factor
        As :meth:`RegionFields.draw`.
    frequency_ghz : float
        The channel's frequency (GHz).

    Returns
    -------
    numpy.ndarray
        Shape (len(regions) * realisations, npix, npix) (Delta T / T).

    Raises
    ------
    ValueError
        As :meth:`RegionFields.draw`.
    """
    return RegionFields.draw(components, regions, patch, seed, realisations, box_factor).maps(frequency_ghz)


@dataclass(frozen=True)
class ForegroundPool:
    """The foreground maps of a channel and the probability of each.

    The maps (``maps``: (n, npix, npix), Delta T / T) and the probability of each
    (``weights``, summing to 1); a patch draws one from its own ``foregrounds`` stream.

    Parameters
    ----------
    maps : numpy.ndarray
        Shape (n, npix, npix): the maps (Delta T / T, pixel level, before the beam).
    weights : numpy.ndarray
        Shape (n,): the probability of each map, >= 0, summing to 1.
    names : tuple of str, optional
        The name of each map (``<region>/<realisation>``).

    Raises
    ------
    ValueError
        If ``maps`` is not 3-D with one map per weight, or the weights are negative or do not
        sum to 1.
    """

    maps: np.ndarray
    weights: np.ndarray
    names: tuple = ()

    def __post_init__(self):
        if self.maps.ndim != 3 or self.maps.shape[0] != len(self.weights):
            raise ValueError(f"foreground pool: {self.maps.shape[0]} maps but {len(self.weights)} weights")
        if not np.isclose(np.sum(self.weights), 1.0) or np.any(np.asarray(self.weights) < 0):
            raise ValueError(f"foreground pool: weights must be >= 0 and sum to 1, got {list(self.weights)}")

    def draw(self, rng: np.random.Generator) -> int:
        """The index of a map drawn with its weight's probability.

        Parameters
        ----------
        rng : numpy.random.Generator
            The patch's ``foregrounds`` stream.

        Returns
        -------
        int
            An index into :attr:`maps`.
        """
        return int(rng.choice(len(self.weights), p=self.weights))

    @classmethod
    def load(cls, path, channel: str | None = None) -> ForegroundPool:
        """The pool of a file written by :meth:`save` (maps and weights widened to float64).

        The file's identity and every array's SHA-256 are checked (:func:`psng.integrity.load_npz`).

        Parameters
        ----------
        path : str or pathlib.Path
            An ``.npz`` file with ``maps``, ``weights`` and ``names`` (and ``meta``).
        channel : str, optional
            The channel whose pool it must be (default None: not checked).

        Returns
        -------
        ForegroundPool
            The pool.

        Raises
        ------
        psng.integrity.IntermediateFileError
            If the file is unreadable, another channel's, or an array differs from its digest.
        """
        _, data = load_npz(path, None if channel is None else {"channel": channel}, names=("maps", "weights", "names"))
        return cls(data["maps"].astype(np.float64), data["weights"].astype(np.float64), tuple(str(n) for n in data["names"]))

    def save(self, path, identity: dict | None = None) -> None:
        """Write the pool as an uncompressed ``.npz`` file (``maps``, ``weights``, ``names``) with its identity and digests.

        Parameters
        ----------
        path : str or pathlib.Path
            The file written (numpy adds ``.npz`` where the name lacks it).
        identity : dict, optional
            Whose pool it is (:func:`psng.integrity.job_identity`: the channel and the job's
            configuration; default none), what :meth:`load` compares.
        """
        # uncompressed: read by every job
        save_npz(path, identity or {}, maps=self.maps, weights=self.weights, names=np.array(self.names))
