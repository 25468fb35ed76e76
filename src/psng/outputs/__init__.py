"""The workflow's outputs: the Parquet layout of per-patch results, the tables' pages,
``results/summary.md``."""
