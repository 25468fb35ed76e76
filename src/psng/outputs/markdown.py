"""Plain Markdown tables (no extra dependency)."""

from __future__ import annotations

import math

import pandas as pd

__all__ = ["markdown_table", "fmt", "plus_minus"]


def fmt(value, digits: int = 3) -> str:
    """A cell: '' for missing values, ints as ints, floats to ``digits`` significant figures."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def plus_minus(mean, rms) -> str:
    """ "mean +- rms" to 3 and 2 significant figures; '' for a missing mean."""
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return ""
    return f"{mean:.3g} +- {rms:.2g}"


def markdown_table(frame: pd.DataFrame, digits: int = 3) -> str:
    """``frame`` as a GitHub-flavoured Markdown table."""
    head = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = [
        "| " + " | ".join(fmt(v.item() if hasattr(v, "item") else v, digits) for v in row) + " |" for row in frame.itertuples(index=False)
    ]
    return "\n".join([head, rule, *body]) + "\n"
