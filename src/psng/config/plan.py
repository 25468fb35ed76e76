"""The plan of the Monte Carlo: the jobs, their patches and their files.

The workflow's file lists (``workflow/rules/common.smk``) and the readers' check of the patch
files (:func:`psng.io.verify_patches`) both come from here.
"""

from __future__ import annotations

from psng.labels import (
    CASE_GAUSSIAN,
    CASE_NOSOURCES,
    NOISE_ZONES,
    SET_FIT,
    SET_GAUSSIAN,
    SET_POWER,
    SIM_SETS,
    case_flux_limit,
    case_label,
)

__all__ = [
    "PATCH_FILE",
    "BACKGROUND_FILES",
    "cases_of",
    "shares_background",
    "patch_counts",
    "half_sky_sizes",
    "half_sky_patches",
    "half_sky_size",
    "chunks",
    "CHUNK_PATTERN",
    "MAX_CHUNKS",
    "chunk_label",
    "zone_chunks",
    "chunk_patches",
    "patch_plan",
    "background_plan",
    "foregrounds_in",
]
#: One simulation job's Parquet file (the output of rule simulate_chunk; ``chunk`` is 3 digits).
PATCH_FILE = "results/patches/{sim_set}/{channel}/{case}/{zone}/chunk{chunk}.parquet"
#: The two files of one background job (rule simulate_background; psng.simulation.simulate.simulate_background):
#: the patches' spectra, and their rows and pixel sums.
BACKGROUND_FILES = (
    "results/background/{sim_set}/{channel}/{zone}/chunk{chunk}.spectra.npy",
    "results/background/{sim_set}/{channel}/{zone}/chunk{chunk}.rows.npz",
)


def cases_of(config: dict, sim_set: str) -> list[str]:
    """The cases simulated in a set.

    The Gaussian set holds only ``gaussian``; the others one case per flux limit; the power set
    also holds ``nosources`` (the same sky as every flux-limit case of the set, less the
    sources: the false-alarm rate of the tests on an independent non-source sky).

    Parameters
    ----------
    config : dict
        The validated configuration (``flux_limits_jy``, Jy).
    sim_set : str
        The simulation set, one of :data:`psng.labels.SIM_SETS`.

    Returns
    -------
    list of str
        The case labels (:func:`psng.labels.case_label`), flux limits in increasing order.

    Examples
    --------
    >>> cases_of({"flux_limits_jy": [1.0, 0.4]}, "power")
    ['nosources', '400mJy', '1000mJy']
    >>> cases_of({"flux_limits_jy": [1.0, 0.4]}, "gaussian")
    ['gaussian']
    """
    if sim_set == SET_GAUSSIAN:
        return [CASE_GAUSSIAN]
    flux_cases = [case_label(f) for f in sorted(config["flux_limits_jy"])]
    return [CASE_NOSOURCES] + flux_cases if sim_set == SET_POWER else flux_cases


def shares_background(config: dict, sim_set: str, case: str) -> bool:
    """Whether the job of ``case`` reads its patches' CMB, noise and foregrounds from a background job.

    Where ``share_background`` is set: the cases with a flux limit, whose skies differ only in
    their sources.  The gaussian set has one case, and ``nosources`` draws its own (it would
    otherwise depend on the counts model, through the sources' pixels of the files).

    Parameters
    ----------
    config : dict
        The validated configuration (``share_background``).
    sim_set : str
        The simulation set.
    case : str
        The case label (``gaussian``, ``nosources`` or a flux limit such as ``400mJy``).

    Returns
    -------
    bool
        True where the job reads the set's background job.
    """
    return bool(config["share_background"]) and sim_set != SET_GAUSSIAN and case_flux_limit(case) is not None


def patch_counts(config: dict, sim_set: str) -> dict:
    """Patches per noise zone of one case of ``sim_set``.

    For the fit set: ``half_skies`` times the half-sky size of the zone
    (:func:`half_sky_sizes`); for the others, the set's own count per zone.

    Parameters
    ----------
    config : dict
        The validated configuration (``sets``).
    sim_set : str
        The simulation set.

    Returns
    -------
    dict
        Zone (:data:`psng.labels.NOISE_ZONES`) -> number of patches.
    """
    sets = config["sets"]
    if sim_set == SET_FIT:
        return {z: sets[SET_FIT]["half_skies"] * n for z, n in half_sky_sizes(config).items()}
    return {z: sets[sim_set][z] for z in NOISE_ZONES}


def half_sky_sizes(config: dict) -> dict:
    """Patches per noise zone of one half sky of the fit set (the paper's 84 + 42).

    Parameters
    ----------
    config : dict
        The validated configuration (``sets``).

    Returns
    -------
    dict
        Zone -> number of patches of one half sky.
    """
    return {zone: config["sets"][SET_FIT][zone] for zone in NOISE_ZONES}


def half_sky_patches(config: dict) -> int:
    """Patches of one half sky of the fit set, all zones (the paper's 126).

    Parameters
    ----------
    config : dict
        The validated configuration (``sets``).

    Returns
    -------
    int
        The number of patches of one half sky.
    """
    return sum(half_sky_sizes(config).values())


def half_sky_size(config: dict, sim_set: str, zone: str) -> int | None:
    """The half-sky size of a job's zone: its patches ``h * size ...`` are half sky h (fit set only).

    Parameters
    ----------
    config : dict
        The validated configuration (``sets``).
    sim_set : str
        The simulation set.
    zone : str
        The noise zone.

    Returns
    -------
    int or None
        The zone's patches per half sky in the fit set; None in the other sets.
    """
    return half_sky_sizes(config)[zone] if sim_set == SET_FIT else None


def chunks(n_patches: int, chunk_size: int) -> list[range]:
    """Consecutive patch ranges of at most ``chunk_size`` patches.

    Parameters
    ----------
    n_patches : int
        The number of patches, from 0.
    chunk_size : int
        The most patches of a range, > 0.

    Returns
    -------
    list of range
        The ranges, in order, covering ``range(n_patches)``; the last may be shorter.

    Examples
    --------
    >>> chunks(10, 4)
    [range(0, 4), range(4, 8), range(8, 10)]
    >>> chunk_label(2)
    '002'
    """
    return [range(start, min(start + chunk_size, n_patches)) for start in range(0, n_patches, chunk_size)]


#: The ``chunk`` of a job's file names (:func:`chunk_label`), as a regular expression without anchors.
CHUNK_PATTERN = r"\d{3}"
#: The most jobs of one (set, zone) that :data:`CHUNK_PATTERN` names (chunk000 ... chunk999).
MAX_CHUNKS = 1000


def chunk_label(index: int) -> str:
    """The ``chunk`` of the job of the ``index``-th range of :func:`chunks` in its file names: 3 digits, 4 -> "004".

    Parameters
    ----------
    index : int
        The range's index.

    Returns
    -------
    str
        The index with 3 digits (:data:`CHUNK_PATTERN`).
    """
    return f"{int(index):03d}"


def zone_chunks(config: dict, sim_set: str, zone: str) -> list[range]:
    """The patch ranges of the jobs of one (set, zone), the same for every channel and case of the set.

    :func:`chunks` of its patches (:func:`patch_counts`) by ``chunk_size``.

    Parameters
    ----------
    config : dict
        The validated configuration (``sets``, ``chunk_size``).
    sim_set : str
        The simulation set.
    zone : str
        The noise zone.

    Returns
    -------
    list of range
        The patch ranges, one per job.
    """
    return chunks(patch_counts(config, sim_set)[zone], config["chunk_size"])


def chunk_patches(config: dict, sim_set: str, zone: str, chunk: str | int) -> list[int]:
    """[start, stop) of the patches of job ``chunk`` of (set, zone).

    What its simulate_chunk and simulate_background jobs draw, and what :func:`patch_plan`
    records.

    Parameters
    ----------
    config : dict
        The validated configuration (``sets``, ``chunk_size``).
    sim_set : str
        The simulation set.
    zone : str
        The noise zone.
    chunk : str or int
        The job's chunk, ``"004"`` or 4.

    Returns
    -------
    list of int
        ``[start, stop)``: the patch indices of the job, in its zone.

    Raises
    ------
    ValueError
        If the plan has no such chunk.
    """
    ranges = zone_chunks(config, sim_set, zone)
    if not 0 <= int(chunk) < len(ranges):
        raise ValueError(f"{sim_set}/{zone}: no chunk {chunk} (the plan has {len(ranges)})")
    r = ranges[int(chunk)]
    return [r.start, r.stop]


def patch_plan(config: dict, sim_sets=None) -> dict[str, dict]:
    """Every per-job Parquet file of the Monte Carlo and what it holds, in the workflow's order.

    The workflow's file list (``patch_files`` in ``common.smk``) and the readers' check
    (:func:`psng.io.verify_patches`) both come from here.

    Parameters
    ----------
    config : dict
        The validated configuration (``channels``, ``flux_limits_jy``, ``sets``, ``chunk_size``).
    sim_sets : sequence of str, optional
        The simulation sets (default all, :data:`psng.labels.SIM_SETS`).

    Returns
    -------
    dict
        ``results/patches/<set>/<channel>/<case>/<zone>/chunkNNN.parquet`` (:data:`PATCH_FILE`)
        -> ``sim_set``, ``channel``, ``case``, ``zone`` and ``patches`` ([start, stop)).
    """
    plan = {}
    for sim_set in SIM_SETS if sim_sets is None else sim_sets:
        for channel in config["channels"]:
            for case in cases_of(config, sim_set):
                for zone in NOISE_ZONES:
                    for i, r in enumerate(zone_chunks(config, sim_set, zone)):
                        path = PATCH_FILE.format(sim_set=sim_set, channel=channel, case=case, zone=zone, chunk=chunk_label(i))
                        plan[path] = {"sim_set": sim_set, "channel": channel, "case": case, "zone": zone, "patches": [r.start, r.stop]}
    return plan


def background_plan(config: dict) -> list[str]:
    """Every file of the background jobs (rule simulate_background) that the plan's jobs read.

    The files of the sets with a case whose simulate_chunk jobs read their patches' background
    (:func:`shares_background`), in the workflow's order.

    Parameters
    ----------
    config : dict
        The validated configuration (``channels``, ``flux_limits_jy``, ``share_background``,
        ``sets``, ``chunk_size``).

    Returns
    -------
    list of str
        The paths, two per background job (:data:`BACKGROUND_FILES`), set by set, channel by
        channel, zone by zone and chunk by chunk.
    """
    out = []
    for sim_set in SIM_SETS:
        if not any(shares_background(config, sim_set, case) for case in cases_of(config, sim_set)):
            continue
        for channel in config["channels"]:
            for zone in NOISE_ZONES:
                for i in range(len(zone_chunks(config, sim_set, zone))):
                    chunk = chunk_label(i)
                    out += [p.format(sim_set=sim_set, channel=channel, zone=zone, chunk=chunk) for p in BACKGROUND_FILES]
    return out


def foregrounds_in(config: dict, sim_set: str) -> bool:
    """Whether the patches of ``sim_set`` hold Galactic foregrounds.

    The power and fit sets do when ``foregrounds.enabled``; the gaussian set (CMB + noise)
    never does.

    Parameters
    ----------
    config : dict
        The validated configuration (``foregrounds.enabled``).
    sim_set : str
        The simulation set.

    Returns
    -------
    bool
        True where the set's patches hold foregrounds.
    """
    return bool(config["foregrounds"]["enabled"]) and sim_set != SET_GAUSSIAN
