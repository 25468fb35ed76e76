"""HEALPix FITS files: a map's header, its pixels (all, or a few read in place), writing a map.

The map's units (:data:`UNITS`) are converted to Delta T / T on reading; unobserved pixels
(healpy's UNSEEN, NaN) are NaN.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from psng.units import T_CMB_K

__all__ = ["UNITS", "MapFileError", "read_header", "read_map", "to_delta_t_over_t", "write_map", "PixelFile"]

#: Units a map (and its rms map) may be in: CMB thermodynamic kelvin, or Delta T / T.
UNITS = ("K_CMB", "dT_T")
#: A HEALPix pixel of the map counts as unobserved if it holds healpy's UNSEEN or NaN.
_UNSEEN = -1.6375e30


class MapFileError(ValueError):
    """A map file that cannot be analysed (not found, not HEALPix): ``path: reason``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    reason : str
        What is wrong with it.
    """

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = path, reason


def read_header(path: str | Path) -> dict:
    """The HEALPix header of a FITS map, read without the data (astropy).

    Parameters
    ----------
    path : str or pathlib.Path
        The FITS file.

    Returns
    -------
    dict
        ``nside`` (int), ``ordering`` (``"RING"`` or ``"NESTED"``), ``coordsys`` (``COORDSYS``,
        upper case; ``"G"`` where absent) and ``explicit`` (bool: an explicit, partial-sky
        index scheme) of the first HEALPix extension.

    Raises
    ------
    MapFileError
        If the file is not found, is not FITS, has no HEALPix extension, or its ordering or
        nside is invalid.
    """
    from astropy.io import fits

    path = Path(path)
    if not path.is_file():
        raise MapFileError(path, "file not found")
    try:
        with fits.open(path, memmap=True) as hdus:
            for hdu in hdus[1:]:
                head = hdu.header
                if str(head.get("PIXTYPE", "")).strip().upper() != "HEALPIX":
                    continue
                nside = int(head.get("NSIDE", 0))
                ordering = str(head.get("ORDERING", "")).strip().upper()
                if ordering not in ("RING", "NESTED"):
                    raise MapFileError(path, f"HEALPix ORDERING {ordering!r} is neither RING nor NESTED")
                if nside < 1 or nside & (nside - 1):
                    raise MapFileError(path, f"HEALPix NSIDE {nside} is not a power of 2")
                explicit = str(head.get("INDXSCHM", "IMPLICIT")).strip().upper() == "EXPLICIT"
                return dict(nside=nside, ordering=ordering, coordsys=str(head.get("COORDSYS", "G")).strip().upper(), explicit=explicit)
    except OSError as err:
        raise MapFileError(path, f"not a FITS file ({err})") from None
    raise MapFileError(path, "no HEALPix extension (no binary table with PIXTYPE = 'HEALPIX')")


def to_delta_t_over_t(values: np.ndarray, units: str) -> np.ndarray:
    """Delta T / T from ``units`` (:data:`UNITS`), T_CMB = :data:`psng.units.T_CMB_K`.

    Parameters
    ----------
    values : numpy.ndarray
        Map values in ``units``.
    units : str
        ``"K_CMB"`` (CMB thermodynamic kelvin) or ``"dT_T"`` (Delta T / T already).

    Returns
    -------
    numpy.ndarray
        The values in Delta T / T (``values`` itself for ``"dT_T"``).

    Raises
    ------
    ValueError
        If ``units`` is not one of :data:`UNITS`.
    """
    if units == "K_CMB":
        return values / T_CMB_K
    if units == "dT_T":
        return values
    raise ValueError(f"units {units!r} not known (known: {', '.join(UNITS)})")


def read_map(path: str | Path, units: str | None = None) -> np.ndarray:
    """The first field of a HEALPix FITS map in RING order, unobserved pixels as NaN.

    A NESTED map is reordered as its header says; unobserved pixels (UNSEEN, NaN) become NaN.

    Parameters
    ----------
    path : str or pathlib.Path
        The FITS file.
    units : str, optional
        The map's units (:data:`UNITS`), converted to Delta T / T; default None: as stored.

    Returns
    -------
    numpy.ndarray
        The map, float64, RING, shape (12 nside^2,): Delta T / T where ``units`` is given.

    Raises
    ------
    MapFileError
        If the file is not a HEALPix FITS map (:func:`read_header`).
    ValueError
        If ``units`` is unknown (:func:`to_delta_t_over_t`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from psng.sphere.fitsio import read_map, write_map
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_map(Path(tmp) / "map.fits", np.full(12 * 16**2, 1e-5), units="dT_T", nest=True)
    ...     m = read_map(path, units="dT_T")
    >>> m.size, float(m[0])
    (3072, 1e-05)
    """
    import healpy as hp

    read_header(path)
    values = np.asarray(hp.read_map(str(path), field=0, nest=False, dtype=np.float64), dtype=np.float64)
    values = np.where(np.isclose(values, _UNSEEN, rtol=1e-5) | ~np.isfinite(values), np.nan, values)
    return values if units is None else to_delta_t_over_t(values, units)


def write_map(path, sky: np.ndarray, *, units: str = "K_CMB", nest: bool = False):
    """Write a Delta T / T RING map as a Galactic HEALPix FITS file in ``units`` and ordering.

    Parameters
    ----------
    path : str or pathlib.Path
        The file written (its directory created; an existing file overwritten).
    sky : numpy.ndarray
        The map (Delta T / T), RING.
    units : str, optional
        The file's units, ``"K_CMB"`` (default) or ``"dT_T"``.
    nest : bool, optional
        Whether the file is NESTED (default False: RING).

    Returns
    -------
    str or pathlib.Path
        ``path``.

    Examples
    --------
    A round trip through a file (nside 16), in K_CMB on disk and Delta T / T in memory:

    >>> import tempfile
    >>> from pathlib import Path
    >>> import numpy as np
    >>> from psng.sphere.fitsio import read_header, read_map, write_map
    >>> sky = np.linspace(-1e-5, 1e-5, 12 * 16**2)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = write_map(Path(tmp) / "map.fits", sky, units="K_CMB")
    ...     header, back = read_header(path), read_map(path, units="K_CMB")
    >>> header
    {'nside': 16, 'ordering': 'RING', 'coordsys': 'G', 'explicit': False}
    >>> bool(np.allclose(back, sky, rtol=1e-12, atol=0))
    True
    """
    import healpy as hp

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    values = sky * T_CMB_K if units == "K_CMB" else to_delta_t_over_t(sky, "dT_T")
    if nest:
        values = hp.reorder(values, r2n=True)
    hp.write_map(str(path), values, nest=nest, coord="G", overwrite=True, dtype=np.float64)
    return path


class PixelFile:
    """The first field of a HEALPix FITS map, read at given pixels of its own ordering.

    An uncompressed implicit map is read row by row (``os.pread`` of the binary table's rows
    that hold the pixels asked for: a range of pixels is a range of rows, of one pixel or of
    e.g. 1024 as healpy writes them); a compressed or explicit (partial-sky) map is read whole
    with healpy, in its own ordering.  Unobserved pixels (UNSEEN, NaN) are NaN.  A context
    manager: leaving it closes the file.

    Parameters
    ----------
    path : pathlib.Path
        The FITS file.
    header : dict
        Its header (:func:`read_header`).
    """

    def __init__(self, path: Path, header: dict):
        self.path, self.header = path, header
        self.nest = header["ordering"] == "NESTED"
        self._fd = self._all = None
        from astropy.io import fits

        with open(path, "rb") as stream:
            magic = stream.read(3)
        with fits.open(path, memmap=True) as hdus:
            hdu = next(h for h in hdus[1:] if str(h.header.get("PIXTYPE", "")).strip().upper() == "HEALPIX")
            record = hdu.columns.dtype.newbyteorder(">")
            column = hdu.columns[0]
            self._name, self._rows = hdu.columns.names[0], int(hdu.header["NAXIS2"])
            self._scale = (column.bscale or 1.0, column.bzero or 0.0)
            self._offset = hdu.fileinfo()["datLoc"]
        whole = header["explicit"] or magic[:2] == b"\x1f\x8b" or magic == b"BZh" or record.itemsize != hdu.header["NAXIS1"]
        if whole:
            import healpy as hp

            self._all = np.asarray(hp.read_map(str(path), field=0, nest=self.nest, dtype=np.float64), dtype=np.float64)
            return
        self._record = record
        self._per = int(np.prod(record[self._name].shape, dtype=np.int64))
        self._fd = os.open(path, os.O_RDONLY)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def _read_rows(self, first: int, stop: int) -> np.ndarray:
        """The values of rows first ... stop - 1, float64, flat."""
        size = self._record.itemsize
        data = os.pread(self._fd, (stop - first) * size, self._offset + first * size)
        values = np.frombuffer(data, dtype=self._record)[self._name].astype(np.float64).reshape(-1)
        return values * self._scale[0] + self._scale[1] if self._scale != (1.0, 0.0) else values

    def at(self, pixels: np.ndarray, nest: bool | None = None) -> np.ndarray:
        """The values at ``pixels``, unobserved pixels NaN.

        Parameters
        ----------
        pixels : numpy.ndarray
            Pixel indices, of the ordering ``nest``.
        nest : bool, optional
            Whether ``pixels`` are NESTED indices (default None: the file's ordering).

        Returns
        -------
        numpy.ndarray
            The map's values there, float64, in its units.
        """
        pixels = np.asarray(pixels, dtype=np.int64)
        if nest is not None and nest != self.nest:
            import healpy as hp

            pixels = (hp.nest2ring if nest else hp.ring2nest)(self.header["nside"], pixels)
        if self._all is not None:
            values = self._all[pixels]
        else:
            rows, inverse = np.unique(pixels // self._per, return_inverse=True)
            breaks = np.flatnonzero(np.diff(rows) > 1) + 1  # runs of consecutive rows, one read each
            runs = np.split(rows, breaks)
            block = np.concatenate([self._read_rows(int(run[0]), int(run[-1]) + 1) for run in runs]).reshape(rows.size, self._per)
            values = block[inverse, pixels % self._per]
        return np.where(np.isclose(values, _UNSEEN, rtol=1e-5) | ~np.isfinite(values), np.nan, values)

    def any_observed(self) -> bool:
        """Whether any pixel of the whole map is observed (read in blocks of rows).

        Returns
        -------
        bool
            True if a pixel holds neither UNSEEN nor NaN.
        """
        if self._all is not None:
            return bool(np.isfinite(self._all).any())
        step = max(1, (1 << 22) // self._per)
        for first in range(0, self._rows, step):
            block = self._read_rows(first, min(first + step, self._rows))
            if np.any(np.isfinite(block) & ~np.isclose(block, _UNSEEN, rtol=1e-5)):
                return True
        return False
