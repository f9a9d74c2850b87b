"""The report's summary table, over the committed full protocol (README.md quotes it)."""

from __future__ import annotations

from pathlib import Path

from tcl_sb3.benchmark.report import Results, condition_success, summary_table
from tcl_sb3.benchmark.store import load_results

BENCH_FULL = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "bench_full"


def test_summary_table_of_the_committed_full_protocol() -> None:
    results = Results(load_results(BENCH_FULL))
    rows = {
        line.split(" | ")[0].lstrip("| "): line.strip("| ").split(" | ")
        for line in summary_table(results)[2:]
    }
    # the numbers README.md quotes, redrawn from the result files
    assert rows["TCL"][1:6] == ["85.4 ± 17.1", "85.1 ± 11.8", "85.3 ± 10.6", "0.11 ± 0.01", "3"]
    assert rows["TCL"][6:8] == ["96.7 ± 0.6", "0.10 ± 0.03"]
    assert rows["SACLag on true cost (reference)"][3] == "87.9 ± 6.7"
    assert len(rows) == 8  # six methods and two references
    assert condition_success(results, "tcl", "random").n == 3
