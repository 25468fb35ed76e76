"""Whether a ``maps.<name>`` entry is an analysable CMB map.

Its headers (:func:`map_header`) and, from a sample of its pixels, its units, ordering and rms
map (:func:`map_values`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from psng.labels import ConfigError
from psng.sphere.fitsio import MapFileError, PixelFile, read_header
from psng.units import T_CMB_K

__all__ = ["MIN_NSIDE", "map_header", "map_values"]

#: The coarsest map the analysis takes: HEALPix pixels of <= 6.9', near the paper's 3' scale (the MHW optimum needs the beam resolved).
MIN_NSIDE = 512


def map_header(config: dict, name: str, entry: dict | None = None, root: str | Path = ".") -> dict:
    """Check the ``maps.<name>`` entry against the other keys and its files' headers, and return the map's header.

    The headers of its files are read without the data.

    Parameters
    ----------
    config : dict
        The configuration (``maps``, ``instrument``, ``channels``, ``source_counts``, ``patch``,
        ``noise``).
    name : str
        The map's name, a key of ``maps``.
    entry : dict, optional
        The entry (default ``config["maps"][name]``).
    root : str or pathlib.Path, optional
        The directory the entry's paths are relative to (default the working directory).

    Returns
    -------
    dict
        The map's header (:func:`psng.sphere.fitsio.read_header`).

    Raises
    ------
    ConfigError
        Naming the key: a reserved name, a channel not defined or not simulated, a flux limit
        above S_max, a file that is not a HEALPix map, an nside below :data:`MIN_NSIDE`,
        non-Galactic coordinates, a mask or rms map of another nside, or no rms map without
        ``noise.scanning``.
    """
    entry = config["maps"][name] if entry is None else entry
    key = f"maps.{name}"
    if name == "pixel_window":
        raise ConfigError(f"config key '{key}': {name!r}: the name of the pixel windows' directory (results/maps/pixel_window): rename it")
    channel = entry["channel"]
    if channel not in config["instrument"]:
        defined = ", ".join(config["instrument"])
        raise ConfigError(f"config key '{key}.channel': {channel!r}: not defined in 'instrument' (defined: {defined})")
    if channel not in config["channels"]:
        raise ConfigError(
            f"config key '{key}.channel': {channel!r}: not in 'channels' ({', '.join(config['channels'])}): the map's scales and "
            "combined statistic come from the channel's simulations; add it to 'channels'"
        )
    s_max = config["source_counts"]["s_max_jy"]
    if entry["flux_limit_jy"] > s_max:
        raise ConfigError(f"config key '{key}.flux_limit_jy': {entry['flux_limit_jy']}: above source_counts.s_max_jy={s_max}")
    try:
        header = read_header(Path(root) / entry["path"])
    except MapFileError as err:
        raise ConfigError(f"config key '{key}.path': {entry['path']!r}: {err.reason}") from None
    if header["nside"] < MIN_NSIDE:
        raise ConfigError(
            f"config key '{key}.path': {entry['path']!r}: nside {header['nside']} is below {MIN_NSIDE} "
            f"(HEALPix pixels coarser than the patches' {config['patch']['pixel_arcmin']}' pixels)"
        )
    if header["coordsys"] not in ("G", "GALACTIC"):
        coordsys = header["coordsys"]
        raise ConfigError(f"config key '{key}.path': {entry['path']!r}: COORDSYS {coordsys!r}: the |b| cut needs Galactic coordinates")
    for other in ("mask", "rms"):
        if entry[other] is None:
            continue
        try:
            head = read_header(Path(root) / entry[other])
        except MapFileError as err:
            raise ConfigError(f"config key '{key}.{other}': {entry[other]!r}: {err.reason}") from None
        if head["nside"] != header["nside"]:
            raise ConfigError(f"config key '{key}.{other}': {entry[other]!r}: nside {head['nside']}, the map's is {header['nside']}")
    if entry["rms"] is None and "scanning" not in config["noise"]:
        raise ConfigError(f"config key '{key}.rms': null: the channel's noise zones need the 'noise.scanning' block (or give an rms map)")
    return header


#: The sample of a map that :func:`map_values` reads: ``SAMPLE_BLOCKS`` blocks of 4^6 = 4096
#: consecutive pixels (a 64 x 64 superpixel in NESTED order, about one ring of nside 1024 in
#: RING), spread evenly over the blocks whose middle pixel is kept, each read with the
#: ``4 nside + 8`` pixels on either side that hold its pixels' RING neighbours.
SAMPLE_BLOCKS, SAMPLE_LEVEL = 32, 6
#: Fewer kept pixels than this in the sample: the checks of the kept sky are not made (the map
#: job's check of the regions, rule map_mask, speaks for a mask that keeps so little).
MIN_KEPT_SAMPLE = 1000
#: A CMB map's rms at the scale of neighbouring pixels, K_CMB: 86-112 uK for the lensed LCDM
#: spectrum through every channel's beam (5'-33') and nside 512-2048 (with the pixel window).
CMB_RMS_K = 1.0e-4
#: The level of a map (its rms, its CMB, its noise) is measured on the kept sky at |b| >= this
#: (deg; all the kept sky where the sample keeps too little there): the units are the map's,
#: whatever b_min_deg, and at |b| >= 30 a Planck map is CMB and noise (the plane's mK are below).
LEVEL_B_MIN_DEG = 30.0
#: The robust rms (1.4826 x the median absolute deviation over the kept sky) that a map's
#: declared units must give, K_CMB: ~30 times either side of the CMB's 1e-4 (a noise-only map of
#: the quietest channel at nside 512 has 16 uK, CMB and noise of 30 GHz at nside 2048 ~190 uK; a
#: map in mK has ~0.1, in uK ~100).
MAP_RMS_RANGE_K = (3.0e-6, 3.0e-3)
#: The rms of the map's part common to neighbouring pixels (their robust covariance: the CMB,
#: white noise has none) that the declared units must give where it is measured, K_CMB: a factor
#: 1.8 either side of 1e-4, so that the LCDM range 86-112 uK passes with room for cosmic variance
#: and high-latitude foregrounds, and a map in Delta T / T declared K_CMB (32-41 uK) or in K_CMB
#: declared Delta T / T (234-305 uK) does not.
SIGNAL_RANGE_K = (CMB_RMS_K / 1.8, CMB_RMS_K * 1.8)
#: The robust correlation of neighbouring pixels above which the map's common part is measured
#: (white noise alone: |correlation| < 0.01 in the sample); below it only the rms is checked.
MIN_SIGNAL_CORRELATION = 0.1
#: The ordering test: pairs that are neighbours in one scheme and over ``FAR_DEG`` apart in the
#: other (where the CMB's correlation is ~0); the header's scheme is refused when the other's
#: pairs correlate more than ``ORDERING_MARGIN`` above its own (white noise: both within 0.01 of 0,
#: so a noise-dominated map passes undecided; the 70 GHz demo map at nside 512-1024: its own
#: scheme's 0.6-0.8, the other's 0.05-0.15).
FAR_DEG, ORDERING_MARGIN = 5.0, 0.05
#: An rms map whose correlation with the map exceeds this follows the map (a noise rms map is
#: unrelated to the sky it was measured on).
RMS_MAP_CORRELATION = 0.9
#: An rms map whose median is more than this factor above, or (where the map's noise is
#: measured) below, the noise of the map's neighbouring pixels is in other units.
RMS_LEVEL_FACTOR = 10.0
#: The lowest correlation of the CMB between neighbouring pixels for any channel's beam at
#: nside >= 512 (217 GHz, 5', at nside 512: 0.89; 70 GHz, 14': 0.94): the CMB's part of the
#: neighbours' differences is at most 1 / 0.89 - 1 of their common part.
MIN_CMB_NEIGHBOUR_CORRELATION = 0.89
#: The units a map's numbers may look like, in K_CMB per unit: the declared ones and the usual slips.
_LOOKS_LIKE = {"K_CMB": 1.0, "dT_T": T_CMB_K, "mK_CMB": 1e-3, "uK_CMB": 1e-6}


def _robust_var(x: np.ndarray) -> float:
    """(1.4826 x the median absolute deviation)^2: the variance of a Gaussian, robust to outliers."""
    return float((1.4826 * np.median(np.abs(x - np.median(x)))) ** 2)


def _pair_moments(x: np.ndarray, y: np.ndarray) -> tuple[float, float, int]:
    """Robust variances of x + y and x - y over the finite pairs, and their number."""
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < MIN_KEPT_SAMPLE:
        return np.nan, np.nan, int(ok.sum())
    return _robust_var(x[ok] + y[ok]), _robust_var(x[ok] - y[ok]), int(ok.sum())


def _correlation(plus: float, minus: float) -> float:
    """The robust correlation (V+ - V-) / (V+ + V-) of pairs (Gnanadesikan and Kettenring); NaN if undefined."""
    total = plus + minus
    return float((plus - minus) / total) if np.isfinite(total) and total > 0 else np.nan


def _unit_that_fits(value: float, band: tuple) -> str | None:
    """The unit of :data:`_LOOKS_LIKE` in which the number ``value`` falls in ``band`` (K_CMB), nearest its centre; None if none."""
    centre = np.sqrt(band[0] * band[1])
    inside = [u for u, per in _LOOKS_LIKE.items() if band[0] <= value * per <= band[1]]
    return min(inside, key=lambda u: abs(np.log(value * _LOOKS_LIKE[u] / centre))) if inside else None


def map_values(config: dict, name: str, entry: dict | None = None, root: str | Path = ".") -> dict:
    """Check that a ``maps.<name>`` entry's map and rms map are physically a CMB map, from a sample of pixels.

    After :func:`map_header` (whose header it returns among its numbers), a sample of the map is
    read without the rest of the file: :data:`SAMPLE_BLOCKS` blocks of 4096 consecutive pixels
    spread over the kept sky (|b| >= ``b_min_deg`` and the mask > 1/2, in the header's ordering)
    and their RING neighbours (8 % of an nside-512 map, 3 % at 1024, 1.3 % at 2048;
    :class:`psng.sphere.fitsio.PixelFile`).  From the sampled kept pixels and their neighbours it measures,
    robustly (medians of absolute deviations, so that a bright unmasked Galactic plane or
    sources count little):

    - for the ordering, the correlation of pairs that are neighbours in one scheme but over
      :data:`FAR_DEG` apart in the other, for the header's scheme and for the other one;
    - at |b| >= :data:`LEVEL_B_MIN_DEG` (the level is the map's, not the kept sky's), the map's
      rms, and the robust covariance of neighbouring pixels: the map's part common to
      neighbours (the CMB; white noise has none), their correlation, and the noise of their
      differences;
    - the rms map at the sampled kept pixels.

    Where the sample holds fewer than :data:`MIN_KEPT_SAMPLE` kept pixels (a mask that keeps
    little, a map observed in a small part of the sky), only the empty and constant maps are
    refused.

    Parameters
    ----------
    config, name, entry, root
        As :func:`map_header`.

    Returns
    -------
    dict
        ``header`` (:func:`map_header`), ``n_sample`` and ``n_kept`` (sampled pixels, and those
        kept and observed), and where measured (NaN otherwise), in the map's units:
        ``map_rms``, ``signal_rms`` (the rms of the neighbours' common part), ``noise_rms``
        (sqrt of half the robust variance of the neighbours' differences), ``correlation`` (of
        neighbouring pixels), ``ordering_correlation`` (``{"RING": ..., "NESTED": ...}``: of the
        pairs neighbouring in that scheme and far in the other) and ``rms_median`` (of the rms
        map at the kept pixels).

    Raises
    ------
    ConfigError
        As :func:`map_header`, and naming the key: a map with no observed pixel, one constant
        (0 or another value) over the kept sky, pixels in the other ordering than the header's
        (``path``); an rms outside :data:`MAP_RMS_RANGE_K`, or a common part outside
        :data:`SIGNAL_RANGE_K` that another unit explains (``units``, naming the unit it looks
        like); an rms map that is the map, follows it, is not finite and positive on the kept
        sky, or is :data:`RMS_LEVEL_FACTOR` off the map's noise (``rms``).
    """
    entry = config["maps"][name] if entry is None else entry
    header = map_header(config, name, entry, root)
    key, units = f"maps.{name}", entry["units"]
    out = dict(header=header, n_sample=0, n_kept=0, map_rms=np.nan, signal_rms=np.nan, noise_rms=np.nan, correlation=np.nan)
    out.update(ordering_correlation={"RING": np.nan, "NESTED": np.nan}, rms_median=np.nan)

    def fail(which, what):
        raise ConfigError(f"config key '{key}.{which}': {entry[which]!r}: {what}")

    def open_file(which):
        return PixelFile(Path(root) / entry[which], read_header(Path(root) / entry[which]))

    sample = _kept_sample(entry, header, root, open_file, fail)
    out.update(n_sample=sample["n_sample"], n_kept=sample["centres"].size)
    if sample["centres"].size < MIN_KEPT_SAMPLE:
        return out
    _check_ordering(sample, header, out, fail)
    _check_level(sample, header, units, out, fail)
    if entry["rms"] is not None:
        with open_file("rms") as noise_file:
            rms = noise_file.at(sample["centres"], header["ordering"] == "NESTED")
        _check_rms(rms, sample, units, out, fail)
    return out


def _kept_sample(entry: dict, header: dict, root, open_file, fail) -> dict:
    """The sampled pixels of the kept sky, their values and the values around them (:func:`map_values`).

    Refuses (``fail``) a map with no observed pixel (the whole file read to be sure) and one
    constant over the sampled kept sky (over the sampled observed sky where fewer than
    :data:`MIN_KEPT_SAMPLE` pixels are kept).
    """
    import healpy as hp

    nside, nest = header["nside"], header["ordering"] == "NESTED"
    npix, size, margin = 12 * nside * nside, 4**SAMPLE_LEVEL, 4 * nside + 8

    def is_kept(pixels, mask):
        keep = np.abs(hp.pix2ang(nside, pixels, nest=nest, lonlat=True)[1]) >= entry["b_min_deg"]
        return keep if mask is None else keep & (np.nan_to_num(mask.at(pixels, nest), nan=0.0) > 0.5)

    mask = open_file("mask") if entry["mask"] is not None else None
    try:
        starts = np.arange(npix // size, dtype=np.int64) * size
        keep_middle = is_kept(starts + size // 2, mask)
        if mask is not None and not keep_middle.any():  # none of the blocks' middles: look at every pixel
            block = 1 << 22
            if not any(is_kept(np.arange(a, min(a + block, npix)), mask).any() for a in range(0, npix, block)):
                fail("mask", f"keeps no pixel at |b| >= b_min_deg = {entry['b_min_deg']:g} (kept where > 1/2)")
        candidates = starts[keep_middle] if keep_middle.any() else starts
        pick = np.linspace(0, candidates.size - 1, min(SAMPLE_BLOCKS, candidates.size)).round().astype(int)
        starts = np.unique(candidates[pick])
        read = _union_of_ranges(np.maximum(starts - margin, 0), np.minimum(starts + size + margin, npix))
        centres = np.concatenate([np.arange(s, s + size) for s in starts])
        with PixelFile(Path(root) / entry["path"], header) as sky:
            values = sky.at(read)
            if not np.isfinite(values).any() and not sky.any_observed():
                fail("path", "no observed pixel: every pixel is NaN or UNSEEN")
        x = values[np.searchsorted(read, centres)]
        kept = np.isfinite(x) & is_kept(centres, mask)
        high = np.abs(hp.pix2ang(nside, centres, nest=nest, lonlat=True)[1]) >= max(entry["b_min_deg"], LEVEL_B_MIN_DEG)
    finally:
        if mask is not None:
            mask.__exit__()
    few = kept.sum() < MIN_KEPT_SAMPLE
    judged, where = (x[np.isfinite(x)], "observed") if few else (x[kept], "of the kept sky")
    if judged.size and _robust_var(judged) == 0.0:
        if np.all(judged == judged[0]):
            what = "0 (an empty map?)" if judged[0] == 0 else f"{judged[0]:g} (a constant map)"
            fail("path", f"all {judged.size} sampled pixels {where} are {what}")
        fail("path", f"over half of the {judged.size} sampled pixels {where} are {np.median(judged):g}: no CMB or noise there")
    level = high[kept] if (high & kept).sum() >= MIN_KEPT_SAMPLE else np.ones(kept.sum(), dtype=bool)
    return dict(
        n_sample=int(centres.size), centres=centres[kept], x=x[kept], level=level, read=read, values=values, nside=nside, neighbours={}
    )


def _union_of_ranges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The sorted integers of the union of the ranges [lo, hi) (``lo`` sorted)."""
    out, end = [], -1
    for a, b in zip(lo.tolist(), hi.tolist(), strict=True):
        if b > max(a, end):
            out.append(np.arange(max(a, end), b, dtype=np.int64))
            end = b
    return np.concatenate(out)


def _neighbours(sample: dict, nest: bool) -> tuple[np.ndarray, np.ndarray]:
    """The 8 neighbours of the sampled kept pixels in a scheme, (8, n), and their values (NaN where not read or not observed)."""
    import healpy as hp

    if nest not in sample["neighbours"]:
        read = sample["read"]
        nb = hp.get_all_neighbours(sample["nside"], sample["centres"], nest=nest)  # -1 where a pixel has 7
        pos = np.clip(np.searchsorted(read, nb), 0, read.size - 1)
        sample["neighbours"][nest] = nb, np.where((nb >= 0) & (read[pos] == nb), sample["values"][pos], np.nan)
    return sample["neighbours"][nest]


def _check_ordering(sample: dict, header: dict, out: dict, fail) -> None:
    """Refuse pixels in the other scheme than the header's (:data:`FAR_DEG`, :data:`ORDERING_MARGIN`)."""
    import healpy as hp

    nside, centres, x = sample["nside"], sample["centres"], sample["x"]
    for scheme, nest in (("RING", False), ("NESTED", True)):
        nb, y = _neighbours(sample, nest)
        v0 = np.array(hp.pix2vec(nside, centres, nest=not nest))
        v1 = np.array(hp.pix2vec(nside, np.clip(nb, 0, None).ravel(), nest=not nest)).reshape(3, *nb.shape)
        far = np.einsum("in,ikn->kn", v0, v1) < np.cos(np.radians(FAR_DEG))
        out["ordering_correlation"][scheme] = _correlation(*_pair_moments(np.broadcast_to(x, y.shape)[far], y[far])[:2])
    own = header["ordering"]
    other = "RING" if own == "NESTED" else "NESTED"
    r_own, r_other = out["ordering_correlation"][own], out["ordering_correlation"][other]
    if np.isfinite(r_own) and np.isfinite(r_other) and r_other - r_own > ORDERING_MARGIN:
        fail(
            "path",
            f"the header says ORDERING = {own}, but the pixels are in {other} order: pairs of {other} neighbours correlate "
            f"{r_other:.2f}, pairs of {own} neighbours {r_own:.2f} (each where the other scheme puts them over {FAR_DEG:g} deg "
            f"apart); rewrite the file in its true ordering (healpy.write_map(..., nest={other == 'NESTED'}))",
        )


def _check_level(sample: dict, header: dict, units: str, out: dict, fail) -> None:
    """Refuse a map whose rms, or whose CMB, is not a CMB map's in ``units`` (:data:`MAP_RMS_RANGE_K`, :data:`SIGNAL_RANGE_K`)."""
    level = sample["level"]
    x, y = sample["x"][level], _neighbours(sample, header["ordering"] == "NESTED")[1][:, level]
    plus, minus, _ = _pair_moments(np.broadcast_to(x, y.shape).ravel(), y.ravel())
    map_rms, correlation = np.sqrt(_robust_var(x)), _correlation(plus, minus)
    out.update(map_rms=map_rms, correlation=correlation, noise_rms=np.sqrt(minus / 2.0))
    sample["pair_variances"] = plus, minus
    per = _LOOKS_LIKE[units]
    if not MAP_RMS_RANGE_K[0] <= map_rms * per <= MAP_RMS_RANGE_K[1]:
        looks = _unit_that_fits(map_rms, MAP_RMS_RANGE_K)
        like = f"looks like {looks}, not {units}" if looks else f"is no CMB map's in {units}"
        fail(
            "units",
            f"the map's rms {map_rms:.3g} (robust, over the kept sky at |b| >= {LEVEL_B_MIN_DEG:g}) {like} (a CMB map's rms is "
            f"~{CMB_RMS_K:.0e} K_CMB = {CMB_RMS_K / T_CMB_K:.1e} dT_T; accepted: {MAP_RMS_RANGE_K[0]:g} to {MAP_RMS_RANGE_K[1]:g} K_CMB)",
        )
    if not (np.isfinite(correlation) and correlation >= MIN_SIGNAL_CORRELATION):
        return  # noise-dominated: no CMB measured, the rms alone is checked
    signal = np.sqrt((plus - minus) / 4.0)
    out["signal_rms"] = signal
    swap = "dT_T" if units == "K_CMB" else "K_CMB"
    if not SIGNAL_RANGE_K[0] <= signal * per <= SIGNAL_RANGE_K[1] and SIGNAL_RANGE_K[0] <= signal * _LOOKS_LIKE[swap] <= SIGNAL_RANGE_K[1]:
        fail(
            "units",
            f"the CMB in the map (the part common to neighbouring pixels, rms {signal:.3g} in {units} = "
            f"{signal * per * 1e6:.3g} uK_CMB) is {signal * per / CMB_RMS_K:.2g} times a CMB map's ~100 uK_CMB "
            f"(86-112 uK in every channel's beam): it looks like {swap}, not {units}",
        )


def _check_rms(rms: np.ndarray, sample: dict, units: str, out: dict, fail) -> None:
    """Refuse an rms map that is the map or follows it, is not finite and positive on the kept sky, or is off the map's noise."""
    x = sample["x"]
    finite = np.isfinite(rms)
    if np.array_equal(rms, x):
        fail("rms", "holds the map's own values at every sampled pixel: the map itself, not its noise rms?")
    if finite.sum() > 2 and np.std(rms[finite]) > 0:
        r = float(np.corrcoef(rms[finite], x[finite])[0, 1])
        if abs(r) > RMS_MAP_CORRELATION:
            fail("rms", f"follows the map (correlation {r:.3f} over the sampled kept sky): the map, or made from it, not its noise rms?")
    if not finite.all():
        fail("rms", f"NaN or UNSEEN at {(~finite).sum()} of {rms.size} sampled pixels where the map is kept and observed")
    if (rms <= 0).any():
        zero, below = (rms == 0).sum(), (rms < 0).sum()
        fail("rms", f"not positive where the map is kept: 0 at {zero}, below 0 at {below} of {rms.size} sampled pixels")
    median, noise = float(np.median(rms[sample["level"]])), out["noise_rms"]
    out["rms_median"] = median
    if median > RMS_LEVEL_FACTOR * noise:
        fail(
            "rms",
            f"its median {median:.3g} is {median / noise:.3g} times the noise between the map's neighbouring pixels "
            f"({noise:.3g} {units}): in other units than the map's?",
        )
    plus, minus = sample["pair_variances"]
    white = minus / 2.0 - (plus - minus) / 4.0 * (1.0 / MIN_CMB_NEIGHBOUR_CORRELATION - 1.0)  # less the CMB's part at most
    if white > 0.05 * minus / 2.0 and median < np.sqrt(white) / RMS_LEVEL_FACTOR:
        fail(
            "rms",
            f"its median {median:.3g} is 1/{np.sqrt(white) / median:.3g} of the white noise between the map's neighbouring "
            f"pixels ({np.sqrt(white):.3g} {units}): a variance (II_COV) rather than its square root, or other units?",
        )
