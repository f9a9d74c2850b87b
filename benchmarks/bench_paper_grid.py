"""One report over the committed ``tcl bench`` folders: the paper's comparison in one place.

The benchmark was run in pieces (one env, or some TrayCarry scenarios, per folder, budgets
``--learn-timesteps 10000 --transfer-timesteps 60000 --episodes 100``; each folder's
``README.md`` has its command). This script copies the result files of the paper's six
methods and the two reference rows from those folders into one output folder and writes
its report with ``tcl bench``'s own report code (``tcl_sb3.benchmark.report``), which
combines the TrayCarry scenario pieces of one method and seed into one run. The
``*_features`` ablations of WallFollow are left out (they are not the paper's methods),
and so are the mirrored-data folder (a different setting of the same scenarios: the
report would keep only one of the two) and the seed-1 TrayCarry folder (two of the six
scenarios: a seed's TrayCarry mean would be over other scenarios than seed 0's).

Usage::

    python benchmarks/bench_paper_grid.py --out benchmarks/results/bench_paper_grid

Nothing is trained; the output is redrawn from the JSON files alone.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from tcl_sb3.benchmark.report import METHOD_ORDER, write_report

RESULTS = Path(__file__).resolve().parent / "results"
#: The folders of the paper's grid (demonstration-only data, no mirror images).
FOLDERS = (
    "bench_wall_follow",
    "bench_wipe",
    "bench_tray_carry_bar",
    "bench_tray_carry_T-demo",
    "bench_tray_carry_L-demo",
    "bench_tray_carry_TL-random",
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=RESULTS / "bench_paper_grid")
    args = parser.parse_args()
    target = args.out / "results"
    if target.exists():
        shutil.rmtree(target)
    target.mkdir(parents=True)
    copied = 0
    for folder in FOLDERS:
        for path in sorted((RESULTS / folder / "results").glob("*.json")):
            if json.loads(path.read_text()).get("method") in METHOD_ORDER:
                shutil.copy2(path, target / path.name)
                copied += 1
    paths = write_report(args.out)
    print(f"{copied} results from {len(FOLDERS)} folders -> {paths['report']}")


if __name__ == "__main__":
    main()
