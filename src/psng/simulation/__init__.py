"""One job of the flat Monte Carlo: patches -> filtered maps -> statistics, one Parquet file."""
