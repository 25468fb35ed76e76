"""Figure 2: power against flux limit, skewness and kurtosis, 70 and 100 GHz, for MHW1-3 and
the Daubechies wavelets (best band), with the paper's Table 1 as markers."""

import matplotlib
import numpy as np
import pandas as pd

from psng.outputs.io import log_to, save_figure
from psng.sky.instrument import Channel

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
table = pd.read_parquet(sm.input.table)
paper = pd.read_csv(sm.input.paper, comment="#")
channels = list(sm.params.channels)
styles = {"mhw1": ("C0", "-"), "mhw2": ("C1", "-"), "mhw3": ("C2", "-"), "db2": ("C3", "--"), "db4": ("C4", ":"), "combined": ("k", "-.")}
fig, axes = plt.subplots(len(channels), 2, figsize=(10, 4 * len(channels)), squeeze=False, sharex=True, sharey=True)
for row, channel in enumerate(channels):
    paper_rows = Channel.from_config(channel, sm.params.instrument[channel]).paper_rows(paper)
    for col, (statistic, prefix) in enumerate((("skewness", "s"), ("kurtosis", "k"))):
        ax = axes[row, col]
        for filt, (colour, ls) in styles.items():
            stat = "linear_discriminant" if filt == "combined" else statistic
            if filt == "combined" and col == 0:
                continue  # one combined statistic: drawn in the kurtosis panels
            sel = table[(table.channel == channel) & (table["filter"] == filt) & (table.statistic == stat) & table.flux_limit_jy.notna()]
            if sel.empty:
                continue
            sel = sel.sort_values("flux_limit_jy")
            x = sel.flux_limit_jy.to_numpy()
            ax.plot(x, 100 * sel.power, color=colour, ls=ls, label=filt.upper() if filt.startswith("mhw") else filt)
            ax.fill_between(x, 100 * sel.power_lo, 100 * sel.power_hi, color=colour, alpha=0.15, lw=0)
            if filt.startswith("mhw"):
                ref = paper_rows[paper_rows.flux_limit_jy.notna()]
                ax.plot(ref.flux_limit_jy, ref[f"{prefix}_{filt}"], "o", color=colour, mfc="none", ms=5)
        ax.axhline(5, color="grey", lw=0.8, ls=":")
        ax.set_title(f"{channel}: {statistic}", fontsize=10)
        ax.set_xlabel("flux limit (Jy)")
        ax.set_ylabel("power (%)")
        ax.set_ylim(0, 100)
        ax.grid(alpha=0.3)
axes[0, 1].plot([], [], "o", color="grey", mfc="none", label="paper (Table 1)")
axes[0, 1].legend(fontsize=8, loc="upper left")
fig.suptitle("Power of the one-sided tests at 5% significance (bands: 68% intervals)", fontsize=11)
fig.tight_layout()
save_figure(fig, sm.output)
print(f"wrote {list(sm.output)}; {np.sum(table.flux_limit_jy.notna())} rows plotted from")
