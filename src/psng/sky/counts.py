"""Extragalactic source-count models dn/dS (Jy^-1 sr^-1).

A :class:`SourceCounts` is a power law on each segment between nodes in log S (a single power
law, eq. 26, is one segment), so its moments and its Poisson sampling are exact.  The models:
``docs/models.md``, "Point-source counts".
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["SourceCounts", "power_law", "from_table", "log_parabola", "to_json_dict", "from_json_dict"]


def _expm1_over(q, x):
    """(exp(q x) - 1) / q, continuous at q = 0 (-> x)."""
    q = np.asarray(q, dtype=float)
    small = np.abs(q * x) < 1e-12
    safe_q = np.where(small, 1.0, q)
    return np.where(small, x, np.expm1(safe_q * x) / safe_q)


@dataclass(frozen=True)
class SourceCounts:
    """Piecewise power-law differential counts dn/dS.

    dn/dS is interpolated linearly in log S - log dn/dS between the nodes (an exact power law
    on each segment) and is zero outside [S_min, S_max].

    Parameters
    ----------
    s_nodes_jy : numpy.ndarray
        Increasing fluxes (Jy) of the nodes, > 0: the first is S_min and the last S_max.
    dnds_nodes : numpy.ndarray
        dn/dS at the nodes (Jy^-1 sr^-1), > 0, the length of ``s_nodes_jy``.
    name : str, optional
        Label for tables and metadata (default ``"counts"``).

    Raises
    ------
    ValueError
        If there are fewer than two nodes, the arrays differ in length, the fluxes are not
        positive and increasing, or a dn/dS is not positive.

    Examples
    --------
    The moments of a power law dn/dS = A S^-alpha (eq. 26) against their closed form
    A (S_lim^q - S_min^q) / q, q = p + 1 - alpha:

    >>> counts = power_law(amplitude=30.0, alpha=2.2, s_min_jy=1e-3, s_max_jy=10.0)
    >>> def closed(p, s_lim):
    ...     q = p + 1 - 2.2
    ...     return 30.0 * (s_lim**q - 1e-3**q) / q
    >>> [f"{counts.moment(p, 0.5):.6g} {closed(p, 0.5):.6g}" for p in (0.0, 3.0)]
    ['99469.4 99469.4', '4.78618 4.78618']
    >>> counts.dnds([0.5, 20.0]).round(4).tolist()  # zero above S_max
    [137.8438, 0.0]
    """

    s_nodes_jy: np.ndarray
    dnds_nodes: np.ndarray
    name: str = "counts"

    def __post_init__(self):
        s = np.asarray(self.s_nodes_jy, dtype=float)
        v = np.asarray(self.dnds_nodes, dtype=float)
        if s.ndim != 1 or s.size < 2 or s.shape != v.shape:
            raise ValueError("need at least two nodes, fluxes and dn/dS of the same length")
        if not (s[0] > 0 and np.all(np.diff(s) > 0)):
            raise ValueError(f"node fluxes must be positive and increasing, got {s}")
        if not np.all(v > 0):
            raise ValueError("dn/dS must be positive at every node")
        object.__setattr__(self, "s_nodes_jy", s)
        object.__setattr__(self, "dnds_nodes", v)

    @property
    def s_min_jy(self) -> float:
        """S_min, the faintest flux of the model (Jy)."""
        return float(self.s_nodes_jy[0])

    @property
    def s_max_jy(self) -> float:
        """S_max, the brightest flux of the model (Jy)."""
        return float(self.s_nodes_jy[-1])

    @property
    def _slopes(self) -> np.ndarray:
        """Local slope alpha_i of dn/dS ~ S^-alpha_i on each segment."""
        return -np.diff(np.log(self.dnds_nodes)) / np.diff(np.log(self.s_nodes_jy))

    def dnds(self, s_jy) -> np.ndarray:
        """The differential counts dn/dS at given fluxes; zero outside [S_min, S_max].

        Parameters
        ----------
        s_jy : float or array_like
            Fluxes S (Jy), > 0.

        Returns
        -------
        numpy.ndarray
            dn/dS (Jy^-1 sr^-1), the shape of ``s_jy``.
        """
        s = np.asarray(s_jy, dtype=float)
        logv = np.interp(np.log(s), np.log(self.s_nodes_jy), np.log(self.dnds_nodes))
        inside = (s >= self.s_min_jy) & (s <= self.s_max_jy)
        return np.where(inside, np.exp(logv), 0.0)

    def _segment_moments(self, p: float, s_hi: float) -> np.ndarray:
        """int S^p dn/dS dS over each segment, clipped at ``s_hi``."""
        s0 = self.s_nodes_jy[:-1]
        s1 = np.minimum(self.s_nodes_jy[1:], s_hi)
        v0 = self.dnds_nodes[:-1]
        q = p + 1.0 - self._slopes
        width = np.log(np.maximum(s1, s0) / s0)
        # int_{s0}^{s1} v0 (S/s0)^-alpha S^p dS = v0 s0^(p+1) (exp(q ln(s1/s0)) - 1) / q
        return v0 * s0 ** (p + 1.0) * _expm1_over(q, width)

    def moment(self, p: float, s_lim_jy: float | None = None) -> float:
        """The moment int_{S_min}^{S_lim} S^p dn/dS dS of the counts, exact on each segment.

        Parameters
        ----------
        p : float
            The power of S (0: the number of sources per sr).
        s_lim_jy : float, optional
            The upper limit S_lim (Jy); default S_max.

        Returns
        -------
        float
            The moment (Jy^p sr^-1).
        """
        s_hi = self.s_max_jy if s_lim_jy is None else float(s_lim_jy)
        return float(np.sum(self._segment_moments(p, s_hi)))

    def expected_number(self, solid_angle_sr: float, s_lim_jy: float | None = None) -> float:
        """The mean number of sources between S_min and S_lim in a solid angle.

        Parameters
        ----------
        solid_angle_sr : float
            The solid angle (sr).
        s_lim_jy : float, optional
            The upper flux limit S_lim (Jy); default S_max.

        Returns
        -------
        float
            The Poisson mean (dimensionless, a number of sources).
        """
        return solid_angle_sr * self.moment(0.0, s_lim_jy)

    def sample(self, rng: np.random.Generator, solid_angle_sr: float) -> np.ndarray:
        """The fluxes of a Poisson draw of sources between S_min and S_max over a solid angle.

        The fluxes come in the order drawn (independent of any flux cut): one Poisson number,
        then one uniform number per source, each inverted through the exact segment CDF.

        Parameters
        ----------
        rng : numpy.random.Generator
            The stream the sources are drawn from.
        solid_angle_sr : float
            The solid angle (sr), e.g. a patch's :attr:`psng.flatsky.FlatPatch.area_sr`.

        Returns
        -------
        numpy.ndarray
            The fluxes S (Jy), float64, one per source.

        Examples
        --------
        >>> from psng.flatsky import FlatPatch
        >>> from psng.seeds import stream
        >>> counts = power_law(30.0, 2.2, 1e-3, 10.0)
        >>> area = FlatPatch().area_sr
        >>> print(f"{counts.expected_number(area):.1f}")
        4967.2
        >>> flux = counts.sample(stream(0, "example", "70GHz", "sources", "high", 0), area)
        >>> flux.size, bool(flux.min() >= 1e-3 and flux.max() <= 10.0)
        (4987, True)
        """
        per_segment = self._segment_moments(0.0, self.s_max_jy)
        n = rng.poisson(solid_angle_sr * per_segment.sum())
        u = rng.random(n) * per_segment.sum()
        edges = np.concatenate([[0.0], np.cumsum(per_segment)])
        seg = np.clip(np.searchsorted(edges, u, side="right") - 1, 0, per_segment.size - 1)
        frac = (u - edges[seg]) / per_segment[seg]
        s0 = self.s_nodes_jy[seg]
        width = np.log(self.s_nodes_jy[seg + 1] / s0)
        q = 1.0 - self._slopes[seg]
        # invert the segment CDF: (exp(q ln(S/s0)) - 1)/q = frac * (exp(q width) - 1)/q
        target = frac * _expm1_over(q, width)
        small = np.abs(q) < 1e-12
        safe_q = np.where(small, 1.0, q)
        log_ratio = np.where(small, target, np.log1p(safe_q * target) / safe_q)
        return s0 * np.exp(log_ratio)


def power_law(amplitude: float, alpha: float, s_min_jy: float, s_max_jy: float, name: str = "power_law") -> SourceCounts:
    """The power-law counts dn/dS = A S^-alpha (eq. 26) between S_min and S_max.

    Parameters
    ----------
    amplitude : float
        A (Jy^(alpha-1) sr^-1), > 0.
    alpha : float
        Slope alpha (dimensionless).
    s_min_jy, s_max_jy : float
        The flux range [S_min, S_max] (Jy), 0 < S_min < S_max.
    name : str, optional
        Label of the model (default ``"power_law"``).

    Returns
    -------
    SourceCounts
        One segment.

    Raises
    ------
    ValueError
        As :class:`SourceCounts`, for a range or amplitude out of bounds.
    """
    s = np.array([s_min_jy, s_max_jy], dtype=float)
    return SourceCounts(s, amplitude * s**-alpha, name=name)


def from_table(path: str | Path, s_min_jy: float, s_max_jy: float, column: int = -1, name: str | None = None) -> SourceCounts:
    """Counts from a table of log10 S and log10(S^2.5 dn/dS), such as De Zotti et al. (2005).

    The table holds log10 S (S in Jy, first column) and log10(S^2.5 dn/dS) (S^2.5 dn/dS in
    Jy^1.5 sr^-1).  ``column`` picks the log10(S^2.5 dn/dS) column (default: the last,
    "Total" in the De Zotti tables).  The model is cut to [S_min, S_max], with nodes added at
    both ends by the same log-log interpolation; both must lie inside the table.

    Parameters
    ----------
    path : str or pathlib.Path
        The table: whitespace-separated columns, ``#`` comments, log10 S increasing.
    s_min_jy, s_max_jy : float
        The flux range [S_min, S_max] of the model (Jy).
    column : int, optional
        Index of the log10(S^2.5 dn/dS) column (default -1, the last).
    name : str, optional
        Label of the model (default: the file's stem).

    Returns
    -------
    SourceCounts
        The counts, with the table's nodes inside the range.

    Raises
    ------
    ValueError
        If [S_min, S_max] does not lie inside the table's range, or S_min >= S_max.
    """
    data = np.loadtxt(path, comments="#")
    logs, logn25 = data[:, 0], data[:, column]
    lo, hi = np.log10(s_min_jy), np.log10(s_max_jy)
    if not (logs[0] <= lo < hi <= logs[-1]):
        raise ValueError(
            f"{path}: s_min_jy={s_min_jy} and s_max_jy={s_max_jy} must lie inside the table "
            f"range [{10 ** logs[0]:g}, {10 ** logs[-1]:g}] Jy with s_min_jy < s_max_jy"
        )
    inner = (logs > lo) & (logs < hi)
    grid = np.concatenate([[lo], logs[inner], [hi]])
    log_dnds = np.interp(grid, logs, logn25 - 2.5 * logs)
    return SourceCounts(10.0**grid, 10.0**log_dnds, name=name or Path(path).stem)


def log_parabola(
    a: float,
    b: float,
    c: float,
    s_knee_jy: float,
    s_min_jy: float,
    s_max_jy: float,
    faint_end: SourceCounts | None = None,
    nodes_per_decade: int = 40,
    name: str = "log_parabola",
) -> SourceCounts:
    """A smooth counts model: log10(S^2.5 dn/dS) = a + b y + c y^2 with y = log10(S / 1 Jy).

    Below ``s_knee_jy`` the counts follow ``faint_end`` (for example the De Zotti et al.
    2005 table) scaled to join the parabola at the knee; without it, the power law with the
    value and slope of the parabola at the knee.  The function is sampled on a log grid of
    ``nodes_per_decade`` nodes per decade (log-log interpolation between nodes, relative
    error below 1e-4 for |c| < 2).

    Parameters
    ----------
    a, b, c : float
        The parabola's coefficients (dimensionless; S^2.5 dn/dS in Jy^1.5 sr^-1).
    s_knee_jy : float
        The knee (Jy): the parabola above it, the faint end below.
    s_min_jy, s_max_jy : float
        The flux range [S_min, S_max] of the model (Jy).
    faint_end : SourceCounts, optional
        The counts whose shape the model follows below the knee; they must cover
        [S_min, s_knee_jy].  Default: the power law tangent to the parabola at the knee.
    nodes_per_decade : int, optional
        Nodes per decade of S (default 40).
    name : str, optional
        Label of the model (default ``"log_parabola"``).

    Returns
    -------
    SourceCounts
        The counts on the log grid.
    """
    n = max(2, int(np.ceil(np.log10(s_max_jy / s_min_jy) * nodes_per_decade)) + 1)
    y = np.linspace(np.log10(s_min_jy), np.log10(s_max_jy), n)
    yk = np.log10(s_knee_jy)
    parabola = a + b * y + c * y**2
    at_knee = a + b * yk + c * yk**2
    if faint_end is None:
        faint = at_knee + (b + 2 * c * yk) * (y - yk)
    else:

        def shape(yy):
            return np.log10(faint_end.dnds(10.0**yy)) + 2.5 * yy

        faint = shape(np.minimum(y, yk)) - shape(yk) + at_knee
    log_s25 = np.where(y >= yk, parabola, faint)
    return SourceCounts(10.0**y, 10.0 ** (log_s25 - 2.5 * y), name=name)


def to_json_dict(counts: SourceCounts) -> dict:
    """The nodes of a counts model, for a JSON file (round trip: :func:`from_json_dict`).

    Parameters
    ----------
    counts : SourceCounts
        The model.

    Returns
    -------
    dict
        ``name``, ``s_nodes_jy`` (list, Jy) and ``dnds_nodes`` (list, Jy^-1 sr^-1).

    Examples
    --------
    >>> import json
    >>> counts = power_law(30.0, 2.2, 1e-3, 10.0, name="example")
    >>> again = from_json_dict(json.loads(json.dumps(to_json_dict(counts))))
    >>> again.name, again.moment(3.0, 0.5) == counts.moment(3.0, 0.5)
    ('example', True)
    """
    return {"name": counts.name, "s_nodes_jy": counts.s_nodes_jy.tolist(), "dnds_nodes": counts.dnds_nodes.tolist()}


def from_json_dict(data: dict) -> SourceCounts:
    """A counts model from the nodes :func:`to_json_dict` wrote.

    Parameters
    ----------
    data : dict
        ``name``, ``s_nodes_jy`` (Jy) and ``dnds_nodes`` (Jy^-1 sr^-1).

    Returns
    -------
    SourceCounts
        The model.

    Raises
    ------
    KeyError
        If a key is missing.
    ValueError
        As :class:`SourceCounts`, for invalid nodes.
    """
    return SourceCounts(np.asarray(data["s_nodes_jy"]), np.asarray(data["dnds_nodes"]), name=data["name"])
