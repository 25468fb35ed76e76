"""Plain Markdown tables (no extra dependency)."""

from __future__ import annotations

import math

import pandas as pd

__all__ = ["markdown_table", "fmt", "plus_minus", "plus_minus_e", "number_words"]

_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven", "twelve")


def fmt(value, digits: int = 3) -> str:
    """A cell: '' for missing values, ints as ints, floats to ``digits`` significant figures.

    Examples
    --------
    >>> [fmt(0.123456), fmt(3), fmt(float("nan")), fmt(True)]
    ['0.123', '3', '', 'yes']
    """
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
    """ "mean +- rms" to 3 and 2 significant figures; '' for a missing mean.

    Examples
    --------
    >>> plus_minus(1.2345, 0.0567)
    '1.23 +- 0.057'
    """
    if mean is None or (isinstance(mean, float) and math.isnan(mean)):
        return ""
    return f"{mean:.3g} +- {rms:.2g}"


def plus_minus_e(mean, rms) -> str:
    """ "mean +- rms" in exponent notation, the mean to 2 decimals and the rms to 1 (Table 2's cells).

    Parameters
    ----------
    mean, rms : float
        A value and its scatter (any units).

    Returns
    -------
    str
        e.g. ``"1.22e-15 +- 1.5e-15"`` (``nan`` where a value is missing).
    """
    return f"{mean:.2e} +- {rms:.1e}"


def number_words(n: int) -> str:
    """A count in words up to twelve, in digits above ("ten half skies", "126 patches").

    Parameters
    ----------
    n : int
        The count.

    Returns
    -------
    str
        ``"ten"`` for 10, ``"126"`` for 126.

    Examples
    --------
    >>> number_words(10), number_words(126)
    ('ten', '126')
    """
    n = int(n)
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)


def markdown_table(frame: pd.DataFrame, digits: int = 3) -> str:
    """``frame`` as a GitHub-flavoured Markdown table, each cell by :func:`fmt`.

    Examples
    --------
    >>> print(markdown_table(pd.DataFrame({"channel": ["70GHz"], "power": [0.1234]})))
    | channel | power |
    |---|---|
    | 70GHz | 0.123 |
    <BLANKLINE>
    """
    head = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = [
        "| " + " | ".join(fmt(v.item() if hasattr(v, "item") else v, digits) for v in row) + " |" for row in frame.itertuples(index=False)
    ]
    return "\n".join([head, rule, *body]) + "\n"
