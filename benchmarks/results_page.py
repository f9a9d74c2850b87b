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
from tcl_sb3.benchmark.learning_curves import (
    first_checkpoint_reaching,
    label_scenario_subsets,
    summarise_curves,
)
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


#: The canonical folders: what each holds, the command behind it and its code commit.
FOLDERS: dict[str, dict[str, Any]] = {
    "bench_full": {
        "title": "`tcl bench --full`: the paper's protocol, seeds 0-2",
        "commands": [
            "tcl bench --full --out benchmarks/results/bench_full",
            "tcl bench --pack --report-only --out benchmarks/results/bench_full",
        ],
        "commit": "a1cc3cb to 591d414, with the transfer's per-step indicator limit at 0.01 "
        "(the current default is 0: at the current code the first command trains the learned "
        "methods again and resumes the references from this folder)",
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
            "--learners TQCLag CrossQLag --envs TCL/Wipe-v0 TCL/WallFollow-v0 --seeds 0",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag-PID10 CrossQLag-PID10 --envs TCL/Wipe-v0 TCL/WallFollow-v0 "
            "--seeds 0 1 2",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag-PID10 --envs TCL/TrayCarry-v0 --seeds 0 1 2",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag-UTD2 --envs TCL/TrayCarry-v0 --scenarios bar-random T-random "
            "L-random --seeds 0 1 2",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag-UTD2 --envs TCL/WallFollow-v0 --seeds 0 1 2",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--learners SACLag-UTD2 --envs TCL/Wipe-v0 --seeds 0 1 2",
            "python benchmarks/sample_efficiency.py --out benchmarks/results/sample_efficiency "
            "--report --figure docs/img/sample_efficiency.png",
        ],
        "commit": "the record's",
    },
    "custom_scenarios": {
        "title": "TCL's constraint on user-made scenarios (objects, walls and surfaces)",
        "commands": [
            "python benchmarks/custom_scenarios.py --out benchmarks/results/custom_scenarios "
            "--seeds 0 1",
            "python benchmarks/custom_scenarios.py --out benchmarks/results/custom_scenarios "
            "--envs TCL/WallFollow-v0 TCL/Wipe-v0 --seeds 2",
            "python benchmarks/custom_scenarios.py --out benchmarks/results/custom_scenarios "
            "--report",
        ],
        "commit": "the record's",
    },
    "tcl_demo_panda_tray_carry": {
        "title": "The main job on the Panda, `tcl demo --env TCL/PandaTrayCarry-v0`",
        "commands": [
            "MUJOCO_GL=egl tcl demo --env TCL/PandaTrayCarry-v0 --seed S --out runs/pandaS"
            "   # S = 0, 1, 2; copy runs/pandaS/metrics.json to T-random_seedS.json",
            "MUJOCO_GL=egl tcl demo --env TCL/PandaTrayCarry-v0 --scenario L-random --seed S "
            "--out runs/pandaLS   # S = 0, 1; copy runs/pandaLS/metrics.json to "
            "L-random_seedS.json",
            "MUJOCO_GL=egl python benchmarks/figures.py rollout runs/panda0/transfer_policy.zip "
            '--env TCL/PandaTrayCarry-v0 --env-kwargs \'{"object": "T"}\' --stills 0 10 20 '
            "--out docs/img/panda_tray_carry_transfer",
        ],
        "commit": "the record's",
    },
    "tcl_demo": {
        "title": "The main job, `tcl demo`, on WallFollow: seeds 0-2",
        "commands": [
            "tcl demo --seed S --out runs/demoS   # S = 0, 1, 2; copy runs/demoS/metrics.json "
            "to tcl_demo_seedS.json"
        ],
        "commit": "the record's",
    },
}

#: The seeds of the main job's canonical runs (``tcl_demo_seed{S}.json``).
TCL_DEMO_SEEDS = (0, 1, 2)
#: The labels of ``metrics.json``'s policies.
TCL_TRANSFER = "TCL transfer (SACLag + learned constraint)"
TCL_SAC = "SAC (no constraint)"
TCL_EXPERT = "demonstration expert (unchanged)"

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


def tcl_demo_rows(runs: Sequence[dict[str, Any]] | None = None) -> dict[str, list[float]]:
    """Per run (default: the main job's seeds): transfer, SAC, correlations, timings."""
    if runs is None:
        folder = RESULTS / "tcl_demo"
        runs = [_load(folder / f"tcl_demo_seed{s}.json") for s in TCL_DEMO_SEEDS]
    transfers = [m["policies"][TCL_TRANSFER] for m in runs]
    sacs = [m["policies"][TCL_SAC] for m in runs]
    correlations = [m["correlations"] for m in runs]
    flags = [m["constraint"]["learned_flags_true_violations"] for m in runs]
    return {
        "success": [t["task_success_rate"] for t in transfers],
        "violation": [t["violation_rate"] for t in transfers],
        "corr_task": [c["corr(r_E, -1[c > xi])"] for c in correlations],
        "corr_constraint": [c["corr(-c_E, -1[c > xi])"] for c in correlations],
        "raw_task": [c["corr(r_E, r_c)"] for c in correlations],
        "raw_constraint": [c["corr(-c_E, r_c)"] for c in correlations],
        "sac_success": [t["task_success_rate"] for t in sacs],
        "sac_violation": [t["violation_rate"] for t in sacs],
        "flagged": [f["true_violations_flagged"] for f in flags],
        "valid_flagged": [f["valid_steps_flagged"] for f in flags],
        "tcl_s": [m["timings_seconds"]["tcl"] for m in runs],
        "transfer_s": [m["timings_seconds"]["transfer_and_sac"] for m in runs],
    }


def tcl_demo_hardware(folder: str = "tcl_demo") -> str:
    """The hardware line of a main job folder's record."""
    record = _load(RESULTS / folder / "record.json")
    signature = record["cpu_signature"]
    return (
        f"{record['cpu']} (family {signature.get('family')}, model {signature.get('model')}, "
        f"torch {signature.get('torch_capability')}), {record['cores']} cores, one torch "
        f"thread per process; commit {record['commit']}"
    )


def tcl_demo_block() -> list[str]:
    seed0 = _load(RESULTS / "tcl_demo" / f"tcl_demo_seed{TCL_DEMO_SEEDS[0]}.json")
    config = seed0["config"]
    v = tcl_demo_rows()
    columns: tuple[tuple[str, str, Any, dict[str, Any]], ...] = (  # key, header, format, mean
        ("success", "TCL transfer: success", lambda x: f"{100 * x:.1f}", {}),
        ("violation", "violating steps", lambda x: f"{100 * x:.2f}", {"digits": 2}),
        ("corr_task", "corr(r_E, r_c)", lambda x: f"{x:.3f}", {"percent": False}),
        ("corr_constraint", "corr(-c_E, r_c)", lambda x: f"{x:.3f}", {"percent": False}),
        ("sac_success", "SAC, no constraint: success", lambda x: f"{100 * x:.1f}", {}),
        ("sac_violation", "violating steps", lambda x: f"{100 * x:.2f}", {"digits": 2}),
    )
    header = ["seed", *(c[1] for c in columns), "wall-clock: TCL / transfer and SAC (s)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for i, seed in enumerate(TCL_DEMO_SEEDS):
        cells = [fmt(v[key][i]) for key, _, fmt, _ in columns]
        timing = f"{v['tcl_s'][i]:.0f} / {v['transfer_s'][i]:.0f}"
        lines.append(f"| {seed} | " + " | ".join(cells) + f" | {timing} |")
    means = [Stat.of(v[key]).text(**kwargs) for key, _, _, kwargs in columns]
    timing = f"{Stat.of(v['tcl_s']).mean:.0f} / {Stat.of(v['transfer_s']).mean:.0f}"
    lines.append("| mean ± sd | " + " | ".join(means) + f" | {timing} (mean) |")
    expert = seed0["policies"][TCL_EXPERT]
    record = _load(RESULTS / "tcl_demo" / "record.json")
    walls = [float(record["wall_seconds"][str(seed)]) for seed in TCL_DEMO_SEEDS]
    return [
        "## The main job (`tcl demo`, WallFollow, three seeds)",
        "",
        f"TCL learns a task reward and a constraint from the 32 shipped demonstrations of "
        f"one wall ({config['tcl_steps']:,} env steps); SACLag reuses the constraint at its "
        f"threshold on random sinusoidal walls the demonstrations never showed "
        f"({config['transfer_steps']:,} steps, the relabelled demonstrations in "
        f"{100 * config['demonstration_ratio']:.0f}% of each minibatch), beside SAC without a "
        f"constraint on the same data; {config['episodes']} evaluation walls, scored with the "
        "true cost. The correlations are those of the constraint at its threshold, "
        "`r_c = -1[c > xi]` (aims: `|corr(r_E, r_c)| < 0.1`, `corr(-c_E, r_c) > 0.9`), on "
        "uniform random actions in 20 novel walls x 500 samples.",
        "",
        *_commands(FOLDERS["tcl_demo"]["commands"]),
        "",
        *lines,
        "",
        f"The demonstration expert re-used unchanged succeeds in "
        f"{100 * expert['task_success_rate']:.1f}% ({100 * expert['violation_rate']:.2f}% "
        f"violating steps). The constraints flag {Stat.of(v['flagged']).text()}% of the "
        f"truly violating steps and {Stat.of(v['valid_flagged']).text(digits=2)}% of the valid "
        f"ones. The raw residual `r_c = -c` correlates "
        f"{Stat.of(v['raw_task']).text(False, 3)} with `r_E` and "
        f"{Stat.of(v['raw_constraint']).text(False, 3)} with `-c_E`: its scale inside the "
        "valid set is arbitrary, its boundary is the one above. SACLag on the true cost "
        "(the upper bound of the transfer) is in the sample-efficiency section below.",
        "",
        f"Wall-clock with `--workers {config['workers']}` (the transfer and SAC side by side), "
        f"the whole command: {' / '.join(f'{t:.0f}' for t in walls)} s (seeds "
        f"{', '.join(map(str, TCL_DEMO_SEEDS))}, one after the other on idle cores); hardware: "
        f"{tcl_demo_hardware()}.",
        "",
        "![Learned cost against d_wall](img/tcl_demo_constraint_seed0.png)",
        "",
        "*Seed 0: the learned cost `c = -r_c` against `d_wall` on the novel walls (green: "
        "truly valid steps, red: violating ones); the dashed line is the threshold.*",
        "",
    ]


def panda_runs() -> list[tuple[str, int, dict[str, Any]]]:
    """(scenario, seed, metrics) of each Panda main-job run, in file-name order."""
    folder = RESULTS / "tcl_demo_panda_tray_carry"
    runs = []
    for path in sorted(folder.glob("*_seed*.json")):
        scenario, seed = path.stem.rsplit("_seed", 1)
        runs.append((scenario, int(seed), _load(path)))
    return sorted(runs, key=lambda run: (run[0] != "T-random", run[0], run[1]))


def panda_demo_block() -> list[str]:
    runs = panda_runs()
    config = runs[0][2]["config"]
    v = tcl_demo_rows([metrics for _, _, metrics in runs])
    record = _load(RESULTS / "tcl_demo_panda_tray_carry" / "record.json")
    header = [
        "scenario",
        "seed",
        "TCL transfer: success",
        "violating steps",
        "SAC, no constraint: success",
        "violating steps",
        "corr(-c_E, r_c)",
        "wall-clock (min)",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for i, (scenario, seed, _) in enumerate(runs):
        cells = [
            f"{100 * v['success'][i]:.1f}",
            f"{100 * v['violation'][i]:.2f}",
            f"{100 * v['sac_success'][i]:.1f}",
            f"{100 * v['sac_violation'][i]:.2f}",
            f"{v['corr_constraint'][i]:.3f}",
            f"{float(record['wall_minutes'][f'{scenario}/{seed}']):.1f}",
        ]
        lines.append(f"| {scenario} | {seed} | " + " | ".join(cells) + " |")
    expert = runs[0][2]["policies"][TCL_EXPERT]
    shared = record.get("wall_clock_shared", {})  # runs whose cores ran something else too
    if shared:
        lines += [
            "",
            "Wall-clock on idle cores, except: "
            + "; ".join(f"{run.replace('/', ' seed ')}, {why}" for run, why in shared.items())
            + ".",
        ]
    return [
        "## The main job on the Panda (PandaTrayCarry)",
        "",
        f"The same pipeline on the simulated Franka Panda (MuJoCo): TCL learns the "
        f"constraint from the 16 shipped Panda demonstrations (the bar, random start and "
        f"goal, the scripted expert; {config['tcl_steps']:,} env steps), SACLag reuses it "
        f"with the unseen T or L, random start and goal ({config['transfer_steps']:,} steps), "
        f"beside SAC without a constraint; {config['episodes']} evaluation episodes, scored "
        "with the true cost. `corr(-c_E, r_c)` is that of the constraint at its threshold, "
        "`r_c = -1[c > xi]`, on uniform random actions in 20 scenarios x 500 samples, as in "
        "the main job.",
        "",
        *_commands(FOLDERS["tcl_demo_panda_tray_carry"]["commands"][:2]),
        "",
        *lines,
        "",
        f"The demonstration expert (the scripted one) succeeds in "
        f"{100 * expert['task_success_rate']:.1f}% of the T episodes. Hardware: "
        f"{tcl_demo_hardware('tcl_demo_panda_tray_carry')}.",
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


def custom_scenarios_block() -> list[str]:
    """TCL's transfer to the scenarios of ``benchmarks/custom_scenarios.py``, per seed."""
    folder = RESULTS / "custom_scenarios"
    record = _load(folder / "record.json")
    rows = read_jsonl(folder / "results.jsonl")
    table = [
        "| env | scenario | seeds | task success % (per seed) | violating steps % (per seed) |",
        "|---|---|---|---|---|",
    ]
    for env_id in sorted({r["env_id"] for r in rows}):
        runs = sorted((r for r in rows if r["env_id"] == env_id), key=lambda r: r["seed"])
        for name in runs[0]["scenarios"]:
            success = [r["scenarios"][name]["task_success_rate"] for r in runs]
            violation = [r["scenarios"][name]["violation_rate"] for r in runs]
            table.append(
                f"| {short_env(env_id)} | {name} | {len(runs)} | {Stat.of(success).text()} "
                f"({', '.join(f'{100 * v:.0f}' for v in success)}) | "
                f"{Stat.of(violation).text(digits=2)} "
                f"({', '.join(f'{100 * v:.2f}' for v in violation)}) |"
            )
    job = rows[0]
    return [
        "## TCL on user-made scenarios",
        "",
        f"TCL learns each env's constraint from its 32 shipped demonstrations "
        f"({job['tcl_steps']:,} env steps), and SACLag transfers it ({job['steps']:,} steps, "
        "the relabelled demonstrations in a quarter of each minibatch) to two scenarios per "
        "env that are not in the env's registered list: a hammer and a cup carried between "
        "random start and goal, a Gaussian bump and a tilted sine wall, a Gaussian mound and "
        "a tilted ripple surface (`docs/environments/custom_scenarios.md` shows how each is "
        f"passed). {job['episodes']} evaluation episodes per scenario, scored with the true "
        "cost; mean ± sample standard deviation over seeds.",
        "",
        *_commands(FOLDERS["custom_scenarios"]["commands"]),
        "",
        *table,
        "",
        f"Hardware: {record['cpu']} (family {record['cpu_signature'].get('family')}, model "
        f"{record['cpu_signature'].get('model')}), 2 worker processes, one torch thread each; "
        f"commit {record['commit']} (seed 2: commit 74883a6, the same library "
        "code).",
        "",
    ]


def sample_efficiency_block() -> list[str]:
    folder = RESULTS / "sample_efficiency"
    record = _load(folder / "record.json")
    rows = read_jsonl(folder / "curves.jsonl")
    summary = summarise_curves(label_scenario_subsets(rows))
    learners = sorted({r["learner"] for r in rows})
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
    scenarios: dict[str, set[str]] = {r["env_id"]: set() for r in rows}
    for r in rows:
        scenarios[r["env_id"]].add(r["scenario"])
    return [
        "## Sample efficiency of the constrained learner",
        "",
        f"{', '.join(learners)} trained on each env's **true** cost (the upper bound of any "
        "learned constraint; SACLag-SB3 is SACLag with SB3's own actor, critics and Adam, "
        "the same functions as SACLag's lean modules; TQCLag and CrossQLag keep their "
        "algorithms' other defaults; the -PID10 variants multiply the transfer's PID gains "
        "by 10: kp 10, ki 1e-3; SACLag-UTD2 takes two gradient steps per env step) in its "
        "test scenarios ("
        + "; ".join(f"{short_env(e)}: {', '.join(sorted(n))}" for e, n in scenarios.items())
        + "), with the transfer's settings: [64, 64] networks, batch 256, per-step cost "
        "limit 0, the PID multiplier, the shipped demonstrations in a quarter of each "
        "minibatch. Every 5,000 env steps: 100 evaluation episodes per scenario. Each cell: "
        "task success in % (the range over seeds) / violating steps in %, the mean over "
        "seeds of each seed's mean over the env's scenarios. A learner run on only some of an "
        "env's scenarios is named with them, next to SACLag over the same ones.",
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
        *panda_demo_block(),
        *custom_scenarios_block(),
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
            f"Hardware and code: {tcl_demo_hardware()}.",
            "",
            "`tcl_demo_seedS.json` is the `metrics.json` that `tcl demo --seed S` writes; "
            "`record.json` the commit and hardware.",
        ]
    elif name == "tcl_demo_panda_tray_carry":
        lines += [
            f"Hardware and code: {tcl_demo_hardware(name)}.",
            "",
            "`SCENARIO_seedS.json` is the `metrics.json` that `tcl demo --env "
            "TCL/PandaTrayCarry-v0 --scenario SCENARIO --seed S` writes; `record.json` the "
            "commit, hardware and each run's wall-clock.",
        ]
    elif name in ("custom_scenarios", "sample_efficiency"):
        record = _load(folder / "record.json")
        signature = record["cpu_signature"]
        files = {
            "custom_scenarios": "`results.jsonl` holds one record per (env, seed): the "
            "metrics of each scenario",
            "sample_efficiency": "`curves.jsonl` holds one record per (learner, env, "
            "scenario, seed) with its learning curve",
        }[name]
        lines += [
            f"Code: commit {record['commit']}.",
            "",
            f"Hardware: {record['cpu']} (family {signature.get('family')}, model "
            f"{signature.get('model')}, torch {signature.get('torch_capability')}); 2 worker "
            "processes, one torch thread each.",
            "",
            f"{files}; `record.json` the command, commit and hardware.",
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
