"""Table 3: the MHWF estimates of K3, K4 next to the source-only K3_ps, K4_ps and the paper."""

import pandas as pd

from psng.analysis.cumulant_fit import ESTIMATORS, estimator_order, fit_bias
from psng.outputs.io import log_to
from psng.outputs.markdown import markdown_table
from psng.outputs.markdown import plus_minus as pm
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
paper = pd.read_csv(sm.input.paper, comment="#")
tables, designs = [], []
for channel, half_file, design_file in zip(sm.params.channels, sm.input.half_skies, sm.input.design, strict=True):
    per_half = pd.read_parquet(half_file)
    agg = fit_bias(per_half).sort_values(["estimator", "flux_limit_jy"], ascending=[True, False], key=estimator_order(sm.params.estimator))
    agg.insert(0, "channel", channel)
    ref = Channel.from_config(channel, sm.params.instrument[channel]).paper_rows(paper).set_index("flux_limit_jy")
    for c in ("k3_mean", "k3_ps_mean", "dk3_mean", "k4_mean", "k4_ps_mean", "dk4_mean", "k3_rms", "k4_rms"):
        agg[f"paper_{c}"] = agg.flux_limit_jy.map(ref[c]).astype(float)  # NaN: no paper value
    # the models the channel's sky is drawn from (a fallback where the paper has no row to calibrate on)
    models = sm.params.models[channel]
    agg["counts_model"] = models["counts_model"]
    agg["foreground_model"] = models["foreground_model"]
    for reason in (models["counts_model_reason"], models["foreground_model_reason"]):
        if reason:
            print(f"fallback: {reason}")
    tables.append(agg)
    designs.append(pd.read_csv(design_file))
table = pd.concat(tables, ignore_index=True)
table["default"] = table.estimator == sm.params.estimator
table.to_csv(sm.output.csv, index=False, float_format="%.6g")
table.to_parquet(sm.output.parquet, index=False)
design = pd.concat(designs, ignore_index=True)


lines = [
    "# Table 3: point-source cumulants from the chi-squared (GLS) fit of MHW1-3 at three scales",
    "",
    "Per patch: the nine K3 (K4) of the total map filtered with MHW1-3 at R_opt - 1', R_opt, R_opt + 1', less the gaussian "
    "set's mean contribution, fitted to g K3 (h K4) with the covariance of the CMB + noise simulations of the patch's zone "
    "(eqs 24-25); mean over each half sky (126 patches); mean +- rms over the half skies. K_ps: the same patches' source-only "
    "pixel maps (they follow the counts model of the channel, below; `paper_fit` is *fitted* to the paper's K_ps: those "
    "columns are then calibration, not prediction). dK: |K - K_ps| / K_ps per half sky, percent. Paper values in brackets "
    "(no paper value: the paper has no row at that frequency). "
    "bias: mean over half skies of K - K_ps in errors of that mean (the half skies' rms / sqrt(n) and the error of the "
    "subtracted gaussian-set mean, common to all half skies, in quadrature).",
    "",
    "Estimators: `gaussian_total` subtracts the gaussian set's mean *total* (CMB + noise) filtered K3, K4, which carries the "
    "finite-patch bias of the sample K4 (-3 Var(m2)); `noise_only` subtracts its mean noise K3, K4, as the paper did. "
    f"The default (used by Table 4, Figure 3 and the known-answer check) is `{sm.params.estimator}`.",
    "",
]


for (channel, estimator), block in table.groupby(["channel", "estimator"], sort=False):
    # a channel the paper did not simulate: no brackets, one line below the table says so
    has_paper = block.paper_k3_mean.notna().any()

    def with_paper(text, value, has_paper=has_paper):
        """ " (paper)" beside ours; " (no paper value)" at a flux limit the paper lacks."""
        if not has_paper:
            return ""
        return " (no paper value)" if pd.isna(value) else f" ({text})"

    view = pd.DataFrame(
        {
            "S_lim (Jy)": block.flux_limit_jy,
            "K3": [
                f"{pm(r.k3_mean, r.k3_rms)}{with_paper(pm(r.paper_k3_mean, r.paper_k3_rms), r.paper_k3_mean)}" for r in block.itertuples()
            ],
            "K3_ps": [
                f"{pm(r.k3_ps_mean, r.k3_ps_rms)}{with_paper(f'{r.paper_k3_ps_mean:.3g}', r.paper_k3_ps_mean)}" for r in block.itertuples()
            ],
            "dK3 %": [f"{pm(r.dk3_mean, r.dk3_rms)}{with_paper(f'{r.paper_dk3_mean:g}', r.paper_dk3_mean)}" for r in block.itertuples()],
            "K3 bias": [f"{r.k3_bias_in_errors:+.1f}" for r in block.itertuples()],
            "K4": [
                f"{pm(r.k4_mean, r.k4_rms)}{with_paper(pm(r.paper_k4_mean, r.paper_k4_rms), r.paper_k4_mean)}" for r in block.itertuples()
            ],
            "K4_ps": [
                f"{pm(r.k4_ps_mean, r.k4_ps_rms)}{with_paper(f'{r.paper_k4_ps_mean:.3g}', r.paper_k4_ps_mean)}" for r in block.itertuples()
            ],
            "dK4 %": [f"{pm(r.dk4_mean, r.dk4_rms)}{with_paper(f'{r.paper_dk4_mean:g}', r.paper_dk4_mean)}" for r in block.itertuples()],
            "K4 bias": [f"{r.k4_bias_in_errors:+.1f}" for r in block.itertuples()],
        }
    )
    tag = "default" if estimator == sm.params.estimator else "alternative"
    models = sm.params.models[channel]
    lines += [f"## {channel}, `{estimator}` ({tag}): subtracts the gaussian set's mean {ESTIMATORS[estimator]} cumulants", ""]
    lines += [f"Counts `{models['counts_model']}`, foregrounds `{models['foreground_model']}`.", ""]
    fallbacks = [f"- fallback: {r}" for r in (models["counts_model_reason"], models["foreground_model_reason"]) if r]
    lines += fallbacks + ([""] if fallbacks else []) + [markdown_table(view), ""]
    if not has_paper:
        lines += ["No paper value: the paper's Table 3 has no row at this frequency.", ""]
lines += [
    "## The coefficients g (K3) and h (K4) of eq. 14 against the simulated source maps",
    "",
    "Ratio of (mean filtered source K_m / mean pixel K_m) to eq. 14, over all fit scales and flux limits:",
    "",
    markdown_table(design.groupby(["channel", "m"]).ratio.agg(["min", "max"]).reset_index()),
]
with open(sm.output.md, "w") as f:
    f.write("\n".join(lines))
print("\n".join(lines))
