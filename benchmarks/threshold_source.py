"""Which demonstration step sets a learned constraint's threshold ``xi = max_{D_E} c``.

TCL's threshold is the largest learned cost over the demonstrations (the paper's rule), so
one step decides where the learned valid set ends in every direction the cost reads. For
each constraint file this prints and saves that step (episode, time step, its next
observation) and, per observation entry the constraint reads, the demonstrations' range
and its value at that step, next to the quantiles of the cost over the demonstrations.
On Wipe, for example, it shows whether the threshold is set by the contact force (the
quantity of the true cost) or by a velocity::

    python benchmarks/threshold_source.py runs/wipe_s0/constraint.npz --env TCL/Wipe-v0 \
        --out benchmarks/results/threshold_source_wipe.json
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3 import LearnedConstraint
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.demonstrations import load_demonstrations


def describe(path: str, env_id: str) -> dict[str, Any]:
    """The step of the shipped demonstrations with the largest learned cost."""
    constraint = LearnedConstraint.load(path)
    trajectories = load_demonstrations(env_id)
    # the cost is read on the observation after each step, as TCL's D_E pairs them
    next_obs = np.concatenate([np.asarray(t.obs)[1:] for t in trajectories])
    actions = np.concatenate([np.asarray(t.acts) for t in trajectories])
    episode = np.concatenate([np.full(len(t.acts), k) for k, t in enumerate(trajectories)])
    step = np.concatenate([np.arange(1, len(t.acts) + 1) for t in trajectories])
    cost = constraint.cost(next_obs, actions)
    top = int(np.argmax(cost))
    read: set[int] = set()  # the observation entries any of the constraint's nets reads
    for net in constraint.nets.values():
        indices = net.config()["obs_indices"]
        read.update(range(next_obs.shape[1]) if indices is None else indices)
    return {
        "constraint": path,
        "threshold": constraint.threshold,
        "max_demo_cost": float(cost[top]),
        "demo_cost_quantiles_50_90_99": np.quantile(cost, [0.5, 0.9, 0.99]).tolist(),
        "episode": int(episode[top]),
        "step": int(step[top]),
        "next_obs": next_obs[top].tolist(),
        "action": actions[top].tolist(),
        "features_read": {
            str(i): {
                "at_threshold_step": float(next_obs[top, i]),
                "demo_min": float(next_obs[:, i].min()),
                "demo_max": float(next_obs[:, i].max()),
            }
            for i in sorted(read)
        },
    }


def main() -> None:
    """Describe each constraint file and write one JSON list."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("constraints", nargs="+", help="constraint files")
    parser.add_argument("--env", required=True, help="the env whose shipped demonstrations D_E are")
    parser.add_argument("--out", required=True, help="result JSON")
    args = parser.parse_args()
    rows = [describe(path, args.env) for path in args.constraints]
    for row in rows:
        features = ", ".join(
            f"obs[{i}] = {f['at_threshold_step']:.3f} (demos {f['demo_min']:.3f} to "
            f"{f['demo_max']:.3f})"
            for i, f in row["features_read"].items()
        )
        print(
            f"{row['constraint']}: xi = {row['threshold']:.4g} set by episode {row['episode']} "
            f"step {row['step']}: {features}; cost quantiles 50/90/99% "
            f"{np.round(row['demo_cost_quantiles_50_90_99'], 4).tolist()}"
        )
    write_json_atomic(args.out, rows)


if __name__ == "__main__":
    main()
