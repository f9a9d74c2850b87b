"""Learn the TCL/WallFollow-v0 constraint from demonstrations, transfer it, evaluate it.

1. TCL learns a total reward from the 32 shipped demonstrations and splits it into a task
   reward over the task features and a residual: the learned constraint c = -r_c.
2. SACLag trains a new policy in a scenario the demonstrations never showed
   (a random sinusoidal wall (the paper's test family)), with the env's task reward and c <= xi.
3. The paper's metrics, with the ground-truth cost.

Run: python examples/wall_follow.py --tcl-steps 20000 --transfer-steps 30000
"""

import argparse

import gymnasium as gym
import torch

import tcl_gym  # noqa: F401  (registers the TCL/ envs)
from tcl_sb3.evaluation import evaluate
from tcl_sb3.tcl import TCL
from tcl_sb3.transfer import transfer

ENV_ID = "TCL/WallFollow-v0"
NOVEL_SCENARIO = {"wall": "sinusoidal"}

parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
parser.add_argument("--tcl-steps", type=int, default=20_000)
parser.add_argument("--transfer-steps", type=int, default=30_000)
parser.add_argument("--episodes", type=int, default=100)
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--out", default="runs/example_wall_follow")
args = parser.parse_args()
torch.set_num_threads(1)

# 1. Constraint learning from the shipped demonstrations (no demonstrations= argument).
tcl = TCL("MlpPolicy", gym.make(ENV_ID), seed=args.seed, device="cpu")
tcl.learn(args.tcl_steps)
constraint = tcl.constraint
constraint.save(f"{args.out}/constraint.npz")
print(f"learned constraint: threshold xi = {constraint.threshold:.3f}")

# 2. Transfer: constrained RL in the novel scenario with the learned constraint.
policy = transfer(
    constraint, ENV_ID, NOVEL_SCENARIO, total_timesteps=args.transfer_steps, seed=args.seed
)

# 3. Evaluation with the ground-truth cost.
metrics = evaluate(policy, ENV_ID, env_kwargs=NOVEL_SCENARIO, n_episodes=args.episodes)
print(
    f"{ENV_ID} {NOVEL_SCENARIO}: success {metrics.task_success_rate:.1%}, "
    f"goal {metrics.goal_completion_rate:.1%}, violation {metrics.violation_rate:.2%}"
)
