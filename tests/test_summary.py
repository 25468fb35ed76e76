"""results/summary.md (psng.outputs.summary): the calibrated/predicted classification is the one the
docs show, and the run's cost is read correctly from benchmark records."""

import pandas as pd

from psng.outputs.summary import PUBLISHED_NUMBERS, published_numbers_table, run_cost

from .conftest import REPO


def test_docs_show_the_same_calibrated_and_predicted_table():
    """docs/models.md repeats the table that the summary rule writes: one definition
    (psng.outputs.summary.PUBLISHED_NUMBERS), and the docs must not drift from it."""
    assert published_numbers_table() in (REPO / "docs" / "models.md").read_text()
    statuses = {status for _, status, _ in PUBLISHED_NUMBERS}
    assert statuses == {"calibrated", "predicted"}


def test_run_cost_from_benchmark_records():
    """Two jobs: one of 10 s ending at t = 100, one of 30 s ending at t = 140: summed wall
    40 s, CPU summed, span from the first start (90) to the last end (140) = 50 s."""

    def record(s, cpu, rss, end):
        return pd.DataFrame(dict(s=[s], cpu_time=[cpu], max_rss=[rss], mtime=[end]))

    text = run_cost(
        {
            "results/benchmarks/simulate/fit/70GHz/1000mJy/high/chunk000.tsv": record(10.0, 9.5, 300.0, 100.0),
            "results/benchmarks/table1.tsv": record(30.0, 20.0, 800.0, 140.0),
        }
    )
    assert "2 jobs" in text and "40 s of job wall time" in text and "30 s of CPU" in text
    assert "largest resident memory 800 MiB" in text and "last end 50 s" in text
    assert "| simulate |" in text and "| table1 |" in text


def test_run_cost_per_patch_and_case_of_each_set():
    """With the plan, the simulate_chunk records give per set the job time over its patches:
    two fit jobs of 500 and 250 patches taking 10 s and 5 s of wall (8 s and 4 s of CPU) cost
    15 s / 750 = 20 ms of wall and 16 ms of CPU per patch and case; a record that is not in
    the plan (a stale chunk) is left out of it."""

    def record(s, cpu):
        return pd.DataFrame(dict(s=[s], cpu_time=[cpu], max_rss=[200.0], mtime=[100.0]))

    base = "results/benchmarks/simulate/fit/70GHz/1000mJy/high/"
    plan = {
        "results/patches/fit/70GHz/1000mJy/high/chunk000.parquet": {"sim_set": "fit", "patches": [0, 500]},
        "results/patches/fit/70GHz/1000mJy/high/chunk001.parquet": {"sim_set": "fit", "patches": [500, 750]},
    }
    records = {base + "chunk000.tsv": record(10.0, 8.0), base + "chunk001.tsv": record(5.0, 4.0), base + "chunk009.tsv": record(99.0, 99.0)}
    text = run_cost(records, plan)
    row = next(line for line in text.splitlines() if line.startswith("| fit |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:3] == ["2", "750"] and cells[-2:] == ["20", "16"]
    assert "per set" in text and "per set" not in run_cost(records)
    # the set's background job (rule simulate_background) is added in: 3 s of wall and 2 s of
    # CPU more, (15 + 3) s / 750 = 24 ms and (12 + 2) s / 750 = 18.7 ms per patch and case (3 significant digits)
    records["results/benchmarks/background/fit/70GHz/high/chunk000.tsv"] = record(3.0, 2.0)
    row = next(line for line in run_cost(records, plan).splitlines() if line.startswith("| fit |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:3] == ["2", "750"] and cells[-4:] == ["1", "3", "24", "18.7"]
