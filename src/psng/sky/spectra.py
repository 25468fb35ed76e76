"""The CMB temperature power spectrum from CAMB, for the paper's WMAP first-year model.

C_l are CAMB's raw C_l of Delta T / T, in (Delta T / T)^2 sr as :mod:`psng.flatsky`'s P(k).  The
cosmology and its mapping to CAMB's parameters: ``docs/models.md``, "CMB".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from psng.units import T_CMB_K

__all__ = ["WMAP1_A_TO_AS", "camb_lensed_tt", "patch_spectrum", "write_cl", "read_cl"]

#: Delta^2_R(k = 0.05 / Mpc) per unit of the WMAP-1 amplitude A (Verde et al. 2003).
WMAP1_A_TO_AS = 2.95e-9


def camb_lensed_tt(cosmology: dict, lmax: int) -> np.ndarray:
    """The lensed TT C_l in (Delta T / T)^2 for l = 0..lmax from CAMB.

    ``cosmology`` keys: ombh2, omh2, h, ns, tau, amplitude (WMAP-1 A).

    Parameters
    ----------
    cosmology : dict
        The ``cosmology`` block: ``ombh2`` (Omega_b h^2), ``omh2`` (Omega_m h^2), ``h``
        (H_0 / 100 km s^-1 Mpc^-1), ``ns``, ``tau`` and ``amplitude`` (WMAP-1 A), all
        dimensionless.
    lmax : int
        The highest multipole.

    Returns
    -------
    numpy.ndarray
        C_l for l = 0 ... lmax ((Delta T / T)^2 sr), 0 at l = 0, 1.

    Raises
    ------
    RuntimeError
        If CAMB returns fewer multipoles than asked for.
    """
    import camb

    pars = camb.set_params(
        H0=100.0 * cosmology["h"],
        ombh2=cosmology["ombh2"],
        omch2=cosmology["omh2"] - cosmology["ombh2"],
        mnu=0.0,
        num_massive_neutrinos=0,
        omk=0.0,
        tau=cosmology["tau"],
        As=WMAP1_A_TO_AS * cosmology["amplitude"],
        ns=cosmology["ns"],
        pivot_scalar=0.05,
        TCMB=T_CMB_K,
        lmax=lmax,
        lens_potential_accuracy=1,
    )
    results = camb.get_results(pars)
    cls = results.get_cmb_power_spectra(pars, CMB_unit=None, raw_cl=True, spectra=["lensed_scalar"])
    cl = np.asarray(cls["lensed_scalar"][: lmax + 1, 0], dtype=float)
    if cl.size < lmax + 1:
        raise RuntimeError(f"CAMB returned C_l up to l = {cl.size - 1}, asked for {lmax}")
    cl[:2] = 0.0
    return cl


def patch_spectrum(patch, cosmology: dict) -> tuple[np.ndarray, str]:
    """The lensed TT C_l of ``cosmology`` to the corner of ``patch``'s Fourier grid.

    The spectrum reaches 10 beyond the grid's largest multipole; the header line says what it
    is (rule cmb_spectrum).

    Parameters
    ----------
    patch : psng.flatsky.FlatPatch
        The flat patch whose Fourier grid the spectrum must cover.
    cosmology : dict
        The ``cosmology`` block (:func:`camb_lensed_tt`).

    Returns
    -------
    cl : numpy.ndarray
        C_l in (Delta T / T)^2 (sr) for l = 0 ... ceil(l_max) + 10.
    header : str
        The file header: units, source and cosmology.
    """
    import math
    import time

    lmax = math.ceil(patch.ell_max) + 10
    t0 = time.perf_counter()
    cl = camb_lensed_tt(cosmology, lmax)
    print(f"CAMB lensed TT to l = {lmax} in {time.perf_counter() - t0:.1f} s; cosmology {cosmology}")
    return cl, f"lensed TT C_l, (Delta T / T)^2, CAMB; cosmology {cosmology}"


def write_cl(path: str | Path, cl: np.ndarray, header: str = "") -> None:
    """Write C_l as two columns (l, C_l) with a comment header.

    Parameters
    ----------
    path : str or pathlib.Path
        The text file written.
    cl : numpy.ndarray
        C_l for l = 0, 1, ... ((Delta T / T)^2 sr), written to 11 significant figures.
    header : str, optional
        Comment lines above the column names (default none).
    """
    ell = np.arange(cl.size)
    np.savetxt(path, np.column_stack([ell, cl]), fmt=["%d", "%.10e"], header=f"{header}\nell cl_tt_dt_over_t_squared")


def read_cl(path: str | Path) -> np.ndarray:
    """Read C_l written by :func:`write_cl`; index = l.

    Parameters
    ----------
    path : str or pathlib.Path
        The file of :func:`write_cl`.

    Returns
    -------
    numpy.ndarray
        C_l for l = 0, 1, ... ((Delta T / T)^2 sr).

    Raises
    ------
    ValueError
        If the l column is not 0, 1, 2, ...

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = pathlib.Path(tmp.name, "cl.txt")
    >>> write_cl(path, np.array([0.0, 0.0, 1.234567890123e-10]), header="an example")
    >>> read_cl(path).tolist()  # to 11 significant figures
    [0.0, 0.0, 1.2345678901e-10]
    >>> tmp.cleanup()
    """
    data = np.loadtxt(path)
    ell = data[:, 0].astype(int)
    if not np.array_equal(ell, np.arange(ell.size)):
        raise ValueError(f"{path}: the l column must be 0, 1, 2, ...")
    return data[:, 1]
