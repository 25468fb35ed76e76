"""Galactic-foreground K3 and K4 after the beam against the paper's Table 2 foreground rows
(for model paper_table2 the pool expectation is fitted to them: K4 and |K3|, not the sign).

Two estimates per channel (psng.sky.foreground_calibration.pool_check): the expectation over
patches from the pool itself (each region map convolved with the beam, weighted by its
probability), and the fit set's foreground rows (mean over the patches of each half sky; mean
and rms over the half skies, as in Table 2).
"""

import pandas as pd

from psng.config.plan import patch_plan
from psng.flatsky import FlatPatch
from psng.outputs.io import log_to, read_patches
from psng.sky.foreground_calibration import pool_check
from psng.sky.foregrounds import ForegroundPool
from psng.sky.instrument import Channel

log_to(snakemake.log[0])  # noqa: F821
sm = snakemake  # noqa: F821
p = sm.params
patch = FlatPatch.from_config(p.patch)
paper = pd.read_csv(sm.input.paper, comment="#")
beam_rows = [("component", "==", "foregrounds"), ("filter", "==", "beam")]
rows = read_patches(sm.input.patches, expected=patch_plan(sm.config), filters=beam_rows)
tables = []
for name, pool_file in zip(p.channels, sm.input.pools, strict=True):
    channel = Channel.from_config(name, p.instrument[name])
    beam = channel.beam_transfer(patch)
    table = pool_check(ForegroundPool.load(pool_file), beam, rows[rows.channel == name], paper, channel.frequency_ghz)
    table.insert(0, "channel", name)
    table.insert(0, "model", p.models[name])  # paper_table2, or literature where the channel has no Table 2 row
    tables.append(table)
result = pd.concat(tables, ignore_index=True)
print(result.to_string())
result.to_csv(sm.output[0], index=False, float_format="%.6g")
