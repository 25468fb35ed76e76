"""One-point statistics of maps: cumulants, skewness (eq. 8) and kurtosis (eq. 9).

k2 = mu2, k3 = mu3, k4 = mu4 - 3 mu2^2 over the pixels; s = mu3 / sigma^3, k = mu4 / sigma^4 (3
for a Gaussian).  The power sums are taken by the compiled kernel ``psng.filters._moments`` where
it was built, else in numpy (:data:`KERNEL` says which); how they are summed: ``docs/models.md``,
"Beam, wavelets and optimal scales".
"""

from __future__ import annotations

import functools

import numpy as np

try:
    from psng.filters import _moments as _compiled
except ImportError:  # built without a C compiler (setup.py: the extension is optional)
    _compiled = None

__all__ = ["STATISTICS", "KERNEL", "cumulants", "moments", "moments_of_each", "from_moments", "crop_border"]

#: Which kernel computes the power sums: "compiled" (psng.filters._moments) or "numpy".
KERNEL = "numpy" if _compiled is None else "compiled"

#: Names of the statistics returned by :func:`cumulants`, in order.
STATISTICS = ("k2", "k3", "k4", "skewness", "kurtosis")

#: Centre explicitly when mean^2 exceeds this fraction of the mean square.
_CENTRE_ABOVE = 1e-4


def crop_border(maps: np.ndarray, border: int) -> np.ndarray:
    """Drop ``border`` pixels on each side of the last two axes.

    Parameters
    ----------
    maps : numpy.ndarray
        Maps, shape ``(..., rows, cols)``, any units.
    border : int
        Pixels dropped on each side, >= 0.

    Returns
    -------
    numpy.ndarray
        A view, shape ``(..., rows - 2 border, cols - 2 border)`` (``maps`` itself for 0).

    Raises
    ------
    ValueError
        If ``border`` is negative or leaves no pixels.

    Examples
    --------
    >>> import numpy as np
    >>> crop_border(np.zeros((8, 8)), 2).shape
    (4, 4)
    """
    if border < 0:
        raise ValueError(f"border must be >= 0, got {border}")
    if border == 0:
        return maps
    if 2 * border >= min(maps.shape[-2:]):
        raise ValueError(f"border {border} leaves no pixels in a {maps.shape[-2:]} map")
    return maps[..., border:-border, border:-border]


#: Elements per block of the numpy power sums: a block and its square in float64 (2 x 128 KiB)
#: stay in a core's cache while the four sums read them.
_BLOCK = 16384


def _power_sums(x: np.ndarray, shift: float = 0.0) -> tuple[float, float, float, float]:
    """sum y, sum y^2, sum y^3, sum y^4 of y = x - shift over the contiguous vector ``x`` (any
    float precision), block by block in float64: each block is staged (cast, shifted) into a
    float64 scratch, then one (pairwise) sum, one square and three BLAS dot products."""
    n = x.size
    block, square = _scratch(min(n, _BLOCK))
    s1 = s2 = s3 = s4 = 0.0
    for start in range(0, n, _BLOCK):
        chunk = x[start : start + _BLOCK]
        y, sq = block[: chunk.size], square[: chunk.size]
        np.copyto(y, chunk)
        if shift:
            y -= shift  # in float64 (subtracting from a float32 block would round to float32)
        np.multiply(y, y, out=sq)
        s1 += float(y.sum())  # Python floats: numpy scalar arithmetic would cost more than the sums
        s2 += float(y @ y)
        s3 += float(sq @ y)
        s4 += float(sq @ sq)
    return s1, s2, s3, s4


def _moments_numpy(x: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` with the central moments mu2, mu3, mu4 of the contiguous vector ``x`` from
    its power sums, accumulated in float64 (:func:`_power_sums`); a map whose mean is not small
    beside its rms is summed again about that mean: the computation of psng.filters._moments, in numpy.
    These maps do not fit in a core's cache: memory traffic, not arithmetic, sets the cost,
    hence one read of the map per pass and cache-sized float64 blocks."""
    n = x.size
    s1, s2, s3, s4 = _power_sums(x)
    mean, e2 = s1 / n, s2 / n
    if mean * mean > _CENTRE_ABOVE * e2:
        shift = mean
        s1, s2, s3, s4 = _power_sums(x, shift)
        mean, e2 = s1 / n, s2 / n
    e3, e4 = s3 / n, s4 / n
    out[0] = e2 - mean**2
    out[1] = e3 - 3.0 * mean * e2 + 2.0 * mean**3
    out[2] = e4 - 4.0 * mean * e3 + 6.0 * mean**2 * e2 - 3.0 * mean**4


@functools.lru_cache(maxsize=8)
def _scratch(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Two float64 scratch vectors of length ``n`` (a staged block and its square), reused: no
    allocation per map."""
    return np.empty(n), np.empty(n)


def moments(maps: np.ndarray, border: int = 0) -> np.ndarray:
    """The central moments mu2, mu3, mu4 of each map over its last two axes.

    ``border`` pixels per side are left out.  The result has shape ``maps.shape[:-2] + (3,)``,
    accumulated in float64 whatever the maps' precision (float32 or float64 maps are read as
    they are; other types are converted to float64).

    Parameters
    ----------
    maps : numpy.ndarray
        Maps, shape ``(..., rows, cols)``, in any units u (here Delta T / T).
    border : int, optional
        Pixels left out on each side (default 0).

    Returns
    -------
    numpy.ndarray
        mu2, mu3, mu4 on the last axis (u^2, u^3, u^4: (Delta T / T)^m), float64.

    Raises
    ------
    ValueError
        If ``border`` is negative or leaves no pixels (:func:`crop_border`).

    Examples
    --------
    >>> import numpy as np
    >>> [float(m) for m in moments(np.array([[0.0, 1.0], [2.0, 5.0]]))]  # mean 2
    [3.5, 4.5, 24.5]
    """
    x = crop_border(np.asarray(maps), border)
    lead, (rows, cols) = x.shape[:-2], x.shape[-2:]
    if x.dtype != np.float32 and x.dtype != np.float64:
        x = x.astype(np.float64)
    if x.strides[-1] != x.itemsize:  # rows must be contiguous
        x = np.ascontiguousarray(x)
    stack = x.reshape(-1, rows, cols)
    result = np.empty((stack.shape[0], 3))
    if _compiled is not None:
        _compiled.central_moments(stack, result, _CENTRE_ABOVE)
    else:
        for i in range(stack.shape[0]):
            _moments_numpy(np.ascontiguousarray(stack[i]).reshape(-1), result[i])
    return result.reshape(lead + (3,))


def moments_of_each(maps) -> np.ndarray:
    """:func:`moments` of each map of a sequence of 2-D maps of any sizes (the bands of a DWT).

    The same numbers as :func:`moments`, with one kernel call per map and none of
    :func:`moments`' handling (a few microseconds a map, as much as the sums of a small band).

    Parameters
    ----------
    maps : sequence of numpy.ndarray
        2-D maps, each of its own shape, in any units u (here Delta T / T).

    Returns
    -------
    numpy.ndarray
        Shape ``(len(maps), 3)``: mu2, mu3, mu4 of each map (u^2, u^3, u^4), float64.

    Examples
    --------
    >>> import numpy as np
    >>> moments_of_each([np.array([[0.0, 1.0], [2.0, 5.0]]), np.ones((3, 5))]).tolist()
    [[3.5, 4.5, 24.5], [0.0, 0.0, 0.0]]
    """
    out = np.empty((len(maps), 3))
    for i, m in enumerate(maps):
        if _compiled is not None and m.ndim == 2 and m.dtype in (np.float32, np.float64) and m.strides[-1] == m.itemsize:
            _compiled.central_moments(m[np.newaxis], out[i], _CENTRE_ABOVE)
        else:
            out[i] = moments(m)
    return out


def from_moments(central: np.ndarray) -> np.ndarray:
    """The cumulants k2, k3, k4, skewness (eq. 8) and kurtosis (eq. 9) from central moments.

    k2 = mu2, k3 = mu3, k4 = mu4 - 3 mu2^2, s = mu3 / mu2^(3/2), k = mu4 / mu2^2; a map of zero
    variance gives inf or nan for s and k (no warning).

    Parameters
    ----------
    central : array_like
        mu2, mu3, mu4 on the last axis, shape ``(..., 3)`` (u^2, u^3, u^4 for maps in units u,
        here Delta T / T).

    Returns
    -------
    numpy.ndarray
        Shape ``(..., 5)``, in the order of :data:`STATISTICS`: k2 (u^2), k3 (u^3), k4 (u^4),
        skewness and kurtosis (dimensionless; kurtosis 3 for a Gaussian).

    Examples
    --------
    The central moments of a unit Gaussian (mu4 = 3 mu2^2):

    >>> from_moments([1.0, 0.0, 3.0]).tolist()
    [1.0, 0.0, 0.0, 0.0, 3.0]
    """
    central = np.asarray(central, dtype=np.float64)
    m2, m3, m4 = central[..., 0], central[..., 1], central[..., 2]
    out = np.empty(central.shape[:-1] + (len(STATISTICS),))
    out[..., 0] = m2
    out[..., 1] = m3
    out[..., 2] = m4 - 3.0 * m2 * m2
    with np.errstate(divide="ignore", invalid="ignore"):
        out[..., 3] = m3 / m2**1.5
        out[..., 4] = m4 / (m2 * m2)
    return out


def cumulants(maps: np.ndarray, border: int = 0) -> np.ndarray:
    """The statistics of each map over its last two axes, less ``border`` pixels per side.

    Returns an array of shape ``maps.shape[:-2] + (5,)`` holding k2, k3, k4, skewness and
    kurtosis (see :data:`STATISTICS`): :func:`from_moments` of :func:`moments`.

    Parameters
    ----------
    maps : numpy.ndarray
        Maps, shape ``(..., rows, cols)``, in any units u (here Delta T / T).
    border : int, optional
        Pixels left out on each side (default 0).

    Returns
    -------
    numpy.ndarray
        Shape ``maps.shape[:-2] + (5,)``: k2 (u^2), k3 (u^3), k4 (u^4), skewness (eq. 8) and
        kurtosis (eq. 9) (dimensionless).

    Raises
    ------
    ValueError
        If ``border`` is negative or leaves no pixels (:func:`crop_border`).

    Examples
    --------
    >>> import numpy as np
    >>> dict(zip(STATISTICS, (round(float(v), 6) for v in cumulants(np.array([[0.0, 1.0], [2.0, 5.0]])))))
    {'k2': 3.5, 'k3': 4.5, 'k4': -12.25, 'skewness': 0.687243, 'kurtosis': 2.0}

    A Gaussian map: skewness near 0, kurtosis near 3 (to the scatter of 65536 pixels):

    >>> k = cumulants(np.random.default_rng(0).standard_normal((256, 256)))
    >>> print(f"{k[3]:.2f} {k[4]:.2f}")
    -0.01 3.02
    """
    return from_moments(moments(maps, border))
