"""Figure 2: the power of the tests against the flux limit, drawn from Table 1 with the paper's values
as markers. The derivation: ``docs/models.md``, "The tests of section 3 (Table 1, Figure 2)"."""

from __future__ import annotations

import pandas as pd

from psng.labels import COMBINED, COMBINED_STATISTIC
from psng.sky.instrument import Channel

__all__ = [
    "FIGURE2_STYLES",
    "figure2",
]


#: Figure 2's tests: colour and line style of each filter's curve.
FIGURE2_STYLES = {
    "mhw1": ("C0", "-"),
    "mhw2": ("C1", "-"),
    "mhw3": ("C2", "-"),
    "db2": ("C3", "--"),
    "db4": ("C4", ":"),
    COMBINED: ("k", "-."),
}


def figure2(table: pd.DataFrame, paper: pd.DataFrame, instrument: dict, channels, *, significance: float, confidence: float):
    """Figure 2: power against flux limit, skewness and kurtosis, per channel, for MHW1-3, the
    Daubechies wavelets (best band) and the combined statistic, with the paper's Table 1 as markers.

    Parameters
    ----------
    table : pandas.DataFrame
        Table 1 (:func:`psng.outputs.table1.table1_frame`; power as a fraction, flux limits in Jy).
    paper : pandas.DataFrame
        The paper's Table 1 (power in percent).
    instrument : dict
        Channel -> ``frequency_ghz``, ``fwhm_arcmin``.
    channels : list of str
        The channels, one row of panels each.
    significance : float
        The tests' false-alarm rate (a dotted line).
    confidence : float
        The confidence of the bands (``tests.confidence``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(channels), 2, figsize=(10, 4 * len(channels)), squeeze=False, sharex=True, sharey=True)
    for row, channel in enumerate(channels):
        paper_rows = Channel.from_config(channel, instrument[channel]).paper_rows(paper)
        for col, (statistic, prefix) in enumerate((("skewness", "s"), ("kurtosis", "k"))):
            ax = axes[row, col]
            for filt, (colour, ls) in FIGURE2_STYLES.items():
                stat = COMBINED_STATISTIC if filt == COMBINED else statistic
                if filt == COMBINED and col == 0:
                    continue  # one combined statistic: drawn in the kurtosis panels
                sel = table[
                    (table.channel == channel) & (table["filter"] == filt) & (table.statistic == stat) & table.flux_limit_jy.notna()
                ]
                if sel.empty:
                    continue
                sel = sel.sort_values("flux_limit_jy")
                x = sel.flux_limit_jy.to_numpy()
                ax.plot(x, 100 * sel.power, color=colour, ls=ls, label=filt.upper() if filt.startswith("mhw") else filt)
                ax.fill_between(x, 100 * sel.power_lo, 100 * sel.power_hi, color=colour, alpha=0.15, lw=0)
                if filt.startswith("mhw"):
                    ref = paper_rows[paper_rows.flux_limit_jy.notna()]
                    ax.plot(ref.flux_limit_jy, ref[f"{prefix}_{filt}"], "o", color=colour, mfc="none", ms=5)
            ax.axhline(100 * significance, color="grey", lw=0.8, ls=":")
            ax.set_title(f"{channel}: {statistic}", fontsize=10)
            ax.set_xlabel("flux limit (Jy)")
            ax.set_ylabel("power (%)")
            ax.set_ylim(0, 100)
            ax.grid(alpha=0.3)
    axes[0, 1].plot([], [], "o", color="grey", mfc="none", label="paper (Table 1)")
    axes[0, 1].legend(fontsize=8, loc="upper left")
    fig.suptitle(
        f"Power of the one-sided tests at {100 * significance:g}% significance (bands: {100 * confidence:g}% intervals)", fontsize=11
    )
    fig.tight_layout()
    return fig
