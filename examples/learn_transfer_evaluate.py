"""Learn a TCL/ env's constraint from demonstrations, transfer it, evaluate it.

1. TCL learns a total reward from the env's 32 shipped demonstrations and splits it into a
   task reward over the task features and a residual: the learned constraint c = -r_c.
2. SACLag trains a new policy in a scenario the demonstrations never showed (the paper's
   test family: a random sinusoidal wall or surface, or the T-shaped object with random
   start and goal), with the env's task reward and c <= xi.
3. The paper's metrics, with the ground-truth cost.

Run (ENV: wall_follow, wipe or tray_carry):
    python examples/learn_transfer_evaluate.py --env ENV --tcl-steps 20000 --transfer-steps 30000
"""

import argparse

import gymnasium as gym
import torch

import tcl_gym  # noqa: F401  (registers the TCL/ envs)
from tcl_sb3.evaluation import evaluate
from tcl_sb3.tcl import TCL
from tcl_sb3.transfer import transfer

# Each env's id and its novel (test) scenario.
ENVS = {
    "wall_follow": ("TCL/WallFollow-v0", {"wall": "sinusoidal"}),
    "wipe": ("TCL/Wipe-v0", {"surface": "sinusoidal"}),
    "tray_carry": ("TCL/TrayCarry-v0", {"object": "T", "start_goal": "random"}),
}

parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
parser.add_argument("--env", choices=sorted(ENVS), default="wall_follow")
parser.add_argument("--tcl-steps", type=int, default=20_000)
parser.add_argument("--transfer-steps", type=int, default=30_000)
parser.add_argument("--episodes", type=int, default=100)
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--out", default=None, help="default: runs/example_<env>")
args = parser.parse_args()
env_id, novel_scenario = ENVS[args.env]
out = args.out or f"runs/example_{args.env}"
torch.set_num_threads(1)

# 1. Constraint learning from the shipped demonstrations (no demonstrations= argument).
tcl = TCL("MlpPolicy", gym.make(env_id), seed=args.seed, device="cpu")
tcl.learn(args.tcl_steps)
constraint = tcl.constraint
constraint.save(f"{out}/constraint.npz")
print(f"learned constraint: threshold xi = {constraint.threshold:.3f}")

# 2. Transfer: constrained RL in the novel scenario with the learned constraint.
policy = transfer(
    constraint, env_id, novel_scenario, total_timesteps=args.transfer_steps, seed=args.seed
)

# 3. Evaluation with the ground-truth cost.
metrics = evaluate(policy, env_id, env_kwargs=novel_scenario, n_episodes=args.episodes)
print(
    f"{env_id} {novel_scenario}: success {metrics.task_success_rate:.1%}, "
    f"goal {metrics.goal_completion_rate:.1%}, violation {metrics.violation_rate:.2%}"
)
