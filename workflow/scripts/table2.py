"""Table 2: K3 and K4 of each simulated component, mean and rms over the half skies."""

import pandas as pd

from psng.analysis.cumulant_fit import component_cumulants
from psng.config.plan import patch_plan
from psng.outputs.io import log_to, read_patches
from psng.outputs.markdown import markdown_table
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
cols = ["channel", "case", "flux_limit_jy", "zone", "patch", "half_sky", "component", "filter", "k3", "k4"]
rows = read_patches(sm.input.fit, expected=patch_plan(sm.config), columns=cols, filters=[("filter", "in", ["pixel", "beam"])])
paper = pd.read_csv(sm.input.paper, comment="#")
tables = []
for name in p.channels:
    t = component_cumulants(rows[rows.channel == name], p.flux_limits_jy)
    t.insert(0, "channel", name)
    ref = Channel.from_config(name, p.instrument[name]).paper_rows(paper).set_index("component")
    for stat in ("k3", "k4"):
        t[f"{stat}_paper_mean"] = t.component.map(ref[f"{stat}_mean"])
        t[f"{stat}_paper_rms"] = t.component.map(ref[f"{stat}_rms"])
        t[f"{stat}_ratio"] = t[f"{stat}_mean"] / t[f"{stat}_paper_mean"]
    tables.append(t)
table = pd.concat(tables, ignore_index=True)
table.to_csv(sm.output.csv, index=False, float_format="%.6g")
table.to_parquet(sm.output.parquet, index=False)
view = table.assign(
    K3=table.apply(lambda r: f"{r.k3_mean:.2e} +- {r.k3_rms:.1e}", axis=1),
    K3_paper=table.apply(lambda r: f"{r.k3_paper_mean:.2e} +- {r.k3_paper_rms:.1e}", axis=1),
    K4=table.apply(lambda r: f"{r.k4_mean:.2e} +- {r.k4_rms:.1e}", axis=1),
    K4_paper=table.apply(lambda r: f"{r.k4_paper_mean:.2e} +- {r.k4_paper_rms:.1e}", axis=1),
)[["channel", "component", "K3", "K3_paper", "k3_ratio", "K4", "K4_paper", "k4_ratio"]]
text = (
    "# Table 2: K3 and K4 of each component (Delta T / T), mean +- rms over the half skies\n\n"
    "Noise rows unfiltered (per zone); CMB, Galactic foregrounds and point sources after the beam. "
    "Ratio: ours / paper (means).\n\n" + markdown_table(view)
)
with open(sm.output.md, "w") as f:
    f.write(text)
print(text)
