"""What Tables 1-5, their figures and ``results/summary.md`` share: the tables' files (CSV, Parquet,
the Markdown page), the channels of an ``instrument`` slice, the models' fallbacks (``docs/models.md``,
"Models the paper did not calibrate"), the zones' mix and the paper's values beside ours."""

from __future__ import annotations

import pandas as pd

from psng.sky.instrument import Channel

__all__ = [
    "CSV_FLOAT_FORMAT",
    "save_table",
    "write_page",
    "channels_of",
    "read_by_channel",
    "read_all",
    "fallback_reasons",
    "print_fallbacks",
    "zone_mix",
    "paper_values",
]


#: The float format of the tables' CSV files (6 significant figures).
CSV_FLOAT_FORMAT = "%.6g"


def save_table(frame: pd.DataFrame, csv, parquet=None, float_format: str = CSV_FLOAT_FORMAT) -> None:
    """Write a table as CSV (floats to ``float_format``) and, with ``parquet``, as Parquet.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table (its index is not written).
    csv : str or path
        The CSV file.
    parquet : str or path, optional
        The Parquet file (full precision).
    float_format : str
        The CSV's float format (:data:`CSV_FLOAT_FORMAT`).
    """
    frame.to_csv(csv, index=False, float_format=float_format)
    if parquet is not None:
        frame.to_parquet(parquet, index=False)


def write_page(path, text: str) -> None:
    """Write a Markdown page and print it (to the job's log).

    Parameters
    ----------
    path : str or path
        The ``.md`` file.
    text : str
        Its text.
    """
    with open(path, "w") as f:
        f.write(text)
    print(text)


def channels_of(instrument: dict) -> list[Channel]:
    """The channels of an ``instrument`` slice, in its order.

    Parameters
    ----------
    instrument : dict
        Channel name -> its block of ``instrument`` (or the slice a rule passes: ``frequency_ghz``,
        ``fwhm_arcmin``).

    Returns
    -------
    list of Channel
    """
    return [Channel.from_config(name, block) for name, block in instrument.items()]


def read_by_channel(channels, files, reader=pd.read_parquet) -> dict:
    """One file per channel, read: the rule's inputs in the order of its channels.

    Parameters
    ----------
    channels : list of str
        The channels, in the order of ``files``.
    files : list of str or path
        One file per channel.
    reader : callable
        Reads one file into a DataFrame (default :func:`pandas.read_parquet`).

    Returns
    -------
    dict
        Channel name -> DataFrame.
    """
    return {name: reader(path) for name, path in zip(channels, files, strict=True)}


def read_all(files, reader=pd.read_parquet) -> pd.DataFrame:
    """Files of one layout, read and concatenated in their order (a new index).

    Parameters
    ----------
    files : list of str or path
        The files.
    reader : callable
        Reads one file into a DataFrame (default :func:`pandas.read_parquet`).

    Returns
    -------
    pandas.DataFrame
    """
    return pd.concat([reader(path) for path in files], ignore_index=True)


def fallback_reasons(models: dict) -> list[str]:
    """Every fallback of the channels' models, with its reason.

    Parameters
    ----------
    models : dict
        Channel -> :func:`psng.config.models.channel_models` (``counts_model_reason``,
        ``foreground_model_reason``: '' where the channel has no fallback).

    Returns
    -------
    list of str
        The reasons, per channel the counts model's first.
    """
    return [r for m in models.values() for r in (m["counts_model_reason"], m["foreground_model_reason"]) if r]


def print_fallbacks(models: dict) -> None:
    """Print ``fallback: <reason>`` for each of :func:`fallback_reasons` (to the job's log)."""
    for reason in fallback_reasons(models):
        print(f"fallback: {reason}")


def zone_mix(patches_per_zone: dict) -> str:
    """The ratio of the noise zones' patches, e.g. ``"2:1"`` for 667 high and 333 low.

    Parameters
    ----------
    patches_per_zone : dict
        Zone -> patches of a set (:func:`psng.config.plan.patch_counts`).

    Returns
    -------
    str
        The counts over the smallest, to one decimal (``"2:1"``, ``"2.5:1"``).

    Examples
    --------
    >>> from psng.outputs.common import zone_mix
    >>> zone_mix({"high": 667, "low": 333}), zone_mix({"high": 5, "low": 2})
    ('2:1', '2.5:1')
    """
    counts = list(patches_per_zone.values())
    smallest = min(counts)
    if smallest <= 0:
        return ":".join(str(n) for n in counts)
    return ":".join(f"{round(n / smallest, 1):g}" for n in counts)


def paper_values(frame: pd.DataFrame, refs: pd.DataFrame, key: str, column: str) -> pd.Series:
    """The paper's ``column`` beside each row of ``frame``, matched on ``key`` (NaN where the
    paper has no row).

    Parameters
    ----------
    frame : pandas.DataFrame
        Our rows of one channel.
    refs : pandas.DataFrame
        The paper's rows of that channel (:meth:`psng.sky.instrument.Channel.paper_rows`) indexed by ``key``.
    key : str
        The column that matches a row to the paper's (``component``, ``flux_limit_jy``).
    column : str
        The paper's column.

    Returns
    -------
    pandas.Series
        Aligned with ``frame``.
    """
    return frame[key].map(refs[column])
