"""Two result trees, equal as data: every Parquet file, every CSV and every JSON file that both
hold under results/ (Parquet and CSV rows compared exactly, after sorting by every column;
JSON as parsed values).

    python .ci/compare_results.py A B [--only-common]

A and B are workflow directories (each with a results/ folder). Without --only-common the two
trees must hold the same files; with it, files that only one tree holds are listed and the
rest compared (a restructuring that adds outputs). Exit status 1 on any difference.
"""

import argparse
import json
import sys
from pathlib import Path

import pandas as pd
from pandas.testing import assert_frame_equal

PATTERNS = {"*.parquet": pd.read_parquet, "*.csv": pd.read_csv, "*.json": None}
SKIPPED = ("logs", "benchmarks")  # run records (times, host), not results


def files(root: Path, pattern: str) -> set:
    return {p.relative_to(root) for p in (root / "results").rglob(pattern) if p.relative_to(root / "results").parts[0] not in SKIPPED}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--only-common", action="store_true", help="compare the files both trees hold; list the others")
    args = parser.parse_args(argv)
    checked = identical = 0
    failures = []
    for pattern, read in PATTERNS.items():
        fa, fb = files(args.a, pattern), files(args.b, pattern)
        if not fa and not fb:
            failures.append(f"{pattern}: no files in either tree")
            continue
        for side, only in ((args.a, fa - fb), (args.b, fb - fa)):
            if only:
                listing = ", ".join(sorted(map(str, only))[:10]) + (f" (+{len(only) - 10})" if len(only) > 10 else "")
                message = f"{pattern}: only in {side}: {listing}"
                (print if args.only_common else failures.append)(message)
        for rel in sorted(fa & fb):
            pa_, pb_ = args.a / rel, args.b / rel
            if read is None:
                if json.loads(pa_.read_text()) != json.loads(pb_.read_text()):
                    failures.append(f"{rel}: the JSON values differ")
            else:
                da, db = read(pa_), read(pb_)
                if list(da.columns) != list(db.columns):
                    failures.append(f"{rel}: columns differ: {list(da.columns)} vs {list(db.columns)}")
                    continue
                cols = list(da.columns)
                da = da.sort_values(cols, kind="mergesort").reset_index(drop=True)
                db = db.sort_values(cols, kind="mergesort").reset_index(drop=True)
                try:
                    assert_frame_equal(da, db, check_exact=True)
                except AssertionError as err:
                    failures.append(f"{rel}: differs:\n{err}")
                    continue
            checked += 1
            identical += pa_.read_bytes() == pb_.read_bytes()
    for line in failures:
        print(line, file=sys.stderr)
    print(f"{checked} files equal as data ({identical} of them byte-identical); {len(failures)} differences")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
