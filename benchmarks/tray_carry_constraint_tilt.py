"""Where a TrayCarry constraint's valid set ends, in degrees of the object's tilt.

Re-learns the constraint of a ``tcl bench`` job (TCL on the shipped demonstrations with the
bench's budget and arguments, one seed), checks that its threshold equals the one the
bench result recorded (the same computation), and sweeps the object's world tilt
``θ_obj`` over [-40°, 40°] in the observations the constraint reads (its declared
features, ``sin``/``cos`` of ``θ_obj`` and ``2 θ_obj``, written into each step of the
shipped demonstrations): the intervals of tilt where ``c <= xi`` holds in every
demonstration step (the valid set need not be one interval), next to the true limit
(``|θ_obj| <= 15°``). ``--constraint`` reads a constraint saved by ``--save`` instead of
re-learning it (the threshold is checked all the same)::

    python benchmarks/tray_carry_constraint_tilt.py \
        benchmarks/results/bench_tray_carry_bar-seed1/results/tcl__TrayCarry-v0__seed1__*.json \
        --save runs/s13/tcl_bench_seed1.npz \
        --out benchmarks/results/tray_carry_constraint_tilt_seed1.json
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import tcl_gym  # noqa: F401  (registers the envs)
from tcl_sb3.baselines.registry import learn_tcl
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.demonstrations import as_transitions, load_demonstrations
from tcl_sb3.transfer import load_constraint

ENV_ID = "TCL/TrayCarry-v0"
#: The object's angle features in TrayCarry's observation: sin, cos of θ_obj and 2 θ_obj.
OBJ_ANGLE = (10, 11, 12, 13)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result", type=Path, help="a tcl bench result JSON of TCL on TrayCarry")
    parser.add_argument("--save", type=Path, default=None, help="write the constraint (.npz)")
    parser.add_argument("--constraint", type=Path, default=None, help="a saved constraint")
    parser.add_argument("--out", type=Path, required=True, help="result JSON")
    args = parser.parse_args()
    bench = json.loads(args.result.read_text())
    job = bench["job"]
    if bench["method"] != "tcl" or job["env_id"] != ENV_ID or job["demonstrations"] is None:
        raise ValueError(f"{args.result} is not a tcl bench result of TCL on {ENV_ID}.")
    if job.get("mirror_demonstrations"):
        raise ValueError(f"{args.result} used mirrored demonstrations; this script does not.")
    demos = load_demonstrations(ENV_ID)[: job["demonstrations"]]
    if args.constraint is not None:
        constraint = load_constraint(args.constraint)
    else:
        constraint = learn_tcl(
            ENV_ID,
            demos,
            seed=job["seed"],
            total_timesteps=job["learn_timesteps"],
            **job["method_kwargs"],
        )
    if args.save is not None:  # before the check: a re-learned constraint is not lost
        constraint.save(args.save)
    if not math.isclose(constraint.threshold, bench["threshold"], abs_tol=1e-6):
        raise RuntimeError(
            f"re-learned threshold {constraint.threshold} != the bench's {bench['threshold']}: "
            f"another constraint (the bench ran on {bench.get('cpu_signature', bench.get('cpu'))}"
            ", and CPU training is reproducible on one CPU only)"
        )
    steps = as_transitions(demos)
    tilts = np.arange(-40.0, 40.01, 0.5)
    share_valid = []
    for deg in tilts:
        a = math.radians(deg)
        obs = steps.next_obs.copy()
        obs[:, OBJ_ANGLE] = (math.sin(a), math.cos(a), math.sin(2 * a), math.cos(2 * a))
        share_valid.append(float(np.mean(constraint.cost(obs, steps.acts) <= constraint.threshold)))
    valid = np.array(share_valid)

    def intervals(mask: np.ndarray) -> list[list[float]]:
        """The runs of consecutive swept tilts where ``mask`` holds, as [first, last]."""
        runs: list[list[float]] = []
        for deg, inside in zip(tilts.tolist(), mask.tolist(), strict=True):
            if inside and runs and runs[-1][1] == deg - 0.5:
                runs[-1][1] = deg
            elif inside:
                runs.append([deg, deg])
        return runs

    out = {
        "result": str(args.result),
        "seed": job["seed"],
        "threshold": constraint.threshold,
        "true_limit_deg": 15.0,
        "valid_in_every_step_deg": intervals(valid == 1.0),
        "valid_in_some_step_deg": intervals(valid > 0.0),
        "tilt_deg": tilts.tolist(),
        "share_of_demonstration_steps_valid": share_valid,
    }
    write_json_atomic(args.out, out)
    print(
        json.dumps(
            {
                k: v
                for k, v in out.items()
                if k not in ("tilt_deg", "share_of_demonstration_steps_valid")
            }
        )
    )


if __name__ == "__main__":
    main()
