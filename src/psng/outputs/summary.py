"""``results/summary.md``: every comparison with the paper, generated from ``results/``.

Each function turns the workflow's own outputs (tables, checks, scales, benchmark records) into a
Markdown section, :func:`summary_page` puts them together.  Typed here: only
:data:`PUBLISHED_NUMBERS`, which ``docs/models.md`` repeats (a test keeps the two identical).
"""

from __future__ import annotations

import glob
import json
import os
from pathlib import Path

import pandas as pd

from psng.analysis.power_table import detection_limits, paper_comparison, paper_differences
from psng.labels import CASE_NOSOURCES, MHW_FILTERS
from psng.outputs.common import channels_of, fallback_reasons, read_all
from psng.outputs.markdown import markdown_table, number_words
from psng.paper import read_paper_table

__all__ = [
    "PUBLISHED_NUMBERS",
    "published_numbers_table",
    "read_benchmarks",
    "read_scales",
    "run_cost",
    "monte_carlo_section",
    "models_section",
    "table1_section",
    "table1_explained_section",
    "verify_section",
    "table2_section",
    "table3_section",
    "table5_section",
    "recovery_section",
    "scales_section",
    "eq14_section",
    "summary_page",
]

#: Which of the paper's published numbers the workflow is calibrated on (so that they are no
#: longer a test of it) and which it predicts.  (published number, status, why); ``why`` may
#: name the run's ``{half_skies}`` (in words), ``{half_sky_patches}`` and ``{pixel_arcmin}``
#: (:func:`published_numbers_table`).
PUBLISHED_NUMBERS = (
    ("Table 3 K3_ps, K4_ps (De Zotti counts)", "calibrated", "the default counts `paper_fit` are fitted to them (eqs 27, 29)"),
    ("Table 2 point-source rows", "calibrated", "the same counts, through the beam (eq. 13)"),
    ("Table 4 (Toffolatti counts)", "calibrated", "the `toffolatti_standin` counts are fitted to it"),
    ("Table 5 alpha_ps, A_ps", "calibrated", "eqs 32-34 of the calibrated K3_ps, K4_ps"),
    ("Table 2 Galactic-foreground rows", "calibrated", "the default foreground model `paper_table2` is fitted to their K4 and |K3|"),
    ("Table 1 thresholds, powers and false-alarm rows", "predicted", "Monte Carlo of the calibrated sky"),
    ("Table 3 K3, K4 (the MHWF fit), their errors and bias", "predicted", "GLS fit (eqs 24-25) against the gaussian set"),
    ("Table 5 alpha, A (from the MHWF fit) and their scatter", "predicted", "eqs 32-34 of the fitted K3, K4"),
    ("every Monte Carlo rms (half-sky scatter) of Tables 2-5", "predicted", "{half_skies} half skies of {half_sky_patches} patches"),
    (
        "Table 2 noise rows",
        "predicted",
        "the simulated scan (hits per {pixel_arcmin}' pixel); only the zones' mean rms is the paper's",
    ),
    ("Table 2 CMB rows", "predicted", "CAMB spectrum of the WMAP-1 model, the beam"),
    ("optimal scales R_opt and amplifications", "predicted", "eqs 6-7 on the observed background"),
    ("skewness and kurtosis factors (eqs 18-23)", "predicted", "eqs 6, 7, 13, 14"),
)


def published_numbers_table(half_skies: int, half_sky_patches: int, pixel_arcmin: float) -> str:
    """:data:`PUBLISHED_NUMBERS` as a Markdown table, with the run's numbers.

    Parameters
    ----------
    half_skies : int
        Half skies of the fit set (``sets.fit.half_skies``; written in words up to twelve).
    half_sky_patches : int
        Patches of one half sky (:func:`psng.config.plan.half_sky_patches`).
    pixel_arcmin : float
        The patch's pixel side (arcmin).

    Returns
    -------
    str
        The table.
    """
    numbers = dict(half_skies=number_words(half_skies), half_sky_patches=half_sky_patches, pixel_arcmin=f"{pixel_arcmin:g}")
    rows = [(number, status, why.format(**numbers)) for number, status, why in PUBLISHED_NUMBERS]
    return markdown_table(pd.DataFrame(rows, columns=["published number", "status", "why"]))


def read_benchmarks(benchmark_dir, exclude: str = "summary.tsv") -> dict:
    """Every ``benchmark:`` record under ``benchmark_dir`` (Snakemake's one-row TSVs), with the
    file's modification time (the job's end) as column ``mtime``, for :func:`run_cost`.

    Parameters
    ----------
    benchmark_dir : str or path
        ``results/benchmarks``.
    exclude : str
        A file name to leave out: the summary rule's own record, necessarily from an earlier run.

    Returns
    -------
    dict
        Path -> DataFrame, in sorted path order.
    """
    out = {}
    for path in sorted(glob.glob(os.path.join(benchmark_dir, "**", "*.tsv"), recursive=True)):
        if os.path.basename(path) == exclude:
            continue
        out[path] = pd.read_csv(path, sep="\t").assign(mtime=os.path.getmtime(path))
    return out


def read_scales(files) -> dict:
    """The optimal-scale files (rule optimal_scales), by the channel each names.

    Parameters
    ----------
    files : list of str or path
        The JSON files.

    Returns
    -------
    dict
        Channel -> the file's dict (per filter ``scale_arcmin``, ``amplification``, ...).
    """
    scales = {}
    for path in files:
        with open(path) as f:
            entry = json.load(f)
        scales[entry["channel"]] = entry
    return scales


def run_cost(benchmarks: dict, plan: dict | None = None) -> str:
    """The run's cost from its ``benchmark:`` records (path -> one-row DataFrame of Snakemake's
    benchmark TSV with its file time ``mtime``): jobs, summed wall and CPU seconds, peak
    resident memory, and the span from the first job's start (file time less its wall time)
    to the last job's end; per rule; and, with the Monte Carlo's ``plan``
    (:func:`psng.config.plan.patch_plan`), per set the cost of one patch and case of
    ``simulate_chunk`` (job time, start-up and writing included)."""
    if not benchmarks:
        return "No benchmark records found.\n"
    rows = []
    for path, frame in benchmarks.items():
        r = frame.iloc[0]
        rel = path.split("results/benchmarks/")[-1]
        rule = rel.split("/")[0].removesuffix(".tsv")
        rows.append(dict(rule=rule, rel=rel, s=float(r.s), cpu=float(r.cpu_time), rss=float(r.max_rss), end=float(r.mtime)))
    jobs = pd.DataFrame(rows)
    span = jobs.end.max() - (jobs.end - jobs.s).min()
    per_rule = jobs.groupby("rule").agg(jobs=("s", "size"), wall_s=("s", "sum"), cpu_s=("cpu", "sum"), max_rss_mib=("rss", "max"))
    per_rule = per_rule.sort_values("wall_s", ascending=False).reset_index()
    head = (
        f"{len(jobs)} jobs with benchmark records: {jobs.s.sum():.0f} s of job wall time, {jobs.cpu.sum():.0f} s of CPU, "
        f"largest resident memory {jobs.rss.max():.0f} MiB; first start to last end {span:.0f} s "
        "(from the records' file times: the run's wall time if it ran in one go). The wall times are exact; the CPU "
        "times are Snakemake's samples of the job's processes (every 0.5 s for its first 15 s, then every 30 s), so "
        "the CPU a job spends after its last sample is missing: a lower bound for jobs longer than 15 s.\n\n"
    )
    out = head + markdown_table(per_rule.round(1))
    if plan:
        sizes = {k.removeprefix("results/patches/").removesuffix(".parquet"): v for k, v in plan.items()}
        sim = jobs[jobs.rule == "simulate"].assign(key=lambda f: f.rel.str.removeprefix("simulate/").str.removesuffix(".tsv"))
        sim = sim[sim.key.isin(sizes)]
        if len(sim):
            sim = sim.assign(
                sim_set=sim.key.map(lambda k: sizes[k]["sim_set"]),
                patch_cases=sim.key.map(lambda k: sizes[k]["patches"][1] - sizes[k]["patches"][0]),
            )
            per_set = sim.groupby("sim_set", sort=False).agg(
                jobs=("s", "size"),
                patch_cases=("patch_cases", "sum"),
                wall_s=("s", "sum"),
                cpu_s=("cpu", "sum"),
                max_rss_mib=("rss", "max"),
            )
            # the background jobs (rule simulate_background) of a set, shared by its flux limits
            background = jobs[jobs.rule == "background"].assign(sim_set=lambda f: f.rel.str.split("/").str[1])
            shared = background.groupby("sim_set").agg(
                background_jobs=("s", "size"), background_wall_s=("s", "sum"), background_cpu_s=("cpu", "sum")
            )
            per_set = per_set.join(shared).fillna({"background_jobs": 0, "background_wall_s": 0.0, "background_cpu_s": 0.0})
            per_set["background_jobs"] = per_set.background_jobs.astype(int)
            per_set["wall_ms_per_patch_case"] = 1e3 * (per_set.wall_s + per_set.background_wall_s) / per_set.patch_cases
            per_set["cpu_ms_per_patch_case"] = 1e3 * (per_set.cpu_s + per_set.background_cpu_s) / per_set.patch_cases
            out += (
                "\nThe Monte Carlo (`simulate_chunk`) per set: each job's wall and CPU time over its patches and case "
                "(start-up and writing included; two jobs share the machine at `--cores 2`; the CPU a lower bound, as above); "
                "the background jobs (`simulate_background`: the CMB, noise and foregrounds that the set's flux limits share) "
                "apart, and added into the cost per patch and case.\n\n"
                + markdown_table(per_set.drop(columns="background_cpu_s").reset_index().round(2))
            )
    return out


def monte_carlo_section(plan: dict, background_files=()) -> str:
    """The run's Monte Carlo: per set its cases, the patches of a case per zone and the jobs,
    from the plan; and the size of the background files on disk (rule simulate_background).

    Parameters
    ----------
    plan : dict
        The Monte Carlo's plan, path -> entry (:func:`psng.config.plan.patch_plan`).
    background_files : iterable of str or pathlib.Path
        The background jobs' files (absent ones are skipped: ``share_background: false``).

    Returns
    -------
    str
        A Markdown table and a line on the background files.
    """
    rows = {}
    for entry in plan.values():
        row = rows.setdefault(entry["sim_set"], {"cases": [], "channels": set(), "patches": {}, "jobs": 0})
        if entry["case"] not in row["cases"]:
            row["cases"].append(entry["case"])
        row["channels"].add(entry["channel"])
        key = (entry["case"], entry["channel"], entry["zone"])
        row["patches"][key] = row["patches"].get(key, 0) + entry["patches"][1] - entry["patches"][0]
        row["jobs"] += 1
    table = []
    for sim_set, row in rows.items():
        case, channel = row["cases"][0], sorted(row["channels"])[0]
        per_zone = {zone: n for (c, ch, zone), n in row["patches"].items() if c == case and ch == channel}
        table.append(
            {
                "sim_set": sim_set,
                "cases": ", ".join(row["cases"]),
                "channels": len(row["channels"]),
                "patches_per_case_and_channel": " + ".join(f"{n} {zone}" for zone, n in per_zone.items()),
                "jobs": row["jobs"],
            }
        )
    out = markdown_table(pd.DataFrame(table))
    present = [Path(f) for f in background_files if Path(f).exists()]
    if not present:
        return out + "\nBackground files: none (`share_background: false`, or not written yet).\n"
    size = sum(f.stat().st_size for f in present)
    # the patches they hold: one case's patches of every channel and zone of the sets that have them
    sets = {f.parts[f.parts.index("background") + 1] for f in present if "background" in f.parts}
    patches = sum(n for s in sets for (case, _, _), n in rows[s]["patches"].items() if case == rows[s]["cases"][-1])
    per_patch = f", {size / patches / 2**10:.0f} KiB per patch ({patches} patches of {', '.join(sorted(sets))})" if patches else ""
    files = f"{len(present)} files, {size / 2**20:.0f} MiB{per_patch}"
    return out + f"\nBackground files (`results/background/`, rule simulate_background): {files}.\n"


def table1_section(power: pd.DataFrame, paper: pd.DataFrame, channels, *, half_sky_patches=None, confidence=None) -> str:
    """Table 1: how far our MHW powers are from the paper's, the false-alarm rows, and the
    lowest flux limit a half sky detects.

    Parameters
    ----------
    power : pandas.DataFrame
        Table 1 (``results/tables/table1_power.csv``; powers as fractions).
    paper : pandas.DataFrame
        The paper's Table 1.
    channels : list of Channel
        Ours (:class:`psng.sky.instrument.Channel`), matched to the paper's rows by frequency.
    half_sky_patches : int, optional
        Patches of one half sky (named in the text where given).
    confidence : float, optional
        The confidence of our intervals (``tests.confidence``; named in the text where given).

    Returns
    -------
    str
        The section.
    """
    full = paper_comparison(power, paper, channels)
    comp = paper_differences(full.dropna(subset=["paper_pct"]))  # the channels the paper simulated
    unmatched = [c for c in full.channel.unique() if c not in set(comp.channel)]
    d = comp.abs_diff_pct
    interval = "our" if confidence is None else f"our {100 * confidence:g} %"
    lines = []
    if len(comp):
        per = (
            comp.assign(ad=d, beyond=comp.beyond_2_sigma)
            .groupby("channel")
            .agg(cells=("ad", "size"), mean_abs_diff=("ad", "mean"), largest=("ad", "max"), beyond_2_sigma_pct=("beyond", "mean"))
        )
        per["beyond_2_sigma_pct"] *= 100
        lines += [
            f"Our MHW powers minus the paper's, in percentage points (sigma: {interval} half-width times sqrt 2, for the paper's "
            "Monte Carlo of the same size):",
            "",
            markdown_table(per.reset_index()),
        ]
        worst = comp.loc[d.idxmax()]
        lines += [
            f"Largest difference: {worst.diff_pct:+.1f} points ({worst.channel}, {worst['filter']} {worst.statistic}, {worst.case}).",
            "",
        ]
    if unmatched:
        lines += [f"No paper value (the paper's Table 1 has no row at their frequency): {', '.join(unmatched)}.", ""]
    fa = power[(power.case == CASE_NOSOURCES) & power["filter"].isin(MHW_FILTERS)]
    if len(fa):
        lines += [
            f"False alarm (`nosources`: CMB + noise + foregrounds, no sources), MHW tests: {100 * fa.power.min():.1f} - "
            f"{100 * fa.power.max():.1f} % (paper <= 6 %).",
            "",
        ]
    half_sky = "a half sky" if half_sky_patches is None else f"a half sky ({half_sky_patches} patches)"
    lines += [f"Lowest flux limit {half_sky} detects:", "", markdown_table(detection_limits(power))]
    return "\n".join(lines)


def table1_explained_section(explained: pd.DataFrame) -> str:
    """Table 1 explained: how much of each flagged cell's difference from the paper our counts cause.

    Parameters
    ----------
    explained : pandas.DataFrame
        ``results/tables/table1_explained.csv`` (:func:`psng.analysis.power_prediction.explain_power`).

    Returns
    -------
    str
        The section: the method in one paragraph, per channel the mean differences over all cells
        and over the flagged ones, and the flagged cells.
    """
    if explained.empty:
        return "No MHW cell with sources in Table 1.\n"
    t = explained.copy()
    lines = [
        "Each MHW cell's power predicted from the filtered source cumulants: per patch, the `nosources` background's "
        "filtered k2, k3, k4 plus the eq. 14 factors times the patch's own source pixel cumulants (eqs 12-14), the "
        "statistic of eqs 18-23, the cell's threshold (from the gaussian set). `pred` uses our sources as simulated, "
        "`pred_paper_kps` the same sources scaled to the paper's Table 3 K3_ps, K4_ps (`k3_ratio`, `k4_ratio`: paper / "
        "ours). In points: `diff` = ours - paper, `pred_error` = predicted - simulated (the method's own error: eq. 14 "
        "per patch and the neglected background x source cross terms), `counts` = pred - pred_paper_kps (the part of "
        "`diff` our counts cause), `residual` = diff - counts. The counts are *calibrated* on Table 3's K_ps "
        "(`paper_fit`), so `counts` measures where that calibration misses, not a prediction. `high`, `low`: our "
        "simulated power within each noise zone. Method: `psng.analysis.power_prediction`; all cells: "
        "`results/tables/table1_explained.csv`.",
        "",
    ]
    agg = {"cells": ("diff_pct", "size"), "diff": ("diff_pct", "mean"), "counts": ("counts_pct", "mean")}
    agg |= {"residual": ("residual_pct", "mean"), "pred_error": ("pred_error_pct", "mean"), "pred_error_abs": ("pred_abs", "mean")}
    t["pred_abs"] = t["pred_error_pct"].abs()
    both = []
    for label, sel in (("all", t.index == t.index), ("flagged", t["flagged"].to_numpy(bool))):
        both.append(t[sel].groupby("channel").agg(**agg).reset_index().assign(cells_of=label))
    lines += ["Mean over cells, in points:", "", markdown_table(pd.concat(both, ignore_index=True)), ""]
    flagged = t[t["flagged"].to_numpy(bool)]
    if len(flagged):
        cols = {
            "channel": "channel",
            "flux_limit_jy": "flux_limit_jy",
            "filter": "filter",
            "statistic": "statistic",
            "power": "sim",
            "power_high": "high",
            "power_low": "low",
            "power_pred": "pred",
            "power_pred_paper_kps": "pred_paper_kps",
            "power_paper": "paper",
            "diff_pct": "diff",
            "counts_pct": "counts",
            "residual_pct": "residual",
            "counts_share": "counts_share",
            "k3_ps_ratio": "k3_ratio",
            "k4_ps_ratio": "k4_ratio",
        }
        lines += [
            "Flagged cells (beyond 2 sigma of the paper, and the paper's half-sky example), powers as fractions:",
            "",
            markdown_table(flagged[list(cols)].rename(columns=cols)),
            "",
        ]
    return "\n".join(lines)


def verify_section(table: pd.DataFrame) -> str:
    """Checks that can fail the run (``snakemake verify``): per check its cells, failures,
    tolerance and false-failure rate, each failed cell, and the known answer's detectable biases.

    Parameters
    ----------
    table : pandas.DataFrame
        ``results/checks/verify.csv`` (:func:`psng.analysis.verify.verify_table`).

    Returns
    -------
    str
        The section.
    """
    from psng.analysis.verify import DETECTION_PROBABILITY, check_rates, failures

    lines = [
        "`snakemake verify --cores 2` exits non-zero, printing one line per failed cell, when a cell's pull (its "
        "simulated mean less the prediction, in errors of that mean) is not finite or beyond its tolerance. The "
        "false-failure rate of a check is at most the sum over its cells of P(|t_(n-1)| > tolerance) for a correct run "
        "(`psng.analysis.verify`).",
        "",
        markdown_table(check_rates(table)),
        "",
    ]
    failed = failures(table)
    lines += ["Failed cells:", "", *[f"- {x}" for x in failed], ""] if failed else ["Every cell passes.", ""]
    ka = table[(table["check"] == "known_answer") & table["cell"].str.contains(r" (?:alpha|a) \(", regex=True)]
    if len(ka):
        lines += [
            f"Known answer: the smallest bias of alpha and A that fails its cell with probability {DETECTION_PROBABILITY:g} "
            "((tolerance + z) errors of the mean, in percent of the truth):",
            "",
            markdown_table(ka[["cell", "n", "pull", "tolerance", "detectable_bias_pct"]]),
            "",
        ]
    return "\n".join(lines)


def models_section(models: dict) -> str:
    """The counts, foreground and noise models of each channel (``models``: channel ->
    :func:`psng.config.models.channel_models`), with every fallback and its reason."""
    rows = [
        dict(channel=ch, counts_model=m["counts_model"], foreground_model=m["foreground_model"], noise_model=m["noise_model"])
        for ch, m in models.items()
    ]
    reasons = fallback_reasons(models)
    text = markdown_table(pd.DataFrame(rows))
    if reasons:
        text += "\nFallbacks (the paper has no row to calibrate on at these frequencies):\n\n" + "".join(f"- {r}\n" for r in reasons)
    return text


def table2_section(table2: pd.DataFrame) -> str:
    """Table 2: ours / paper for every component."""
    view = table2[["channel", "component", "k3_mean", "k3_paper_mean", "k3_ratio", "k4_mean", "k4_paper_mean", "k4_ratio"]]
    return "Mean over half skies, ours and the paper's, and ours / paper:\n\n" + markdown_table(view)


def table3_section(table3: pd.DataFrame) -> str:
    """Table 3 beside the paper, both estimators: K3, K4 and the fit's bias in errors of the mean."""
    view = table3[
        ["channel", "estimator", "flux_limit_jy", "k3_mean", "paper_k3_mean", "k3_bias_in_errors", "k4_mean", "paper_k4_mean"]
        + ["k4_bias_mean", "k4_bias_error", "k4_offset_error", "k4_bias_in_errors", "dk4_mean", "paper_dk4_mean"]
    ]
    return (
        "bias: mean over half skies of K - K_ps in errors of that mean; k4_bias_error = (rms^2 / n + k4_offset_error^2)^1/2, "
        "the half skies' scatter and the error of the subtracted gaussian-set mean (common to all half skies); dK4: "
        "|K4 - K4_ps| / K4_ps in percent (mean over half skies). K_ps (source-only) follows calibrated counts.\n\n" + markdown_table(view)
    )


def table5_section(table5: pd.DataFrame) -> str:
    """Table 5 beside the paper, both estimators, with the half skies that eqs 32-34 exclude."""
    view = table5[
        ["channel", "estimator", "flux_limit_jy", "alpha_mean", "alpha_rms", "paper_alpha_mean", "paper_alpha_rms", "a_mean"]
        + ["paper_a_mean", "n_defined", "excluded_half_skies"]
    ]
    return "excluded: half sky:reason (eqs 32-34 give no power law).\n\n" + markdown_table(view)


def recovery_section(recovery: pd.DataFrame, estimator: str) -> str:
    """The known-answer check: each quantity's bias in percent and in errors of the mean."""
    sel = recovery[recovery.estimator == estimator]
    view = sel[["channel", "flux_limit_jy", "quantity", "source", "truth", "mean", "bias_pct", "error_of_mean", "offset_in_errors"]]
    view = view.assign(recovered=sel.recovered.map({True: "yes", False: "NO"}))
    n_bad = int((~sel.recovered).sum())
    verdict = "every quantity recovered" if n_bad == 0 else f"{n_bad} quantities NOT recovered"
    return f"Estimator `{estimator}`: {verdict} (within the tolerance in errors of the mean).\n\n" + markdown_table(view)


def scales_section(scales: dict) -> str:
    """The optimal scales (channel -> the scales file's dict)."""
    rows = []
    for channel, entry in scales.items():
        for f in MHW_FILTERS:
            e = entry[f]
            rows.append(dict(channel=channel, filter=f, r_opt_arcmin=e["scale_arcmin"], amplification=e["amplification"]))
    return markdown_table(pd.DataFrame(rows))


def eq14_section(check: pd.DataFrame, design: pd.DataFrame) -> str:
    """The analytic relations against the source-only maps: per quantity, the range of
    measured / predicted (eqs 13, 14 x eqs 27, 29) and the largest |pull| in standard errors
    of the mean; and eq. 14 alone (``design``: g, h against the measured pixel cumulants)."""
    kind = check["filter"].where(~check["filter"].str.startswith("mhw"), "mhw1-3")
    label = kind + " " + check.statistic
    view = (
        check.assign(quantity=label, abs_pull=check.pull_counts.abs())
        .groupby("quantity")
        .agg(
            rows=("ratio_counts", "size"),
            ratio_min=("ratio_counts", "min"),
            ratio_max=("ratio_counts", "max"),
            largest_pull=("abs_pull", "max"),
        )
        .reset_index()
    )
    alone = design.groupby(["channel", "m"]).ratio.agg(["min", "max"]).reset_index()
    return (
        "Measured / predicted from the counts integrals, and the largest |pull| (standard errors of the mean; rows of one "
        "flux limit share their sources):\n\n" + markdown_table(view) + "\nEq. 14 alone (filtered over pixel cumulants of the "
        "same source maps, over the eq. 14 coefficient), per channel and order m:\n\n" + markdown_table(alone)
    )


def summary_page(
    *,
    scales,
    table1,
    table1_explained,
    paper_table1,
    table2,
    table3,
    table5,
    recovery,
    checks,
    eq14,
    design,
    verify,
    benchmarks: dict,
    plan: dict,
    seed: int,
    counts_model: str,
    foreground_model: str,
    noise_model: str,
    estimator: str,
    instrument: dict,
    models: dict,
    half_skies: int,
    half_sky_patches: int,
    pixel_arcmin: float,
    confidence: float,
    background_files=(),
    sphere=(),
) -> str:
    """``results/summary.md``: every section, from the workflow's outputs.

    Parameters
    ----------
    scales : list of str
        The optimal-scale files (rule optimal_scales).
    table1, table2, table3, table5 : str
        The tables' CSVs.
    table1_explained : str
        Table 1 explained (rule table1_explained).
    paper_table1 : str
        The paper's Table 1 (its directory is named as where the paper's values come from).
    recovery : list of str
        The known-answer check's CSVs (rule powerlaw_check).
    checks : list of str
        Check CSVs shown whole, each under its file name.
    eq14 : str
        The eq. 14 check (rule eq14_check).
    design : list of str
        The eq. 14 designs of rule cumulant_fit.
    verify : str
        The checks' verdicts (rule verify_report).
    benchmarks : dict
        :func:`read_benchmarks`.
    plan : dict
        The Monte Carlo's plan (:func:`psng.config.plan.patch_plan`).
    seed, counts_model, foreground_model, noise_model, estimator
        The configuration the page names.
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``.
    models : dict
        Channel -> :func:`psng.config.models.channel_models`.
    half_skies, half_sky_patches : int
        The fit set's half skies and their patches.
    pixel_arcmin : float
        The patch's pixel side (arcmin).
    confidence : float
        The confidence of Table 1's intervals.
    background_files : iterable of str
        The background jobs' files, measured where they exist (:func:`monte_carlo_section`).
    sphere : iterable of str
        The flat-vs-sphere section (rule sphere_comparison), appended as it is: rule
        sphere_summary's; empty for ``results/summary.md``.

    Returns
    -------
    str
        The page.
    """
    paper_dir = os.path.dirname(str(paper_table1)) + "/"
    sections = [
        "# Summary of the run: every comparison with the paper",
        "",
        "Generated by the `summary` rule from `results/` (do not edit). Configuration: "
        f"seed {seed}, counts `{counts_model}`, foregrounds `{foreground_model}`, noise `{noise_model}`, "
        f"cumulant-fit estimator `{estimator}`. Paper values from `{paper_dir}`.",
        "",
        "## What is calibrated and what is predicted",
        "",
        "A published number that a model is fitted to is no longer a test of the project: every comparison below with a "
        "*calibrated* number checks only that the calibration worked.",
        "",
        published_numbers_table(half_skies, half_sky_patches, pixel_arcmin),
        "## The Monte Carlo",
        "",
        monte_carlo_section(plan, background_files),
        "## Models of each channel",
        "",
        models_section(models),
        "## Run cost",
        "",
        run_cost(benchmarks, plan),
        "## Optimal scales (eqs 6-7)",
        "",
        scales_section(read_scales(scales)),
        "## Table 1: power of the tests (predicted)",
        "",
        table1_section(
            pd.read_csv(table1),
            read_paper_table(paper_table1),
            channels_of(instrument),
            half_sky_patches=half_sky_patches,
            confidence=confidence,
        ),
        "### Table 1 explained: the power predicted from the filtered source cumulants",
        "",
        table1_explained_section(pd.read_csv(table1_explained)),
        "## Table 2: cumulants of each component (noise, CMB predicted; sources, foregrounds calibrated)",
        "",
        table2_section(pd.read_csv(table2)),
    ]
    for path in checks:
        sections += [f"### Check `{Path(path).stem}`", "", markdown_table(pd.read_csv(path)), ""]
    sections += [
        "### Check `eq14_sources`: eqs 13, 14, 27, 29 against the source-only maps",
        "",
        eq14_section(pd.read_csv(eq14), read_all(design, pd.read_csv)),
        "## Table 3: the MHWF cumulant fit (K predicted; K_ps calibrated)",
        "",
        table3_section(pd.read_csv(table3)),
        "## Table 5: the power-law fit (alpha, A predicted; alpha_ps, A_ps calibrated)",
        "",
        table5_section(pd.read_csv(table5)),
        "## Known answer: an exact power law through the whole chain",
        "",
        recovery_section(read_all(recovery, pd.read_csv), estimator),
        "## Checks that can fail the run (`snakemake verify`)",
        "",
        verify_section(pd.read_csv(verify)),
    ]
    sections += [Path(path).read_text() for path in sphere]
    return "\n".join(sections)
