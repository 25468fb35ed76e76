"""One-point statistics of maps: cumulants, skewness (eq. 8) and kurtosis (eq. 9).

k2 = mu2, k3 = mu3, k4 = mu4 - 3 mu2^2 (sample central moments over the pixels, the
convention of the paper's section 2), skewness s = mu3 / sigma^3, kurtosis k = mu4 / sigma^4
(3 for a Gaussian).

The central moments are computed from the power sums sum x^p (BLAS dot products, one pass
each) and the exact binomial conversion; a map whose mean is not small beside its rms is
centred first, so the conversion never loses precision.
"""

from __future__ import annotations

import numpy as np

__all__ = ["STATISTICS", "cumulants", "crop_border"]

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


def _statistics_1d(x: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` with k2, k3, k4, skewness, kurtosis of the contiguous vector ``x``."""
    n = x.size
    mean = x.sum() / n
    e2 = (x @ x) / n
    if mean * mean > _CENTRE_ABOVE * e2:
        x = x - mean
        mean = x.sum() / n
        e2 = (x @ x) / n
    np.multiply(x, x, out=work)
    e3 = (work @ x) / n
    e4 = (work @ work) / n
    m2 = e2 - mean**2
    m3 = e3 - 3.0 * mean * e2 + 2.0 * mean**3
    m4 = e4 - 4.0 * mean * e3 + 6.0 * mean**2 * e2 - 3.0 * mean**4
    out[0] = m2
    out[1] = m3
    out[2] = m4 - 3.0 * m2 * m2
    with np.errstate(divide="ignore", invalid="ignore"):
        out[3] = m3 / m2**1.5
        out[4] = m4 / (m2 * m2)


def cumulants(maps: np.ndarray, border: int = 0, work: np.ndarray | None = None, staging: np.ndarray | None = None) -> np.ndarray:
    """Statistics of each map over its last two axes, less ``border`` pixels per side.

    Returns an array of shape ``maps.shape[:-2] + (5,)`` holding k2, k3, k4, skewness and
    kurtosis (see :data:`STATISTICS`).  The moments are accumulated in float64 whatever the
    maps' precision.  ``work``, a float64 scratch vector of one map's size, may be passed to
    save an allocation in hot loops; ``staging``, another, receives each float32 map in turn.
    """
    x = crop_border(np.asarray(maps), border)
    lead = x.shape[:-2]
    npix = x.shape[-2] * x.shape[-1]
    if x.dtype != np.float64 and (staging is None or staging.size != npix):
        x = x.astype(np.float64)
    flat = np.ascontiguousarray(x).reshape(-1, npix)
    result = np.empty((flat.shape[0], len(STATISTICS)))
    if work is None or work.size != npix:
        work = np.empty(npix)
    for i in range(flat.shape[0]):
        row = flat[i]
        if row.dtype != np.float64:
            np.copyto(staging, row)
            row = staging
        _statistics_1d(row, work, result[i])
    return result.reshape(lead + (len(STATISTICS),))
