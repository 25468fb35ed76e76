"""results/summary.md (psng.outputs.summary): the calibrated/predicted classification is the one the
docs show, the run's numbers in it come from the run, and the run's cost is read correctly from
benchmark records."""

import os

import pandas as pd

from psng.config.plan import half_sky_patches
from psng.labels import MHW_FILTERS, TEST_STATISTICS
from psng.outputs.summary import PUBLISHED_NUMBERS, published_numbers_table, read_benchmarks, run_cost, table1_section
from psng.sky.instrument import Channel

from .conftest import REPO


def test_docs_show_the_same_calibrated_and_predicted_table(paper_config):
    """docs/models.md repeats the table that the summary rule writes for the paper's
    configuration: one definition (psng.outputs.summary.PUBLISHED_NUMBERS), and the docs must
    not drift from it."""
    table = published_numbers_table(
        paper_config["sets"]["fit"]["half_skies"], half_sky_patches(paper_config), paper_config["patch"]["pixel_arcmin"]
    )
    assert table in (REPO / "docs" / "models.md").read_text()
    assert "ten half skies of 126 patches" in table and "hits per 3' pixel" in table
    statuses = {status for _, status, _ in PUBLISHED_NUMBERS}
    assert statuses == {"calibrated", "predicted"}


def test_the_summary_names_the_runs_numbers():
    """Another configuration's half skies, patches and pixels appear as they are; Table 1's
    section names the half sky's patches and the intervals' confidence it is given."""
    table = published_numbers_table(2, 6, 1.5)
    assert "two half skies of 6 patches" in table and "hits per 1.5' pixel" in table and "126" not in table
    paper = pd.read_csv(REPO / "data" / "paper" / "table1_power.csv", comment="#")
    power = pd.DataFrame(
        [
            dict(channel="70GHz", case="1000mJy", flux_limit_jy=1.0, filter=f, statistic=s, dwt_level=float("nan"))
            | dict(power=0.5, power_lo=0.45, power_hi=0.55, half_sky_detects=True, half_sky_detection_prob=0.99)
            for f in MHW_FILTERS
            for s in TEST_STATISTICS
        ]
    )
    text = table1_section(power, paper, [Channel("70GHz", 70.0, 14.0)], half_sky_patches=6, confidence=0.9)
    assert "a half sky (6 patches) detects" in text and "our 90 % half-width" in text


def test_benchmark_records_are_read_with_their_end_time(tmp_path):
    """Every benchmark TSV under the folder, with its file time; the summary's own record (from an
    earlier run) left out."""
    (tmp_path / "simulate").mkdir()
    for path in (tmp_path / "simulate" / "a.tsv", tmp_path / "table1.tsv", tmp_path / "summary.tsv"):
        path.write_text("s\tcpu_time\tmax_rss\n1.5\t1.0\t100\n")
    records = read_benchmarks(tmp_path)
    assert sorted(os.path.basename(p) for p in records) == ["a.tsv", "table1.tsv"]
    frame = records[str(tmp_path / "table1.tsv")]
    assert frame.s.iloc[0] == 1.5 and frame.mtime.iloc[0] == os.path.getmtime(tmp_path / "table1.tsv")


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


def test_the_monte_carlo_section_is_the_plan_of_the_config(tmp_path):
    """The summary's Monte Carlo table counts what psng.config.plan plans for config/test.yaml:
    the sets' patches per case and zone as in its ``sets`` block and one row per planned job; the
    background files are every (power, fit) x channel x zone x chunk pair of files, and their size
    per patch is measured from the files given (two files of 3 KiB and 1 KiB for 4 patches: 1 KiB)."""
    from psng.config.plan import BACKGROUND_FILES, background_plan, patch_plan, zone_chunks
    from psng.config.schema import load, merge, validate
    from psng.outputs.summary import monte_carlo_section

    config = validate(merge(load(REPO / "config" / "config.yaml"), load(REPO / "config" / "test.yaml")))
    plan = patch_plan(config)
    text = monte_carlo_section(plan)
    gaussian = config["sets"]["gaussian"]
    assert f"| gaussian | gaussian | {len(config['channels'])} | {gaussian['high']} high + {gaussian['low']} low | " in text
    assert sum(int(line.rsplit("|", 2)[1]) for line in text.splitlines() if line.startswith("| ") and "sim_set" not in line) == len(plan)
    assert "Background files: none" in text
    files = background_plan(config)
    n_chunks = sum(len(zone_chunks(config, s, z)) for s in ("power", "fit") for z in ("high", "low"))
    assert len(files) == len(BACKGROUND_FILES) * len(config["channels"]) * n_chunks == len(set(files))
    one = tmp_path / "results" / "background" / "fit" / "70GHz" / "high"
    one.mkdir(parents=True)
    (one / "chunk000.spectra.npy").write_bytes(b"x" * 3072)
    (one / "chunk000.rows.npz").write_bytes(b"x" * 1024)
    tiny = {"a": {"sim_set": "fit", "channel": "70GHz", "case": "500mJy", "zone": "high", "patches": [0, 4]}}
    text = monte_carlo_section(tiny, [one / "chunk000.spectra.npy", one / "chunk000.rows.npz", one / "absent.npy"])
    assert "2 files, 0 MiB, 1 KiB per patch (4 patches of fit)" in text
