"""The report's inline pages (psng.outputs.report, rule report_pages): Markdown through
markdown-it-py, CSV through pandas, each page self-contained."""

import sys
from pathlib import Path
from types import SimpleNamespace

from psng.outputs.markdown import markdown_table
from psng.outputs.report import csv_pages, markdown_page, markdown_to_html, page, write_report_pages

from .test_scripts import load_script

TEXT = """# Table 9: *the* test

Per patch: see [the paper](https://arxiv.org/abs/astro-ph/0609348?x=1&y=2), estimator `gaussian_total`, a < b & c.

## Rows

| published number | status | why |
|---|---|---|
| Table 2 foreground rows | calibrated | fitted to their K4 and |K3| |
| K_ps |  | `a\\|b` |

- one item
  continued
- **two**
"""


def test_a_heading_a_table_a_link_and_code_render():
    title, body = markdown_page(TEXT)
    assert title == "Table 9: *the* test"  # the heading's text, as <title> shows it (escaped by page)
    assert "<h1>Table 9: <em>the</em> test</h1>" in body and "<h2>Rows</h2>" in body
    assert '<a href="https://arxiv.org/abs/astro-ph/0609348?x=1&amp;y=2">the paper</a>' in body
    assert "<code>gaussian_total</code>" in body and "a &lt; b &amp; c" in body  # text escaped, no raw HTML
    assert "<th>published number</th>" in body and "<td>calibrated</td>" in body
    # a bare | in a cell's text (as psng's tables write it) stays in its cell; an escaped one too
    assert "<td>fitted to their K4 and |K3|</td>" in body and "<td><code>a|b</code></td>" in body
    assert body.count("<tr>") == 3 and "<td></td>" in body  # the header and two rows; an empty cell
    assert "<li>one item\ncontinued</li>" in body and "<li><strong>two</strong></li>" in body
    assert markdown_to_html(TEXT) == body
    # a paragraph that starts with a | is no table
    assert markdown_to_html("|K_a - K_b| in units of the rms:") == "<p>|K_a - K_b| in units of the rms:</p>"


def test_a_table_of_psng_outputs_markdown_renders_cell_for_cell():
    import pandas as pd

    frame = pd.DataFrame({"flux_limit_jy": [0.4, 1.0], "k3": [1.5e-9, None], "note": ["|dK| < 5", "x"]})
    body = markdown_to_html(markdown_table(frame))
    assert body.count("<td>") == 6 and "<td>|dK| &lt; 5</td>" in body


def test_pages_are_self_contained_and_name_their_sources(tmp_path):
    csv = tmp_path / "check.csv"
    csv.write_text("channel,k4\n70GHz,1.50e-09\n")
    title, body = csv_pages("Check: K4", [csv])
    assert title == "Check: K4" and "<td>1.50e-09</td>" in body  # each cell as written
    html = page(title, body, [csv])
    assert html.startswith("<!DOCTYPE html>") and "<title>Check: K4</title><style>" in html
    assert f"From <code>{csv}</code>." in html
    assert "not run in this configuration" in page("x", csv_pages("x", [], "Not run.")[1], [])


class Named(dict):
    """A stand-in for Snakemake's named lists (input, output): items(), and names as attributes."""

    __getattr__ = dict.__getitem__


def test_write_report_pages_writes_every_output(tmp_path, monkeypatch):
    md, csv, scales = tmp_path / "t.md", tmp_path / "c.csv", tmp_path / "70GHz.json"
    md.write_text(TEXT)
    csv.write_text("a,b\n1,2\n")
    scales.write_text('{"channel": "70GHz", "fwhm_arcmin": 14.0, "mhw2": {"scale_arcmin": 4.5, "fit_scales_arcmin": [3.5, 4.5, 5.5]}}')
    names = ("table1", "table2", "table3", "table4", "table5", "summary")
    inputs = {name: str(md) for name in names} | {name: str(csv) for name in ("bands", "separation", "eq14", "counts")}
    inputs |= {"noise": [], "foregrounds": [str(csv)], "recovery": [str(csv), str(csv)], "scales": [str(scales)]}
    outputs = {name: str(tmp_path / f"{name}.html") for name in inputs}
    write_report_pages(inputs, outputs, "uniform")
    # the rule's script, given a stand-in for the snakemake object, writes the same pages
    script_out = Named({name: str(tmp_path / f"script_{name}.html") for name in inputs})
    sm = SimpleNamespace(input=Named(inputs), output=script_out, params=SimpleNamespace(noise_model="uniform"), log=[str(tmp_path / "log")])
    for stream in ("stdout", "stderr"):  # the script sends them to its log: put back after the test
        monkeypatch.setattr(sys, stream, getattr(sys, stream))
    load_script("report_pages").main(sm)
    assert all(Path(script_out[name]).read_text() == Path(outputs[name]).read_text() for name in inputs)
    assert "<title>Table 9: *the* test</title>" in Path(outputs["table1"]).read_text()
    assert "Not run: noise.model is uniform" in Path(outputs["noise"]).read_text()
    scales_page = Path(outputs["scales"]).read_text()
    assert "<h2>70GHz</h2>" in scales_page and "3.5, 4.5, 5.5" in scales_page
