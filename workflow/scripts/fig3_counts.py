"""Figure 3: each channel's counts model against the power laws fitted at one flux limit
(reporting.fit_flux_limit_jy; the paper's: 1 Jy), from the MHWF estimates and from the
source-only cumulants, 0.01-1 Jy."""

import json

import matplotlib
import numpy as np
import pandas as pd

from psng.outputs.io import log_to, save_figure
from psng.sky.counts import from_json_dict

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
table = pd.read_parquet(sm.input.table5)
table = table[table.estimator == p.estimator]
s = np.logspace(-2, 0, 200)
ncols = min(len(p.channels), 3)  # rows of at most three channels
nrows = -(-len(p.channels) // ncols)
fig, axes = plt.subplots(nrows, ncols, figsize=(5.5 * ncols, 4.5 * nrows), squeeze=False)
for ax in axes.flat[len(p.channels) :]:
    ax.set_axis_off()
for ax, name, counts_file in zip(axes.flat, p.channels, sm.input.counts, strict=False):
    with open(counts_file) as f:
        counts = from_json_dict(json.load(f))
    # the channel's own counts model: source_counts.model, or its fallback where the paper has no row
    ax.loglog(s, s**2.5 * counts.dnds(s), "k-", lw=2, label=f"counts model ({p.models[name]})")
    row = table[(table.channel == name) & np.isclose(table.flux_limit_jy, p.flux_limit_jy)]
    if len(row):
        r = row.iloc[0]
        for alpha, amp, label, style in (
            (r.alpha_mean, r.a_mean, f"MHWF fit ({p.estimator})", "C1--"),
            (r.alpha_ps_mean, r.a_ps_mean, "source-only cumulants", "C0:"),
        ):
            if np.isfinite(alpha):
                ax.loglog(s, s**2.5 * amp * s**-alpha, style, lw=1.8, label=f"{label}: alpha = {alpha:.2f}, A = {amp:.1f}")
        print(f"{name}: MHWF alpha {r.alpha_mean:.3f} A {r.a_mean:.2f}; source-only alpha {r.alpha_ps_mean:.3f} A {r.a_ps_mean:.2f}")
    ax.axvspan(0.1, 1.0, color="grey", alpha=0.1)
    ax.set_xlabel("S (Jy)")
    ax.set_ylabel("S^2.5 dn/dS (Jy^1.5 sr^-1)")
    ax.set_title(f"{name}: power laws fitted at S_lim = {p.flux_limit_jy:g} Jy", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
fig.tight_layout()
save_figure(fig, sm.output)
