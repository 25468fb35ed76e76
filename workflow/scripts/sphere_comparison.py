"""The flat-vs-sphere section of results/summary.md (rule sphere_comparison; psng.outputs.sphere)."""

import json
from pathlib import Path

import pandas as pd

from psng.io import log_to
from psng.outputs.sphere import comparison_section, source_response
from psng.outputs.tables import write_page
from psng.sphere.jobs import read_window


def main(snakemake):
    log_to(snakemake.log[0])
    inp, p = snakemake.input, snakemake.params
    flat_scales = {s["channel"]: s for s in (json.loads(Path(f).read_text()) for f in inp.scales)}
    sphere_scales = {s["channel"]: s for s in (json.loads(Path(f).read_text()) for f in inp.sphere_scales)}
    lmax = 3 * int(p.sphere["nside"]) - 1
    fwhm = {channel: beam["fwhm_arcmin"] for channel, beam in p.instrument.items()}
    response = source_response(flat_scales, sphere_scales, fwhm, read_window(inp.window[0], lmax), p.pixel_arcmin)
    print(response.to_string())
    text = comparison_section(
        pd.read_csv(inp.sphere_table1),
        pd.read_csv(inp.sphere_table3),
        pd.read_csv(inp.table1),
        pd.read_csv(inp.table3),
        pd.read_csv(inp.table5),
        p.sphere,
        p.estimator,
        response,
    )
    write_page(snakemake.output[0], text)


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
