"""The rows a patch records: one :class:`Product` per component, filter and scale.

:data:`OUTPUTS`: what each set records (the ``optimal`` or ``fit`` wavelet scales); :data:`DWT_SETS`: the sets
whose total map also gets the Daubechies transform.  The filters: ``docs/models.md``, "Beam, wavelets and optimal scales".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psng.filters.statistics import moments_of_each
from psng.labels import DWT_SETS, MHW_ORDERS, SIM_SETS, mhw_label, mhw_order

__all__ = ["OUTPUTS", "DWT_BANDS", "Product", "products_for", "fft_count", "dwt_levels", "dwt_moments"]

#: component -> wavelet scales recorded (None: only ``pixel`` and ``beam``), per set.
OUTPUTS = {
    # null distribution (thresholds), covariance C and D, mean noise contribution
    "gaussian": {"total": "fit", "cmb": None, "noise": "fit"},
    # power of the tests at the optimal scales (Table 1)
    "power": {"total": "optimal", "cmb": None, "noise": None, "foregrounds": None, "sources": None},
    # the cumulant fit and the source-only cumulants (Tables 2-5)
    "fit": {"total": "fit", "cmb": None, "noise": None, "foregrounds": None, "sources": "fit"},
}


#: Detail bands of a 2-D DWT level, in PyWavelets' order (cH, cV, cD).
DWT_BANDS = ("h", "v", "d")


def dwt_levels(npix: int, wavelet: str) -> int:
    """Levels of a periodic DWT of an ``npix``-wide map: as many as PyWavelets allows.

    Parameters
    ----------
    npix : int
        The side of the map (pixels).
    wavelet : str
        A PyWavelets Daubechies wavelet (``"db2"``: 4 taps, ``"db4"``: 8).

    Returns
    -------
    int
        ``pywt.dwt_max_level`` of the side for the wavelet's filter length (0: none).

    Raises
    ------
    ValueError
        If PyWavelets knows no such wavelet.

    Examples
    --------
    >>> from psng.simulation.products import dwt_levels
    >>> dwt_levels(256, "db2"), dwt_levels(256, "db4")
    (6, 5)
    """
    import pywt

    try:
        w = pywt.Wavelet(wavelet)
    except ValueError as err:
        raise ValueError(f"unknown Daubechies wavelet {wavelet!r} (PyWavelets names such as 'db2', 'db4')") from err
    return pywt.dwt_max_level(npix, w.dec_len)


@dataclass(frozen=True)
class Product:
    """One statistic row per patch: a component under a filter at a scale.

    Parameters
    ----------
    component : str
        ``total``, ``cmb``, ``noise``, ``foregrounds`` or ``sources``.
    filter : str
        ``pixel``, ``beam``, ``mhw1`` ... ``mhw3`` or a Daubechies wavelet (``db2`` ...).
    scale_arcmin : float, optional
        The wavelet scale R (arcmin); None for ``pixel``, ``beam`` and DWT rows.
    scale_offset_arcmin : float, optional
        R - R_opt (arcmin), 0 at the optimal scale; None where there is no scale.
    dwt_level : int, optional
        The DWT level, 1 the finest; None but for DWT rows.
    dwt_band : str, optional
        The DWT detail band, ``h``, ``v`` or ``d``; None but for DWT rows.
    """

    component: str
    filter: str
    scale_arcmin: float | None = None
    scale_offset_arcmin: float | None = None
    dwt_level: int | None = None
    dwt_band: str | None = None

    @property
    def is_dwt(self) -> bool:
        """Whether the row is a DWT level and band of the observed total map."""
        return self.dwt_level is not None

    @property
    def in_fourier(self) -> bool:
        """Whether the row is computed by a Fourier transfer and an inverse FFT.

        The rest are real-space maps (every "pixel" row, the noise "beam" row, which is the
        noise as drawn, and the DWT rows, computed from the observed total map).
        """
        return self.filter != "pixel" and not self.is_dwt and not (self.component == "noise" and self.filter == "beam")

    @property
    def mhw_order(self) -> int | None:
        """The order n of an MHWn row (1, 2 or 3); None for the other filters."""
        return mhw_order(self.filter) if self.filter.startswith("mhw") else None


def products_for(
    sim_set: str,
    has_sources: bool,
    scales: dict,
    has_foregrounds: bool = False,
    daubechies=(),
    npix: int | None = None,
    outputs: dict | None = None,
) -> list[Product]:
    """The rows recorded per patch in ``sim_set``.

    Per component (sources and foregrounds only where the job has them), its ``pixel`` and
    ``beam`` rows and the MHW1-3 rows at the scales :data:`OUTPUTS` names; in the
    :data:`DWT_SETS`, the total's DWT rows of each wavelet, level and band.

    Parameters
    ----------
    sim_set : str
        The simulation set, a key of :data:`OUTPUTS`.
    has_sources : bool
        Whether the job has sources (a flux limit).
    scales : dict
        ``"mhw1"`` .. ``"mhw3"`` -> ``{"scale_arcmin": R_opt, "fit_scales_arcmin": [...]}``
        (arcmin), as written by the optimal-scale rule.
    has_foregrounds : bool, optional
        Whether the job has Galactic foregrounds (default False).
    daubechies : sequence of str, optional
        The DWT wavelets of the :data:`DWT_SETS` (PyWavelets names; default none).
    npix : int, optional
        The patch side (pixels), which sets the DWTs' number of levels; needed with
        ``daubechies`` in a DWT set.
    outputs : dict, optional
        Component -> scales (``None``, ``"optimal"`` or ``"fit"``), as in :data:`OUTPUTS`:
        replaces the set's own, for a job that needs fewer rows (default the set's).

    Returns
    -------
    list of Product
        The rows, in the order of the job's table.

    Raises
    ------
    ValueError
        If ``sim_set`` is unknown, or a wavelet is unknown (:func:`dwt_levels`).
    """
    if sim_set not in OUTPUTS:
        raise ValueError(f"unknown sim_set {sim_set!r} (known: {SIM_SETS})")
    out = []
    for component, which in (OUTPUTS[sim_set] if outputs is None else outputs).items():
        if (component == "sources" and not has_sources) or (component == "foregrounds" and not has_foregrounds):
            continue
        out += [Product(component, "pixel"), Product(component, "beam")]
        if which is None:
            continue
        for n in MHW_ORDERS:
            entry = scales[mhw_label(n)]
            r_opt = float(entry["scale_arcmin"])
            chosen = [r_opt] if which == "optimal" else [float(r) for r in entry["fit_scales_arcmin"]]
            out += [Product(component, mhw_label(n), r, round(r - r_opt, 9)) for r in chosen]
    if sim_set in DWT_SETS:
        for wavelet in daubechies:
            for level in range(1, dwt_levels(npix, wavelet) + 1):
                out += [Product("total", wavelet, dwt_level=level, dwt_band=band) for band in DWT_BANDS]
    return out


def fft_count(products: list[Product]) -> dict:
    """The real 2-D FFTs that one patch of a job with these rows costs (:func:`psng.simulation.simulate.simulate_chunk`).

    ``forward``: the CMB's white noise, the noise map and the sources' map; ``inverse``: the
    CMB pixel map and one per Fourier row, less the foreground rows (the maps of the pool are
    transformed once per job, not per patch).

    Parameters
    ----------
    products : list of Product
        The job's rows (:func:`products_for`).

    Returns
    -------
    dict
        ``forward`` and ``inverse`` (FFTs per patch), and ``forward_per_case`` and
        ``inverse_per_case``: those that depend on the case (the sources and the total), the
        rest being the same in every case of a set.
    """
    components = {p.component for p in products}
    has_sources = "sources" in components
    inverse_case = sum(p.in_fourier for p in products if p.component in ("total", "sources"))
    return {
        "forward": 2 + has_sources,
        "inverse": 1 + sum(p.in_fourier for p in products if p.component != "foregrounds"),
        "forward_per_case": int(has_sources),
        "inverse_per_case": inverse_case,
    }


def dwt_moments(sky_map: np.ndarray, wavelet: str) -> dict:
    """Central moments mu2, mu3, mu4 of the detail coefficients of a periodic 2-D DWT of ``sky_map``.

    PyWavelets' ``wavedec2`` in ``periodization`` mode, as many levels as :func:`dwt_levels`.

    Parameters
    ----------
    sky_map : numpy.ndarray
        A square map (Delta T / T), shape (npix, npix).
    wavelet : str
        A PyWavelets Daubechies wavelet (``"db2"`` ...).

    Returns
    -------
    dict
        (level, band) -> mu2, mu3, mu4 of the band's coefficients (the transform is orthonormal:
        (Delta T / T)^2, ^3, ^4), shape (3,); level 1 is the finest, bands :data:`DWT_BANDS`
        (cH, cV, cD).
    """
    import pywt

    coeffs = pywt.wavedec2(sky_map, wavelet, mode="periodization", level=dwt_levels(sky_map.shape[0], wavelet))
    n = len(coeffs) - 1  # coeffs[1] is the coarsest level's (cH, cV, cD)
    bands = [(n - k, band, c) for k in range(n) for band, c in zip(DWT_BANDS, coeffs[1 + k], strict=True)]
    central = moments_of_each([c for _, _, c in bands])
    return {(level, band): central[j] for j, (level, band, _) in enumerate(bands)}
