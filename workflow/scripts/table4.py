"""Table 4: K3_ps, K4_ps of every counts model (source-only pixel maps of rule
simulate_source_counts, mean +- rms over half skies), and how well one half sky's MHWF
estimates tell each pair of models apart (psng.analysis.validation)."""

import pandas as pd

from psng.analysis.validation import model_separation, source_only_half_skies, table4_counts_models
from psng.outputs.io import log_to
from psng.outputs.markdown import markdown_table
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
# the files, in the order of the rule's inputs: (model, channel) pairs, model-major; a channel
# has only the models that cover it (a cumulant_fit model needs the paper's rows at its frequency)
keys = [tuple(pair) for pair in p.pairs]
files = dict(zip(keys, sm.input.source_counts, strict=True))
paper3 = pd.read_csv(sm.input.paper[0], comment="#")
paper4 = pd.read_csv(sm.input.paper[1], comment="#")
tables, pairs = [], []
for name, half_file in zip(p.channels, sm.input.half_skies, strict=True):
    channel = Channel.from_config(name, p.instrument[name])
    models = [model for model, ch in keys if ch == name]
    print(f"{name}: counts models {models}; the Monte Carlo draws from {p.simulated[name]!r}")
    sims = pd.concat([pd.read_parquet(files[model, name]) for model in models], ignore_index=True)
    agg = table4_counts_models(source_only_half_skies(sims, models, p.flux_limits_jy), channel, paper3, paper4)
    tables.append(agg)
    # one half sky's MHWF estimate scatters by the rms over half skies of Table 3 (the
    # simulated counts, p.simulated); a pair of models is told apart by |K_a - K_b| / that rms
    estimates = pd.read_parquet(half_file, filters=[("estimator", "==", p.estimator)])
    pairs.append(model_separation(agg, estimates, models, p.flux_limits_jy))
table = pd.concat(tables, ignore_index=True)
pair_table = pd.concat(pairs, ignore_index=True)
table.to_csv(sm.output.csv, index=False, float_format="%.6g")
table.to_parquet(sm.output.parquet, index=False)
pair_table.to_csv(sm.output.separation, index=False, float_format="%.4g")
lines = [
    "# Table 4: K3_ps and K4_ps of each counts model (source-only pixel maps)",
    "",
    f"Mean +- rms over {p.half_skies} half skies of {p.patches_per_half_sky} patches. Paper: the De Zotti counts it simulated "
    "(Table 3 K_ps) and the Toffolatti et al. (1998) counts (Table 4); empty: no paper value at that frequency. "
    "A channel lists the counts models that cover it (a model fitted to the paper's rows only at the paper's "
    "frequencies). The Monte Carlo draws from " + ", ".join(f"`{p.simulated[name]}` ({name})" for name in p.channels) + ".",
    "",
]
for name, block in table.groupby("channel", sort=False):
    view = block.pivot_table(index="flux_limit_jy", columns="model", values=["k3_ps_mean", "k4_ps_mean"]).sort_index(ascending=False)
    view.columns = [f"{'K3' if c.startswith('k3') else 'K4'} {m}" for c, m in view.columns]
    view = view.reset_index()
    ref = block.drop_duplicates("flux_limit_jy").set_index("flux_limit_jy")
    for m, label in (("k3", "K3"), ("k4", "K4")):
        view[f"{label} paper (De Zotti)"] = view.flux_limit_jy.map(ref[f"{m}_paper_dezotti"])
        view[f"{label} paper (Toffolatti)"] = view.flux_limit_jy.map(ref[f"{m}_paper_toffolatti"])
    lines += [f"## {name}", "", markdown_table(view), ""]
lines += [
    "## How far apart one half sky puts each pair of models",
    "",
    f"|K_a - K_b| in units of the rms over half skies of the MHWF estimate (Table 3, simulated counts, estimator `{p.estimator}`):",
    "",
    markdown_table(pair_table[pair_table.flux_limit_jy.isin(p.separation_flux_limits_jy)]),
]
with open(sm.output.md, "w") as f:
    f.write("\n".join(lines))
print("\n".join(lines))
