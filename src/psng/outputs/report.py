"""The report's inline pages (rule report_pages): Markdown tables, CSV checks and optimal scales as HTML.

``snakemake --report`` shows HTML inline (Markdown and CSV only as downloads).  Markdown is
rendered by markdown-it-py (CommonMark with GFM tables, raw HTML escaped), CSV by pandas.
"""

from __future__ import annotations

import html
import json
import re
from collections.abc import Mapping
from pathlib import Path

__all__ = [
    "STYLE",
    "markdown_to_html",
    "markdown_page",
    "csv_to_html",
    "csv_pages",
    "scales_to_html",
    "page",
    "report_pages",
    "write_report_pages",
]

STYLE = """
body { font-family: system-ui, sans-serif; font-size: 14px; margin: 1.5em; color: #111; }
h1 { font-size: 1.4em; } h2 { font-size: 1.2em; margin-top: 1.5em; } h3 { font-size: 1.05em; }
table { border-collapse: collapse; margin: 0.8em 0; }
th, td { border: 1px solid #bbb; padding: 2px 6px; text-align: left; vertical-align: top; }
th { background: #eee; position: sticky; top: 0; }
tr:nth-child(even) td { background: #f7f7f7; }
code { background: #f0f0f0; padding: 0 2px; }
p.source { color: #555; font-size: 0.9em; }
"""

#: A table row as psng.outputs.markdown.markdown_table writes it: ``| a | b |``.
_ROW = re.compile(r"^\| .* \|$")
#: A ``|`` of a cell's text in such a row (``|K3|``): not between spaces, not escaped already.
_BARE_PIPE = re.compile(r"(?<!\\)(?:(?<=[^ ])\||\|(?=[^ ]))")


def _escape_cell_pipes(text: str) -> str:
    """``text`` with the ``|`` inside the cells of its table rows escaped (``\\|``), as GFM
    tables need: psng's tables separate cells by `` | `` and leave a ``|`` in a cell's text
    bare (``|K3|`` in results/summary.md)."""
    return "\n".join(_BARE_PIPE.sub(r"\\|", line) if _ROW.match(line) else line for line in text.split("\n"))


def _parser():
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark", {"html": False}).enable("table")


def markdown_page(text: str, default_title: str = "") -> tuple[str, str]:
    """(title, HTML body) of a Markdown text: the title is the text of its first level-1
    heading (``default_title`` without one).

    Examples
    --------
    >>> markdown_page("# Table 1\\n\\nThe powers.\\n")
    ('Table 1', '<h1>Table 1</h1>\\n<p>The powers.</p>')
    """
    parser = _parser()
    tokens = parser.parse(_escape_cell_pipes(text))
    title = default_title
    for i, token in enumerate(tokens):
        if token.type == "heading_open" and token.tag == "h1":
            title = tokens[i + 1].content.strip()
            break
    return title, parser.renderer.render(tokens, parser.options, {}).rstrip("\n")


def markdown_to_html(text: str) -> str:
    """A Markdown text (headings, paragraphs, lists, pipe tables, code, emphasis, links) as HTML.

    Examples
    --------
    Raw HTML in a cell is escaped:

    >>> print(markdown_to_html("| a | b |\\n|---|---|\\n| 1 | <x> |\\n").replace("\\n", ""))
    <table><thead><tr><th>a</th><th>b</th></tr></thead><tbody><tr><td>1</td><td>&lt;x&gt;</td></tr></tbody></table>
    """
    return markdown_page(text)[1]


def _frame_to_html(frame) -> str:
    return re.sub(r">\s+<", "><", frame.to_html(index=False, na_rep="", border=0, escape=True))


def csv_to_html(path: str | Path) -> str:
    """A CSV product as an HTML table, each cell as written (no re-rounding)."""
    import pandas as pd

    return _frame_to_html(pd.read_csv(path, dtype=str, keep_default_na=False))


def _value_text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return ", ".join(_value_text(v) for v in value)
    return str(value)


def scales_to_html(paths) -> str:
    """The optimal scales of each channel (results/scales/{channel}.json): the channel's beam and
    noise, then one row per wavelet."""
    import pandas as pd

    parts = []
    for path in paths:
        with open(path) as f:
            entry = json.load(f)
        scalars, filters = [], {}
        for key, value in entry.items():
            if isinstance(value, dict) and key.startswith("mhw"):
                filters[key] = value
            elif isinstance(value, dict):
                scalars += [(f"{key}.{k}", _value_text(v)) for k, v in value.items()]
            else:
                scalars.append((key, _value_text(value)))
        rows = [{"wavelet": name, **{k: _value_text(v) for k, v in spec.items()}} for name, spec in filters.items()]
        parts += [
            f"<h2>{html.escape(str(entry.get('channel', Path(path).stem)))}</h2>",
            f'<p class="source">From <code>{html.escape(str(path))}</code></p>',
            _frame_to_html(pd.DataFrame(scalars, columns=["quantity", "value"])),
            _frame_to_html(pd.DataFrame(rows)) if rows else "",
        ]
    return "\n".join(parts)


def page(title: str, body: str, sources) -> str:
    """A self-contained HTML page: ``title``, a line naming the files it shows (``sources``), ``body``."""
    listed = ", ".join(f"<code>{html.escape(str(s))}</code>" for s in sources) or "nothing (not run in this configuration)"
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>\n"
        f'<p class="source">From {listed}.</p>\n{body}\n</body></html>\n'
    )


def _markdown_file(path) -> tuple[str, str]:
    return markdown_page(Path(path).read_text(), Path(path).stem)


def csv_pages(title: str, paths, absent: str = "") -> tuple[str, str]:
    """(title, body) of one or more CSV products, one section per file when several; ``absent``:
    the body's text where there is none."""
    paths = list(paths)
    if not paths:
        return title, f"<h1>{html.escape(title)}</h1>\n<p>{html.escape(absent)}</p>"
    body = [f"<h1>{html.escape(title)}</h1>"]
    for path in paths:
        if len(paths) > 1:
            body.append(f"<h2>{html.escape(Path(path).stem)}</h2>")
        body.append(csv_to_html(path))
    return title, "\n".join(body)


#: The title of the optimal scales' page.
SCALES_TITLE = "Optimal scales of MHW1-3 (eqs 6-7)"


def report_pages(inputs: Mapping, noise_model: str) -> dict:
    """The report's pages from rule report_pages' inputs (``inputs``: name -> file or list of
    files: the tables' Markdown ``table1`` ... ``table5``, the CSVs ``bands``, ``separation``,
    ``eq14``, ``counts``, ``noise``, ``foregrounds`` and ``recovery``, the optimal ``scales``,
    the ``summary``); ``noise_model``, the config's, for the noise page when it did not run.
    Returns output name -> ((title, HTML body), the files shown)."""
    inp = inputs
    return {
        "table1": (_markdown_file(inp["table1"]), [inp["table1"]]),
        "bands": (csv_pages("Table 1: every Daubechies level and detail band", [inp["bands"]]), [inp["bands"]]),
        "table2": (_markdown_file(inp["table2"]), [inp["table2"]]),
        "table3": (_markdown_file(inp["table3"]), [inp["table3"]]),
        "table4": (_markdown_file(inp["table4"]), [inp["table4"]]),
        "separation": (
            csv_pages("Table 4: how far apart one half sky puts each pair of counts models", [inp["separation"]]),
            [inp["separation"]],
        ),
        "table5": (_markdown_file(inp["table5"]), [inp["table5"]]),
        "eq14": (csv_pages("Check: source-only cumulants against eqs 13, 14, 27 and 29", [inp["eq14"]]), [inp["eq14"]]),
        "counts": (csv_pages("Check: every counts model against eqs 27 and 29 and Tables 3, 4", [inp["counts"]]), [inp["counts"]]),
        "noise": (
            csv_pages("Check: noise K4 of the rms-map pools", inp["noise"], f"Not run: noise.model is {noise_model} (no rms-map pools)."),
            list(inp["noise"]),
        ),
        "foregrounds": (
            csv_pages("Check: Galactic-foreground K3, K4 against Table 2", inp["foregrounds"], "Not run: foregrounds.enabled is false."),
            list(inp["foregrounds"]),
        ),
        "recovery": (
            csv_pages("Known answer: a power-law sky through the cumulant fit and eqs 32-34", inp["recovery"]),
            list(inp["recovery"]),
        ),
        "scales": ((SCALES_TITLE, f"<h1>{SCALES_TITLE}</h1>\n" + scales_to_html(inp["scales"])), list(inp["scales"])),
        "summary": (_markdown_file(inp["summary"]), [inp["summary"]]),
    }


def write_report_pages(inputs: Mapping, outputs: Mapping, noise_model: str) -> None:
    """Write each page of :func:`report_pages` to its path in ``outputs`` (name -> path; the same
    names), printing a line per page."""
    pages = report_pages(inputs, noise_model)
    if set(pages) != set(outputs):
        raise ValueError(f"report pages and outputs differ: {sorted(set(pages) ^ set(outputs))}")
    for name, ((title, body), sources) in pages.items():
        path = outputs[name]
        Path(path).write_text(page(title, body, sources))
        print(f"{path}: {title} ({len(body)} characters)")
