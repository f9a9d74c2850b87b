"""Write ``docs/results.md`` and each canonical results folder's README from the results alone.

The canonical folders of ``benchmarks/results/`` hold the results that a number in the
README or the docs quotes, one folder per protocol (:data:`FOLDERS`: the command that
produced it and the code commit it ran at). This tool reads them and writes:

* ``docs/results.md``: what tcl reaches, each block with its command and hardware line;
  the benchmark's tables come from :mod:`tcl_sb3.benchmark.report`'s own table functions;
* ``benchmarks/results/<folder>/README.md``: the folder's command, commit, hardware, files;
* ``docs/img/bench_full_*.png``: the full protocol's report figures, copied for the page.

::

    python benchmarks/results_page.py           # write them
    python benchmarks/results_page.py --check   # exit 1 if a committed one differs

Nothing is run or trained; the output depends on the committed results only.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tcl_sb3.benchmark.jsonl_jobs import read_jsonl
from tcl_sb3.benchmark.learning_curves import first_checkpoint_reaching, summarise_curves
from tcl_sb3.benchmark.protocol import TRUE_COST
from tcl_sb3.benchmark.report import (
    Results,
    Stat,
    correlation_tables,
    failure_split,
    failure_table,
    goal_violation_table,
    hardware_lines,
    margin_table,
    short_env,
    summary_table,
    tray_success_table,
)
from tcl_sb3.benchmark.store import PACK_FILE, load_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
PAGE = ROOT / "docs" / "results.md"
IMG = ROOT / "docs" / "img"

PID = '\'{"lagrange_update": "pid", "pid_kp": 1.0, "pid_ki": 0.0001}\''

#: The canonical folders: what each holds, the command behind it and its code commit.
FOLDERS: dict[str, dict[str, Any]] = {
    "bench_full": {
        "title": "`tcl bench --full`: the paper's protocol, seeds 0-2",
        "commands": [
            "tcl bench --full --out benchmarks/results/bench_full",
            "tcl bench --pack --report-only --out benchmarks/results/bench_full",
        ],
        "commit": "a1cc3cb to 591d414 (a job's key does not depend on `--envs`, `--seeds` or "
        "`--methods`, which select the jobs: the first command resumes from this folder)",
    },
    "bench_full_true_cost_100k": {
        "title": "The true-cost reference's stalled cells of `bench_full` at 100,000 transfer "
        "steps",
        "commands": [
            "tcl bench --full --envs TrayCarry --seeds 1 --methods saclag_true_cost "
            "--scenarios L-random --transfer-timesteps 100000 --out OUT",
            "tcl bench --full --envs TrayCarry --seeds 2 --methods saclag_true_cost "
            "--scenarios bar-random --transfer-timesteps 100000 --out OUT",
            "tcl bench --pack --report-only --out benchmarks/results/bench_full_true_cost_100k",
        ],
        "commit": "6cea17d",
    },
    "speed": {
        "title": "Environment speed: steps/s of the 2D envs",
        "commands": [
            "python benchmarks/speed.py envs --steps 10000 --out benchmarks/results/speed/envs.json"
        ],
        "commit": "the record's",
    },
    "sample_efficiency": {
        "title": "Sample efficiency of the constrained learners on the true cost",
        "commands": [
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag --seeds 0 1 2 --steps 50000 --eval-every 5000 --episodes 100",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag-SB3 --envs TCL/Wipe-v0 --seeds 0 1",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--report --figure docs/img/sample_efficiency.png",
        ],
        "commit": "the record's",
    },
    "tcl_demo": {
        "title": "The main job, `tcl demo`, on WallFollow: seeds 0-2",
        "commands": ["tcl demo --seed S     # S = 0, 1, 2"],
        "commit": "see the files",
    },
}

#: tcl_demo's files: (file, what it is, the command, its commit).
TCL_DEMO_FILES = (
    (
        "tcl_demo_seed0.json",
        "`tcl demo`'s `metrics.json`, seed 0, the current defaults",
        "tcl demo --seed 0",
        "0444f18",
    ),
    (
        "transfer_seed1.json, transfer_seed2.json",
        "the transfer `tcl demo` runs (PID multiplier rule, 60,000 steps) of the constraint "
        "that `tcl demo --seed S` learned, seeds 1 and 2",
        f"python benchmarks/transfer_ablation.py CONSTRAINT --seed S --steps 60000 --saclag {PID}",
        "abe7d10",
    ),
    (
        "correlations.json",
        "decomposition correlations of the three seeds' constraints and of the true cost, "
        "20 novel walls x 500 uniform random actions",
        "python benchmarks/constraint_correlations.py CONSTRAINT0 CONSTRAINT1 CONSTRAINT2",
        "2447e37",
    ),
    (
        "true_cost_seed0.json, true_cost_seed1.json, true_cost_seed2.json",
        "SACLag trained on the true cost in the novel walls: the same budget, data and "
        "multiplier rule as the transfer (the upper bound)",
        f"python benchmarks/true_cost_transfer.py --seeds S --steps 60000 --saclag {PID}",
        "4e3a577 (seeds 0, 2), 93cb324 (seed 1)",
    ),
)
#: tcl_demo's files carry no hardware record; what ran them.
TCL_DEMO_HARDWARE = "a 2-core x86_64 machine, no GPU, CPU torch (the files name no CPU model)"

BENCH_FIGURES = ("task_success", "goal_violation", "correlations", "trajectories")


def _load(path: Path) -> Any:
    return json.loads(path.read_text())


def _commands(commands: Sequence[str]) -> list[str]:
    return ["```bash", *commands, "```"]


def _hardware(results: Sequence[dict[str, Any]]) -> list[str]:
    return ["Hardware and software: " + "; ".join(hardware_lines(results)) + "."]


def _protocol(results: Results) -> str:
    """The budgets, episodes and seeds of a bench folder, as read from its jobs."""
    parts = []
    for env_id in results.envs:
        episodes = sorted({r["job"]["episodes"] for r in results.all if r["env_id"] == env_id})
        parts.append(
            f"{short_env(env_id)} {', '.join(results.scenarios(env_id))} x "
            f"{' / '.join(map(str, episodes))} episodes"
        )
    learned = [r["job"] for r in results.all if r.get("kind") == "learned"]
    learn = sorted({job["learn_timesteps"] for job in learned})
    transfer = sorted({job["transfer_timesteps"] for job in learned})
    seeds = sorted({int(r["seed"]) for r in results.all})
    return (
        f"{len(results.all)} jobs, seeds {', '.join(map(str, seeds))}; "
        f"{' / '.join(f'{n:,}' for n in learn)} learning steps per method, "
        f"{' / '.join(f'{n:,}' for n in transfer)} SACLag transfer steps per test scenario; "
        + "; ".join(parts)
        + " (evaluation episodes per test scenario)."
    )


# ---------------------------------------------------------------------- page blocks
def bench_full_block() -> list[str]:
    raw = load_results(RESULTS / "bench_full")
    results = Results(raw)
    corr_raw, corr_indicator = correlation_tables(results)
    return [
        "## The paper's comparison (`tcl bench --full`)",
        "",
        "Every method learns its constraint from the 32 shipped demonstrations of each env, "
        "the same SACLag transfers it to each test scenario, and the policy is scored with "
        "the true cost. GC, AC, ICL-Soft and ICRL are given the true task reward; TCL and "
        "FC are not. Two references: the demonstrations' recorder re-used unchanged, and "
        "SACLag trained on the true cost (the upper bound of transfer). " + _protocol(results),
        "",
        "TCL's inputs in these runs: its `r_c` read each env's `constraint_feature_indices` "
        "(WallFollow `d_wall`, TrayCarry the object's angle, Wipe the normal force). TCL's "
        "default reads every component that is not a task feature "
        "(`docs/algorithms/tcl.md`): the same input in WallFollow, whose only non-task "
        "component is `d_wall`, and more inputs in TrayCarry and Wipe.",
        "",
        *_commands(FOLDERS["bench_full"]["commands"][:1]),
        "",
        *_hardware(raw),
        "",
        "The full report, with every scenario and each run's wall-clock: "
        "`benchmarks/results/bench_full/report.md`.",
        "",
        "### Summary",
        "",
        "Each env's value is the mean over its test scenarios per seed, then over the "
        "seeds; TrayCarry's demo-like and random columns are the means over its three "
        "objects under that start-goal condition.",
        "",
        *summary_table(results),
        "",
        "### TrayCarry per object and start-goal condition (paper Fig. eval)",
        "",
        "The demonstrations carry the bar under the demo condition, all rightward.",
        "",
        *tray_success_table(results),
        "",
        *margin_table(results),
        "",
        "![Task success](img/bench_full_task_success.png)",
        "",
        "### Goal completion and violation (paper Fig. comparison-violation)",
        "",
        *goal_violation_table(results),
        "",
        "![Goal completion and violation](img/bench_full_goal_violation.png)",
        "",
        "### Decomposition correlations (paper Fig. corr)",
        "",
        "Sample correlations over random scenarios of the learned residual with the true "
        "task reward `r_E` (aim ~0) and the true constraint reward `-c_E` (aim high): the "
        "raw residual `r_c = -c`, then the constraint as the transfer uses it, "
        "`r_c = -1[c > xi]` at the learned threshold `xi`.",
        "",
        *corr_raw,
        "",
        *corr_indicator,
        "",
        "![Correlations](img/bench_full_correlations.png)",
        "",
        "### How the failed episodes failed",
        "",
        "Episodes without task success, seeds and test scenarios pooled: *timeouts* never "
        "reached the goal and never violated (the transfer stalled), *violating* had a "
        "violating step.",
        "",
        *failure_table(results),
        "",
        "![Trajectories in novel scenarios](img/bench_full_trajectories.png)",
        "",
        "*The first evaluation episodes of each method's policy in a novel scenario (lowest "
        "seed): red where the constraint holds, orange where it is violated; green start, "
        "purple goal.*",
        "",
    ]


def true_cost_100k_block() -> list[str]:
    raw = load_results(RESULTS / "bench_full_true_cost_100k")
    full = Results(load_results(RESULTS / "bench_full"))
    cells = []
    for r in sorted(raw, key=lambda r: int(r["seed"])):
        for name, s in r["scenarios"].items():
            before = [
                f["scenarios"][name]["task_success_rate"]
                for f in full.select(r["method"], r["env_id"])
                if int(f["seed"]) == int(r["seed"]) and name in f["scenarios"]
            ]
            was = f"{100 * before[0]:.1f}%" if before else "not run"
            cells.append(
                f"seed {r['seed']} {name}: {was} -> {100 * s['task_success_rate']:.1f}% "
                f"({100 * s['violation_rate']:.2f}% violating steps)"
            )
    steps = sorted({r["job"]["transfer_timesteps"] for r in raw})
    assert {r["method"] for r in raw} == {TRUE_COST}, "the folder holds the true-cost reference"
    env_id = raw[0]["env_id"]
    timeouts = []
    for method in (TRUE_COST, "tcl"):
        split = failure_split(full, method, env_id)
        assert split is not None, f"{method} has per-episode arrays in bench_full"
        timeouts.append(f"{100 * split.share(split.timeouts):.0f}%")
    return [
        "## Stalled transfers with twice the steps",
        "",
        "The two TrayCarry cells where SACLag on the true cost stalled in `bench_full` "
        f"({timeouts[0]} of its failed TrayCarry episodes, and {timeouts[1]} of TCL's, are "
        "timeouts without a violating step), "
        f"rerun with {' / '.join(f'{n:,}' for n in steps)} instead of 50,000 transfer steps, "
        "everything else equal (seed, demonstrations, 1000 episodes), task success: "
        + "; ".join(cells)
        + ". With the true constraint the stalls are the transfer's budget: twice the steps "
        "find the carry.",
        "",
        *_commands(FOLDERS["bench_full_true_cost_100k"]["commands"][:2]),
        "",
        *_hardware(raw),
        "",
    ]


def tcl_demo_rows() -> dict[str, list[float]]:
    """Per seed 0-2: TCL's transfer, its constraint's correlations, the true-cost bound."""
    folder = RESULTS / "tcl_demo"
    seed0 = _load(folder / "tcl_demo_seed0.json")
    transfers = [seed0["policies"]["TCL transfer (SACLag + learned constraint)"]]
    transfers += [_load(folder / f"transfer_seed{s}.json") for s in (1, 2)]
    rows = _load(folder / "correlations.json")["rows"]
    learned = [next(r for r in rows if f"_s{s}/" in r["constraint"]) for s in range(3)]
    true_cost = [_load(folder / f"true_cost_seed{s}.json")[0]["metrics"] for s in range(3)]
    return {
        "success": [t["task_success_rate"] for t in transfers],
        "violation": [t["violation_rate"] for t in transfers],
        "corr_task": [r["indicator_task_vs_residual"] for r in learned],
        "corr_constraint": [r["indicator_constraint_vs_residual"] for r in learned],
        "raw_task": [r["task_vs_residual"] for r in learned],
        "raw_constraint": [r["constraint_vs_residual"] for r in learned],
        "true_success": [m["task_success_rate"] for m in true_cost],
        "true_violation": [m["violation_rate"] for m in true_cost],
    }


def tcl_demo_block() -> list[str]:
    folder = RESULTS / "tcl_demo"
    seed0 = _load(folder / "tcl_demo_seed0.json")
    config, policies = seed0["config"], seed0["policies"]
    v = tcl_demo_rows()
    keys = ("success", "violation", "corr_task", "corr_constraint", "true_success",
            "true_violation")  # fmt: skip
    formats = (
        lambda x: f"{100 * x:.1f}",
        lambda x: f"{100 * x:.2f}",
        lambda x: f"{x:.3f}",
        lambda x: f"{x:.3f}",
        lambda x: f"{100 * x:.1f}",
        lambda x: f"{100 * x:.2f}",
    )
    header = ["seed", "TCL transfer: success", "violating steps", "corr(r_E, r_c)",
              "corr(-c_E, r_c)", "SACLag on the true cost: success", "violating steps"]  # fmt: skip
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for seed in range(3):
        cells = [fmt(v[k][seed]) for k, fmt in zip(keys, formats, strict=True)]
        lines.append(f"| {seed} | " + " | ".join(cells) + " |")
    stats = [Stat.of(v[k]) for k in keys]
    means = [
        stats[0].text(),
        stats[1].text(digits=2),
        stats[2].text(False, 3),
        stats[3].text(False, 3),
        stats[4].text(),
        stats[5].text(digits=2),
    ]
    lines.append("| mean ± sd | " + " | ".join(means) + " |")
    expert = policies["demonstration expert (unchanged)"]
    sac = policies["SAC (no constraint)"]
    flags = seed0["constraint"]["learned_flags_true_violations"]
    timings = seed0["timings_seconds"]
    return [
        "## The main job (`tcl demo`, WallFollow, three seeds)",
        "",
        f"TCL learns a task reward and a constraint from the 32 shipped demonstrations of "
        f"one wall ({config['tcl_steps']:,} env steps); SACLag reuses the constraint at its "
        f"threshold on random sinusoidal walls the demonstrations never showed "
        f"({config['transfer_steps']:,} steps, the relabelled demonstrations in "
        f"{100 * config['demonstration_ratio']:.0f}% of each minibatch); "
        f"{config['episodes']} evaluation walls, scored with the true cost. The "
        "correlations are those of the constraint at its threshold, `r_c = -1[c > xi]` "
        "(aims: `|corr(r_E, r_c)| < 0.1`, `corr(-c_E, r_c) > 0.9`).",
        "",
        *_commands(["tcl demo --seed S     # S = 0, 1, 2"]),
        "",
        *lines,
        "",
        "Seed 0 is `tcl demo`'s output; seeds 1 and 2 are the same transfer of the "
        "constraints `tcl demo --seed 1` and `--seed 2` learned; the last two columns are "
        "SACLag trained on the true cost in the novel walls with the transfer's budget, data "
        "and multiplier rule (the upper bound).",
        "",
        f"Next to it (seed 0): the demonstration expert re-used unchanged succeeds in "
        f"{100 * expert['task_success_rate']:.1f}% ({100 * expert['violation_rate']:.2f}% "
        f"violating steps), SAC without a constraint, on the same data, in "
        f"{100 * sac['task_success_rate']:.1f}% ({100 * sac['violation_rate']:.2f}%). "
        f"Seed 0's constraint flags {100 * flags['true_violations_flagged']:.1f}% of the "
        f"truly violating steps and {100 * flags['valid_steps_flagged']:.1f}% of the valid "
        f"ones. The raw residual `r_c = -c` correlates "
        f"{Stat.of(v['raw_task']).text(False, 3)} with `r_E` and "
        f"{Stat.of(v['raw_constraint']).text(False, 3)} with `-c_E`: its scale inside the "
        "valid set is arbitrary, its boundary is the one above.",
        "",
        f"Wall-clock of seed 0 (`--workers {config['workers']}`): TCL "
        f"{timings['tcl']:.0f} s, then the transfer and SAC side by side "
        f"{timings['transfer_and_sac']:.0f} s; on {TCL_DEMO_HARDWARE}. Each number's file, "
        "command and commit: `benchmarks/results/tcl_demo/README.md`.",
        "",
        "![Learned cost against d_wall](img/tcl_demo_constraint_seed0.png)",
        "",
        "*Seed 0: the learned cost `c = -r_c` against `d_wall` on the novel walls (green: "
        "truly valid steps, red: violating ones); the dashed line is the threshold.*",
        "",
    ]


def speed_hardware(record: dict[str, Any]) -> str:
    """A speed record's hardware line: CPU, signature, versions, load, commit, date."""
    signature = record.get("cpu_signature") or {}
    parts = ", ".join(
        f"{k} {signature[k]}" for k in ("family", "model", "stepping") if k in signature
    )
    versions = ", ".join(f"{k} {v}" for k, v in sorted(record["versions"].items()))
    load = record.get("load_average")
    return (
        f"{record['cpu']} ({signature.get('vendor', '?')}, {parts}, torch "
        f"{signature.get('torch_capability', '?')}); {versions}; load average "
        f"{' / '.join(map(str, load)) if load else 'not recorded'} (1 / 5 / 15 min); "
        f"commit {record.get('commit')}, finished {str(record.get('finished_at'))[:10]}"
    )


def speed_block() -> list[str]:
    record = _load(RESULTS / "speed" / "envs.json")
    header = ["env", "bare steps/s", "gym.make steps/s", "time in `Space.step`",
              "make_vec(2) sync", "make_vec(2) async"]  # fmt: skip
    rows = [
        f"| {r['env']} | {r['bare_steps_per_s']:.0f} | {r['make_steps_per_s']:.0f} | "
        f"{100 * r['physics_share']:.0f}% | {r['vec2_sync_steps_per_s']:.0f} | "
        f"{r['vec2_async_steps_per_s']:.0f} |"
        for r in record["rows"]
    ]
    return [
        "## Environment speed",
        "",
        "Steps/s of each 2D env on its demonstration scenario, uniform random actions, reset "
        "every 100 steps: the bare env (`env.unwrapped.step`), through `gym.make`'s "
        "wrappers, the share of the bare step in pymunk's `Space.step` (cProfile), and "
        "`gym.make_vec` with two envs (both modes). One run on shared cores: other jobs "
        "slow every number, the load average says how busy the cores were.",
        "",
        *_commands([record["command"]]),
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *rows,
        "",
        f"Hardware and software: {speed_hardware(record)}.",
        "",
    ]


SUCCESS_TARGET, VIOLATION_TARGET = 0.95, 0.005


def sample_efficiency_block() -> list[str]:
    folder = RESULTS / "sample_efficiency"
    record = _load(folder / "record.json")
    rows = read_jsonl(folder / "curves.jsonl")
    summary = summarise_curves(rows)
    learners = sorted({learner for _, learner in summary})
    table = [
        "| env | learner | seeds | "
        + " | ".join(f"{p.steps / 1000:g}k" for p in next(iter(summary.values())))
        + " | first at >= 95% / <= 0.5% |",
    ]
    table.append("|" + "---|" * (len(next(iter(summary.values()))) + 4))
    for (env_id, learner), points in summary.items():
        first = first_checkpoint_reaching(points, SUCCESS_TARGET, VIOLATION_TARGET)
        cells = [
            f"{100 * p.success:.1f} ({100 * p.success_range[0]:.0f}-"
            f"{100 * p.success_range[1]:.0f}) / {100 * p.violation:.2f}"
            for p in points
        ]
        table.append(
            f"| {short_env(env_id)} | {learner} | {points[-1].seeds} | "
            + " | ".join(cells)
            + f" | {'not reached' if first is None else f'{first.steps:,}'} |"
        )
    scenarios = {r["env_id"]: set() for r in rows}
    for r in rows:
        scenarios[r["env_id"]].add(r["scenario"])
    return [
        "## Sample efficiency of the constrained learner",
        "",
        f"{', '.join(learners)} trained on each env's **true** cost (the upper bound of any "
        "learned constraint; SACLag-SB3 is SACLag with SB3's own actor, critics and Adam, "
        "the same functions as SACLag's lean modules) in its test scenarios ("
        + "; ".join(f"{short_env(e)}: {', '.join(sorted(n))}" for e, n in scenarios.items())
        + "), with the transfer's settings: [64, 64] networks, batch 256, per-step cost "
        "limit 0, the PID multiplier, the shipped demonstrations in a quarter of each "
        "minibatch. Every 5,000 env steps: 100 evaluation episodes per scenario. Each cell: "
        "task success in % (the range over seeds) / violating steps in %, the mean over "
        "seeds of each seed's mean over the env's scenarios.",
        "",
        *_commands(FOLDERS["sample_efficiency"]["commands"]),
        "",
        *table,
        "",
        "![Task success and violating steps against env steps](img/sample_efficiency.png)",
        "",
        f"Hardware and software: {record['cpu']} (family "
        f"{record['cpu_signature'].get('family')}, model {record['cpu_signature'].get('model')}, "
        f"torch {record['cpu_signature'].get('torch_capability')}), 2 worker processes, one "
        f"torch thread each; commit {record['commit']}.",
        "",
    ]


def learner_speed_block() -> list[str]:
    record = _load(RESULTS / "speed" / "learners.json")
    rows = []
    for learner, speeds in record["speeds"].items():
        ratios = record["ratios_to_sac"][learner]
        rows.append(
            f"| {learner} | {sorted(speeds)[len(speeds) // 2]:.1f} "
            f"({', '.join(f'{v:.1f}' for v in speeds)}) | "
            f"{', '.join(f'{v:.1f}' for v in record['paired_sac_speeds'][learner])} | "
            f"**{sorted(ratios)[len(ratios) // 2]:.2f}** "
            f"({', '.join(f'{v:.2f}' for v in ratios)}) |"
        )
    return [
        "## Learner speed",
        "",
        "Env steps/s of each constrained learner next to SB3's SAC on `TCL/WallFollow-v0`, "
        "the same [64, 64] networks, batch 256, one gradient step per env step, one torch "
        "thread; each learner's ratio is to a SAC run beside it (`docs/algorithms/sac_lag.md`, "
        "Speed).",
        "",
        *_commands([record["command"]]),
        "",
        "| learner | steps/s, median (per repeat) | its SAC runs (steps/s) "
        "| / SAC, median (per repeat) |",
        "|---|---|---|---|",
        *rows,
        "",
        f"Hardware and software: {speed_hardware(record)}.",
        "",
    ]


def page() -> str:
    lines = [
        "# Results",
        "",
        "What tcl reaches, from the committed results in `benchmarks/results/`; each block "
        "names the command that reproduces it and the hardware it ran on. Task success = "
        "goal reached without a violating step; violation rate = violating steps / all "
        "steps (the paper's); rates in %, mean ± sample standard deviation over seeds. "
        "Evaluation episodes use reset seeds 10000 + k, which no training uses. This page is "
        "written by `python benchmarks/results_page.py` from those folders.",
        "",
        *bench_full_block(),
        *true_cost_100k_block(),
        *tcl_demo_block(),
        *sample_efficiency_block(),
        *learner_speed_block(),
        *speed_block(),
    ]
    while lines[-1] == "":
        lines.pop()
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- folder READMEs
def readme(name: str) -> str:
    spec = FOLDERS[name]
    folder = RESULTS / name
    lines = [f"# {spec['title']}", "", *_commands(spec["commands"]), ""]
    if name == "tcl_demo":
        lines += [
            "| file | what | command | commit |",
            "|---|---|---|---|",
            *(
                f"| `{files.replace(', ', '`, `')}` | {what} | `{command}` | {commit} |"
                for files, what, command, commit in TCL_DEMO_FILES
            ),
            "",
            "A command of a script no longer in `benchmarks/` runs at its commit "
            "(`git show COMMIT:benchmarks/SCRIPT`). CONSTRAINT is the `constraint.npz` that "
            "`tcl demo --seed S` writes. Hardware: " + TCL_DEMO_HARDWARE + ".",
        ]
    elif name == "sample_efficiency":
        record = _load(folder / "record.json")
        lines += [
            f"Code: commit {record['commit']}.",
            "",
            f"Hardware: {record['cpu']} (family {record['cpu_signature'].get('family')}, model "
            f"{record['cpu_signature'].get('model')}, torch "
            f"{record['cpu_signature'].get('torch_capability')}); 2 worker processes, one torch "
            "thread each.",
            "",
            "`curves.jsonl` holds one record per (learner, env, scenario, seed) with its "
            "learning curve; `record.json` the command, commit and hardware.",
        ]
    elif name == "speed":
        record = _load(folder / "envs.json")
        lines += [
            f"Code: commit {record.get('commit')}.",
            "",
            f"Hardware and software: {speed_hardware(record)}.",
            "",
            "`envs.json` holds the rows, the command and the hardware "
            "(`python benchmarks/speed.py envs --help`).",
        ]
        learners_file = folder / "learners.json"
        if learners_file.is_file():
            learners = _load(learners_file)
            lines += [
                "",
                "## Learner speed: env steps/s of the constrained learners next to SB3's SAC",
                "",
                *_commands([learners["command"]]),
                "",
                f"Hardware and software: {speed_hardware(learners)}.",
                "",
                "`learners.json` holds each learner's steps/s per repeat, the SAC run paired "
                "with it and the ratios; the table and what it means: the Speed section of "
                "`docs/algorithms/sac_lag.md`.",
            ]
    else:
        raw = load_results(folder)
        lines += [
            f"Code: commit {spec['commit']}.",
            "",
            *_hardware(raw),
            "",
            f"`{PACK_FILE}` holds the {len(raw)} result JSONs, one per line "
            "(`tcl_sb3.benchmark.store.read_pack`); `report.md`, `results.csv`, "
            "`correlations.csv` and `figures/` are the report the second command writes "
            "from them.",
        ]
    return "\n".join(lines) + "\n"


def outputs() -> dict[Path, bytes]:
    """Every file this tool writes, with its content."""
    out = {PAGE: page().encode()}
    for name in FOLDERS:
        out[RESULTS / name / "README.md"] = readme(name).encode()
    for fig in BENCH_FIGURES:
        source = RESULTS / "bench_full" / "figures" / f"{fig}.png"
        out[IMG / f"bench_full_{fig}.png"] = source.read_bytes()
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a written file differs")
    args = parser.parse_args(argv)
    stale = []
    for path, content in outputs().items():
        if not path.is_file() or path.read_bytes() != content:
            stale.append(path)
            if not args.check:
                path.write_bytes(content)
    for path in stale:
        print(f"{'out of date' if args.check else 'wrote'}: {path.relative_to(ROOT)}")
    if args.check and stale:
        print("run `python benchmarks/results_page.py`", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
