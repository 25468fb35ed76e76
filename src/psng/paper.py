"""The paper's published tables, by name (``data/paper/*.csv``; ``data/paper/README.md`` gives each number's source).

Every reader names a table by its key here, never by its path; a channel's rows are matched by
frequency (:meth:`psng.sky.instrument.Channel.paper_rows`).
"""

from __future__ import annotations

import functools
from pathlib import Path

__all__ = ["PAPER_TABLES", "paper_table_path", "read_paper_table"]

#: The paper's tables by name: path relative to the repository root.
PAPER_TABLES = {
    "table1": "data/paper/table1_power.csv",
    "table2": "data/paper/table2_component_cumulants.csv",
    "table3": "data/paper/table3_cumulant_fit.csv",
    "table4": "data/paper/table4_toffolatti_cumulants.csv",
    "table5": "data/paper/table5_powerlaw_fit.csv",
}


def paper_table_path(name: str) -> str:
    """The path of one of the paper's tables, by its name.

    Parameters
    ----------
    name : str
        A key of :data:`PAPER_TABLES` (``"table1"`` ... ``"table5"``).

    Returns
    -------
    str
        The CSV's path, relative to the repository root.

    Raises
    ------
    KeyError
        If ``name`` is not a key of :data:`PAPER_TABLES`.

    Examples
    --------
    >>> paper_table_path("table3")
    'data/paper/table3_cumulant_fit.csv'
    """
    if name not in PAPER_TABLES:
        raise KeyError(f"no paper table {name!r} (known: {', '.join(PAPER_TABLES)})")
    return PAPER_TABLES[name]


@functools.lru_cache(maxsize=32)
def read_paper_table(path: str | Path):
    """A paper table as a DataFrame, read once per process.

    The file is a CSV with ``#`` comments.  The frame is cached (one per path): do not modify
    the frame it returns.

    Parameters
    ----------
    path : str or pathlib.Path
        The table's CSV (:func:`paper_table_path`, relative to the repository root, or any path).

    Returns
    -------
    pandas.DataFrame
        The table's rows, columns as in its header (units in the column names: ``channel_ghz``,
        ``flux_limit_jy``, ...).

    Examples
    --------
    From the repository root:

    >>> table = read_paper_table(paper_table_path("table1"))
    >>> len(table), list(table.columns[:4])
    (22, ['channel_ghz', 'flux_limit_jy', 's_mhw1', 's_mhw2'])
    """
    import pandas as pd

    return pd.read_csv(path, comment="#")
