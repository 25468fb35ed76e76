"""The report's inline pages (rule report_pages): the paper-layout Markdown tables, the CSV checks
and the optimal scales as small self-contained HTML files, which `snakemake --report` shows inline.

Only the Markdown that psng.outputs.markdown and the table scripts write is understood: headings, paragraphs,
``- `` lists, pipe tables, ``code``, **bold** and *italics*.
"""

import html
import json
import re
from pathlib import Path

import pandas as pd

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


def inline(text: str) -> str:
    """Escape ``text`` for HTML and render ``code``, **bold** and *italics*."""
    out = []
    for i, part in enumerate(re.split(r"`([^`]*)`", text)):
        if i % 2:
            out.append(f"<code>{html.escape(part)}</code>")
            continue
        part = html.escape(part, quote=False)
        part = re.sub(r"\*\*(?=\S)(.+?)(?<=\S)\*\*", r"<strong>\1</strong>", part)
        part = re.sub(r"(?<![\w*])\*(?=[^\s*])(.+?)(?<=[^\s*])\*(?![\w*])", r"<em>\1</em>", part)
        out.append(part)
    return "".join(out)


def table_cells(line: str, n: int | None = None) -> list[str]:
    """The cells of a pipe-table row as psng.outputs.markdown writes it (``| a | b |``). A cell may hold
    a bare ``|`` (``|K3|``): cells are split on `` | `` only, and surplus ones are joined back."""
    body = line.strip()
    body = body[1:] if body.startswith("|") else body
    body = body[:-1] if body.endswith("|") else body
    cells = [c.strip() for c in f" {body} ".split(" | ")]
    if n is not None and len(cells) > n:
        cells = cells[: n - 1] + [" | ".join(cells[n - 1 :])]
    return cells


def is_rule_row(line: str) -> bool:
    return bool(re.fullmatch(r"\s*\|?(\s*:?-{3,}:?\s*\|)*\s*:?-{3,}:?\s*\|?\s*", line))


def markdown_to_html(text: str) -> str:
    """The subset of Markdown in results/tables/*.md and results/summary.md, as HTML."""
    lines = text.splitlines()
    out: list[str] = []
    para: list[str] = []
    items: list[str] = []

    def flush():
        if para:
            out.append(f"<p>{inline(' '.join(para))}</p>")
            para.clear()
        if items:
            out.append("<ul>" + "".join(f"<li>{inline(i)}</li>" for i in items) + "</ul>")
            items.clear()

    i = 0
    while i < len(lines):
        line = lines[i]
        heading = re.match(r"^(#{1,6})\s+(.*)$", line)
        if not line.strip():
            flush()
        elif heading:
            flush()
            level = len(heading.group(1))
            out.append(f"<h{level}>{inline(heading.group(2).strip())}</h{level}>")
        elif line.lstrip().startswith("|") and i + 1 < len(lines) and is_rule_row(lines[i + 1]):
            flush()
            head = table_cells(line)
            rows = []
            i += 2
            while i < len(lines) and lines[i].lstrip().startswith("|"):
                rows.append(table_cells(lines[i], len(head)))
                i += 1
            out.append(
                "<table><thead><tr>"
                + "".join(f"<th>{inline(c)}</th>" for c in head)
                + "</tr></thead><tbody>"
                + "".join("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in row) + "</tr>" for row in rows)
                + "</tbody></table>"
            )
            continue
        elif re.match(r"^\s*[-*]\s+", line):
            if para:
                flush()
            items.append(re.sub(r"^\s*[-*]\s+", "", line))
        elif items and line.startswith("  "):
            items[-1] += " " + line.strip()
        else:
            if items:
                flush()
            para.append(line.strip())
        i += 1
    flush()
    return "\n".join(out)


def frame_to_html(frame: pd.DataFrame) -> str:
    return re.sub(r">\s+<", "><", frame.to_html(index=False, na_rep="", border=0, escape=True))


def csv_to_html(path: str | Path) -> str:
    """A CSV product as an HTML table, each cell as written (no re-rounding)."""
    return frame_to_html(pd.read_csv(path, dtype=str, keep_default_na=False))


def value_text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return ", ".join(value_text(v) for v in value)
    return str(value)


def scales_to_html(paths) -> str:
    """The optimal scales of each channel (results/scales/{channel}.json): the channel's beam and
    noise, then one row per wavelet."""
    parts = []
    for path in paths:
        with open(path) as f:
            entry = json.load(f)
        scalars, filters = [], {}
        for key, value in entry.items():
            if isinstance(value, dict) and key.startswith("mhw"):
                filters[key] = value
            elif isinstance(value, dict):
                scalars += [(f"{key}.{k}", value_text(v)) for k, v in value.items()]
            else:
                scalars.append((key, value_text(value)))
        rows = [{"wavelet": name, **{k: value_text(v) for k, v in spec.items()}} for name, spec in filters.items()]
        parts += [
            f"<h2>{html.escape(str(entry.get('channel', Path(path).stem)))}</h2>",
            f'<p class="source">From <code>{html.escape(str(path))}</code></p>',
            frame_to_html(pd.DataFrame(scalars, columns=["quantity", "value"])),
            frame_to_html(pd.DataFrame(rows)) if rows else "",
        ]
    return "\n".join(parts)


def page(title: str, body: str, sources) -> str:
    listed = ", ".join(f"<code>{html.escape(str(s))}</code>" for s in sources) or "nothing (not run in this configuration)"
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>\n"
        f'<p class="source">From {listed}.</p>\n{body}\n</body></html>\n'
    )


def markdown_page(path) -> tuple[str, str]:
    """(title, body) of a Markdown product: its first heading is the title."""
    text = Path(path).read_text()
    first = re.search(r"^#\s+(.*)$", text, flags=re.M)
    return (first.group(1).strip() if first else Path(path).stem), markdown_to_html(text)


def csv_pages(title: str, paths, absent: str = "") -> tuple[str, str]:
    """(title, body) of one or more CSV products, one section per file when several."""
    paths = list(paths)
    if not paths:
        return title, f"<h1>{html.escape(title)}</h1>\n<p>{html.escape(absent)}</p>"
    body = [f"<h1>{html.escape(title)}</h1>"]
    for path in paths:
        if len(paths) > 1:
            body.append(f"<h2>{html.escape(Path(path).stem)}</h2>")
        body.append(csv_to_html(path))
    return title, "\n".join(body)


def main(sm) -> None:
    from psng.outputs.io import log_to

    log_to(sm.log[0])
    inp, out, p = sm.input, sm.output, sm.params
    scales_title = "Optimal scales of MHW1-3 (eqs 6-7)"
    pages = {  # output name: ((title, body), the files it shows)
        "table1": (markdown_page(inp.table1), [inp.table1]),
        "bands": (csv_pages("Table 1: every Daubechies level and detail band", [inp.bands]), [inp.bands]),
        "table2": (markdown_page(inp.table2), [inp.table2]),
        "table3": (markdown_page(inp.table3), [inp.table3]),
        "table4": (markdown_page(inp.table4), [inp.table4]),
        "separation": (
            csv_pages("Table 4: how far apart one half sky puts each pair of counts models", [inp.separation]),
            [inp.separation],
        ),
        "table5": (markdown_page(inp.table5), [inp.table5]),
        "eq14": (csv_pages("Check: source-only cumulants against eqs 13, 14, 27 and 29", [inp.eq14]), [inp.eq14]),
        "counts": (csv_pages("Check: every counts model against eqs 27 and 29 and Tables 3, 4", [inp.counts]), [inp.counts]),
        "noise": (
            csv_pages("Check: noise K4 of the rms-map pools", inp.noise, f"Not run: noise.model is {p.noise_model} (no rms-map pools)."),
            list(inp.noise),
        ),
        "foregrounds": (
            csv_pages("Check: Galactic-foreground K3, K4 against Table 2", inp.foregrounds, "Not run: foregrounds.enabled is false."),
            list(inp.foregrounds),
        ),
        "recovery": (csv_pages("Known answer: a power-law sky through the cumulant fit and eqs 32-34", inp.recovery), list(inp.recovery)),
        "scales": ((scales_title, f"<h1>{scales_title}</h1>\n" + scales_to_html(inp.scales)), list(inp.scales)),
        "summary": (markdown_page(inp.summary), [inp.summary]),
    }
    assert set(pages) == set(out.keys()), sorted(set(pages) ^ set(out.keys()))
    for name, ((title, body), sources) in pages.items():
        path = getattr(out, name)
        Path(path).write_text(page(title, body, sources))
        print(f"{path}: {title} ({len(body)} characters)")


if __name__ == "__main__":
    main(snakemake)  # noqa: F821
