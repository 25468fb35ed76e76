"""Table 1: the power of the skewness and kurtosis tests (tidy CSV and Parquet, and a
paper-layout Markdown with the paper's values beside ours)."""

import pandas as pd

from psng.analysis.power import PAPER_EXAMPLE_POWER, half_sky_detection
from psng.analysis.power_table import TEST_COLUMNS, TEST_ROWS, detection_limits, headline, paper_comparison, power_table
from psng.config.plan import patch_plan
from psng.labels import MHW_FILTERS, case_flux_limit
from psng.outputs.io import log_to, pivot_unique, read_patches
from psng.outputs.markdown import fmt, markdown_table
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
cols = list(TEST_COLUMNS)


def read(files):
    return read_patches(files, expected=patch_plan(sm.config), columns=cols, filters=TEST_ROWS)


tests = p.tests
table = power_table(
    read(sm.input.null),
    read(sm.input.power),
    read(sm.input.fit) if sm.input.fit else None,
    significance=tests["significance"],
    per_zone=tests["per_zone_thresholds"],
    confidence=tests["confidence"],
    interval=tests["interval"],
    half_sky_patches=p.half_sky_patches,
    half_sky_rule=tests["half_sky_rule"],
    detection_probability=tests["half_sky_detection_probability"],
)
head = headline(table)
# the models each channel's sky is drawn from (a fallback where the paper has no row to calibrate on)
for key in ("counts_model", "foreground_model", "noise_model"):
    head[key] = head.channel.map({ch: m[key] for ch, m in p.models.items()})
for m in p.models.values():
    for reason in (m["counts_model_reason"], m["foreground_model_reason"]):
        if reason:
            print(f"fallback: {reason}")
head.to_csv(sm.output.csv, index=False, float_format="%.6g")
head.to_parquet(sm.output.parquet, index=False)
table[table["dwt_level"].notna()].to_csv(sm.output.bands, index=False, float_format="%.6g")

paper = pd.read_csv(sm.input.paper, comment="#")
channels = [Channel.from_config(name, block) for name, block in p.instrument.items()]
comp = paper_comparison(head, paper, channels)
limits = detection_limits(head)
example = float(
    half_sky_detection(PAPER_EXAMPLE_POWER, p.half_sky_patches, tests["significance"], tests["significance"], tests["half_sky_rule"])
)
lines = [
    "# Table 1: power of the one-sided skewness and kurtosis tests",
    "",
    f"Thresholds: the {100 * (1 - tests['significance']):g}th percentile of the gaussian set (CMB + noise), "
    f"{'per noise zone' if tests['per_zone_thresholds'] else 'zones mixed as simulated (2:1)'}. "
    f"Power in percent; +- is the half-width of the {100 * tests['confidence']:g}% {tests['interval']} interval. "
    "Each cell: ours (paper) [ours - paper].",
    "",
]
fallbacks = [r for m in p.models.values() for r in (m["counts_model_reason"], m["foreground_model_reason"]) if r]
if fallbacks:
    lines += [
        "Models: "
        + "; ".join(f"{ch} counts `{m['counts_model']}`, foregrounds `{m['foreground_model']}`" for ch, m in p.models.items())
        + "."
    ]
    lines += ["", *[f"- fallback: {r}" for r in fallbacks], ""]
for channel, block in comp.groupby("channel", sort=False):
    lines += [f"## {channel}", ""]
    wide = []
    for _, rows in block.groupby("case", sort=False):
        cell = {"flux limit (Jy)": "no sources" if pd.isna(rows.flux_limit_jy.iloc[0]) else fmt(rows.flux_limit_jy.iloc[0])}
        for _, r in rows.iterrows():
            key = f"{r.statistic[0]} {r['filter'].upper()}"
            if pd.isna(r.paper_pct):
                cell[key] = f"{r.ours_pct:.1f} +- {r.mc_halfwidth_pct:.1f} (no paper value)"
            else:
                cell[key] = f"{r.ours_pct:.1f} +- {r.mc_halfwidth_pct:.1f} ({r.paper_pct:g}) [{r.diff_pct:+.1f}]"
        wide.append(cell)
    lines += [markdown_table(pd.DataFrame(wide)), ""]
    if block.paper_pct.isna().all():
        lines += ["No paper value: the paper's Table 1 has no row at this frequency.", ""]
        continue
    d = block.diff_pct.abs()
    worst = block.loc[d.idxmax()]
    lines += [
        f"Mean |ours - paper| = {d.mean():.1f} points; largest = {d.max():.1f} ({worst['filter']} {worst.statistic}, {worst.case}).",
        "",
    ]
matched = comp.dropna(subset=["paper_pct"])
if len(matched):
    d = matched.diff_pct.abs()
    beyond = (d > 2 * matched.mc_halfwidth_pct * 1.4142).mean() * 100
    names = matched.channel.unique()
    which = "Both channels" if len(names) == 2 else f"Channels with paper values ({', '.join(names)})"
    lines += [
        f"**{which}:** mean |ours - paper| = {d.mean():.1f} points, largest {d.max():.1f}; {beyond:.0f}% of cells differ by more "
        "than twice the combined Monte Carlo 1-sigma (ours and the paper's, both about 1000 simulations).",
        "",
    ]

lines += ["## Daubechies (best detail band per case, as the paper plotted)", ""]
dwt = head[head["dwt_level"].notna()].copy()
if len(dwt):
    dwt["band"] = dwt.apply(lambda r: f"L{int(r.dwt_level)}{r.dwt_band}", axis=1)
    dwt["cell"] = dwt.apply(lambda r: f"{100 * r.power:.1f} ({r.band})", axis=1)
    dwt["order"] = dwt.flux_limit_jy.fillna(-1.0)
    wide = pivot_unique(dwt, ["channel", "order", "case"], ["filter", "statistic"], "cell")
    wide.columns = [f"{s[0]} {f}" for f, s in wide.columns]
    wide = wide[sorted(wide.columns, key=lambda c: (c.split()[1], c[0] == "k"))].reset_index().drop(columns="order")
    lines += [markdown_table(wide), ""]

lines += ["## Combined statistic (linear discriminant over the six MHW statistics, null covariance)", ""]
comb = head[head["filter"] == "combined"]
if len(comb):
    mhw_best = head[head["filter"].isin(MHW_FILTERS)].groupby(["channel", "case"]).power.max().rename("best_single")
    comb = comb.join(mhw_best, on=["channel", "case"])
    view = comb[["channel", "case", "trained_at_jy", "power", "power_lo", "power_hi", "best_single", "half_sky_detection_prob"]].copy()
    view["order"] = view.case.map(lambda c: -1.0 if case_flux_limit(c) is None else case_flux_limit(c))
    view = view.sort_values(["channel", "order"]).drop(columns="order")
    for c in ("power", "power_lo", "power_hi", "best_single"):
        view[c] = (100 * view[c]).round(1) + 0.0  # percent (+ 0.0: no "-0")
    lines += [markdown_table(view), ""]

lines += [
    "## Half sky",
    "",
    f"With {p.half_sky_patches} patches a Gaussian sky exceeds the threshold in more than "
    f"{int(head.half_sky_critical_count.iloc[0])} of them with probability about {tests['significance']} ({tests['half_sky_rule']} rule); "
    f"a case is detected when it does so with probability >= {tests['half_sky_detection_probability']}.",
    "",
    f"The paper's own example (section 3: 70 GHz, 0.4 Jy, MHW2 kurtosis, power {PAPER_EXAMPLE_POWER}) gives "
    f"P = {example:.4f}, which the paper quotes as 0.95 and calls a detection: under this rule it is "
    f"{'a detection' if example >= tests['half_sky_detection_probability'] else 'not a detection'}; "
    f"under a literal 0.95 it would {'' if example >= 0.95 else 'not '}be.",
    "",
    markdown_table(limits),
]
with open(sm.output.md, "w") as f:
    f.write("\n".join(lines))
print("\n".join(lines))
