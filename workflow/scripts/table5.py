"""Table 5: slope and amplitude of dn/dS = A S^-alpha per half sky (eqs 32-34), from the MHWF
estimates and from the source-only cumulants."""

import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, estimator_order, powerlaw_half_skies
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to
from psng.outputs.markdown import markdown_table
from psng.outputs.markdown import plus_minus as pm
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
patch = FlatPatch.from_config(p.patch)
paper = pd.read_csv(sm.input.paper, comment="#")
tables, halves = [], []
for name, half_file in zip(p.channels, sm.input.half_skies, strict=True):
    channel = Channel.from_config(name, p.instrument[name])
    agg, rows = powerlaw_half_skies(pd.read_parquet(half_file), channel, patch.pixel_area_sr)
    agg.insert(0, "channel", name)
    rows.insert(0, "channel", name)
    ref = channel.paper_rows(paper).set_index("flux_limit_jy")
    for c in (
        "alpha_mean",
        "alpha_rms",
        "alpha_ps_mean",
        "alpha_ps_rms",
        "dalpha_mean",
        "a_mean",
        "a_rms",
        "a_ps_mean",
        "a_ps_rms",
        "da_mean",
    ):
        agg[f"paper_{c}"] = agg.flux_limit_jy.map(ref[c])
    tables.append(agg.sort_values(["estimator", "flux_limit_jy"], ascending=[True, False], key=estimator_order(p.estimator)))
    halves.append(rows)
table = pd.concat(tables, ignore_index=True)
table["default"] = table.estimator == p.estimator
table.to_csv(sm.output.csv, index=False, float_format="%.6g")
table.to_parquet(sm.output.parquet, index=False)
pd.concat(halves, ignore_index=True).to_parquet(sm.output.half_skies, index=False)


lines = [
    "# Table 5: power-law fit dn/dS = A S^-alpha from K3 and K4 (eqs 32-34)",
    "",
    "Per half sky from its mean MHWF estimates (alpha, A) and from its source-only cumulants (alpha_ps, A_ps); "
    "mean +- rms over the half skies where eqs 32-34 give a power law (alpha < 4, K3, K4 > 0: n defined). "
    "A in Jy^(alpha-1) sr^-1 (dn/dS per Jy per sr, S in Jy). d: |x - x_ps| / x_ps per half sky, percent. Paper in brackets. "
    "excluded: half skies where eqs 32-34 give no power law (half sky:reason; c >= 1 or K3, K4 <= 0). "
    "alpha_ps and A_ps come from counts *fitted* to the paper's K_ps (calibration, not prediction).",
    "",
    f"Estimators as in Table 3; the default is `{p.estimator}`.",
    "",
]
for (name, estimator), block in table.groupby(["channel", "estimator"], sort=False):
    view = pd.DataFrame(
        {
            "S_lim (Jy)": block.flux_limit_jy,
            "n": block.n_defined,
            "excluded": block.excluded_half_skies,
            "alpha": [f"{pm(r.alpha_mean, r.alpha_rms)} ({pm(r.paper_alpha_mean, r.paper_alpha_rms)})" for r in block.itertuples()],
            "alpha_ps": [
                f"{pm(r.alpha_ps_mean, r.alpha_ps_rms)} ({pm(r.paper_alpha_ps_mean, r.paper_alpha_ps_rms)})" for r in block.itertuples()
            ],
            "d alpha %": [
                f"{pm(r.dalpha_mean, r.dalpha_rms)} ({'' if pd.isna(r.paper_dalpha_mean) else r.paper_dalpha_mean})"
                for r in block.itertuples()
            ],
            "A": [f"{pm(r.a_mean, r.a_rms)} ({pm(r.paper_a_mean, r.paper_a_rms)})" for r in block.itertuples()],
            "A_ps": [f"{pm(r.a_ps_mean, r.a_ps_rms)} ({pm(r.paper_a_ps_mean, r.paper_a_ps_rms)})" for r in block.itertuples()],
            "d A %": [f"{pm(r.da_mean, r.da_rms)} ({'' if pd.isna(r.paper_da_mean) else r.paper_da_mean})" for r in block.itertuples()],
        }
    )
    tag = "default" if estimator == p.estimator else "alternative"
    lines += [f"## {name}, `{estimator}` ({tag}): subtracts the gaussian set's mean {ESTIMATORS[estimator]} cumulants", ""]
    lines += [markdown_table(view), ""]
with open(sm.output.md, "w") as f:
    f.write("\n".join(lines))
print("\n".join(lines))
