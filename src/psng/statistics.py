"""One-point statistics of maps: cumulants, skewness (eq. 8) and kurtosis (eq. 9).

k2 = mu2, k3 = mu3, k4 = mu4 - 3 mu2^2 (sample central moments over the pixels, the
convention of the paper's section 2), skewness s = mu3 / sigma^3, kurtosis k = mu4 / sigma^4
(3 for a Gaussian).

The central moments are computed from the power sums sum x^p (BLAS dot products, one pass
each, into reused scratch vectors) and the exact binomial conversion; a map whose mean is not
small beside its rms is centred first, so the conversion never loses precision.  Hot loops
collect :func:`moments` per map and convert them all at once with :func:`from_moments`.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["STATISTICS", "cumulants", "moments", "from_moments", "crop_border"]

#: Names of the statistics returned by :func:`cumulants`, in order.
STATISTICS = ("k2", "k3", "k4", "skewness", "kurtosis")

#: Centre explicitly when mean^2 exceeds this fraction of the mean square.
_CENTRE_ABOVE = 1e-4


def crop_border(maps: np.ndarray, border: int) -> np.ndarray:
    """Drop ``border`` pixels on each side of the last two axes."""
    if border < 0:
        raise ValueError(f"border must be >= 0, got {border}")
    if border == 0:
        return maps
    if 2 * border >= min(maps.shape[-2:]):
        raise ValueError(f"border {border} leaves no pixels in a {maps.shape[-2:]} map")
    return maps[..., border:-border, border:-border]


def _moments_1d(x: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` with the central moments mu2, mu3, mu4 of the contiguous float64 vector
    ``x``: a (pairwise) sum, three BLAS dot products (x.x, x^2.x, x^2.x^2) and one square, into
    scratch vectors.  Few passes over few arrays: these maps do not fit in a core's cache, and
    memory traffic, not arithmetic, sets the cost."""
    n = x.size
    square, centred, _ = _scratch(n)
    mean = float(x.sum()) / n  # Python floats: numpy scalar arithmetic would cost more than the dots
    e2 = float(x @ x) / n
    if mean * mean > _CENTRE_ABOVE * e2:
        x = np.subtract(x, mean, out=centred)
        mean = float(x.sum()) / n
        e2 = float(x @ x) / n
    np.multiply(x, x, out=square)
    e3 = float(square @ x) / n
    e4 = float(square @ square) / n
    out[0] = e2 - mean**2
    out[1] = e3 - 3.0 * mean * e2 + 2.0 * mean**3
    out[2] = e4 - 4.0 * mean * e3 + 6.0 * mean**2 * e2 - 3.0 * mean**4


@functools.lru_cache(maxsize=8)
def _scratch(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Three scratch float64 vectors of length ``n`` (the square, the centred map, a float32
    map in float64), reused: no allocation per map."""
    return np.empty(n), np.empty(n), np.empty(n)


def moments(maps: np.ndarray, border: int = 0) -> np.ndarray:
    """Central moments mu2, mu3, mu4 of each map over its last two axes, less ``border``
    pixels per side: shape ``maps.shape[:-2] + (3,)``, accumulated in float64 whatever the
    maps' precision (a float32 map is copied into float64 first)."""
    x = crop_border(np.asarray(maps), border)
    lead = x.shape[:-2]
    npix = x.shape[-2] * x.shape[-1]
    flat = x.reshape(-1, npix) if x.flags.c_contiguous else np.ascontiguousarray(x).reshape(-1, npix)
    result = np.empty((flat.shape[0], 3))
    for i in range(flat.shape[0]):
        row = flat[i]
        if row.dtype != np.float64:
            staged = _scratch(npix)[2]
            np.copyto(staged, row)
            row = staged
        _moments_1d(row, result[i])
    return result.reshape(lead + (3,))


def from_moments(central: np.ndarray) -> np.ndarray:
    """k2, k3, k4, skewness (eq. 8) and kurtosis (eq. 9) from central moments mu2, mu3, mu4
    on the last axis (shape ``(..., 3)`` to ``(..., 5)``, see :data:`STATISTICS`)."""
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
    """Statistics of each map over its last two axes, less ``border`` pixels per side.

    Returns an array of shape ``maps.shape[:-2] + (5,)`` holding k2, k3, k4, skewness and
    kurtosis (see :data:`STATISTICS`): :func:`from_moments` of :func:`moments`.
    """
    return from_moments(moments(maps, border))
