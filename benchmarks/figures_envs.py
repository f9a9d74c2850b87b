"""Render the environment pictures used by the README and docs (docs/img/*.png).

For each 2D env: a frame of the scripted expert mid-episode in the demonstration scenario
and in a novel scenario, and one of the greedy policy while it violates the constraint.

Usage::

    python benchmarks/figures_envs.py --out docs/img
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import tcl_gym  # noqa: F401
from tcl_gym.experts import make_expert, make_greedy

PANELS = {
    "TCL/TrayCarry-v0": ("tray_carry", {}, {"object": "T", "start_goal": "random"}),
    "TCL/WallFollow-v0": ("wall_follow", {}, {"wall": "sinusoidal"}),
    "TCL/Wipe-v0": ("wipe", {}, {"surface": "sinusoidal"}),
}


def frame(env_id: str, kwargs: dict[str, Any], maker: Any, seed: int, stop: str) -> Any:
    """Run ``maker``'s policy; return the frame at step 35 or at the first violation."""
    env = gym.make(env_id, render_mode="rgb_array", **kwargs)
    policy = maker(env)
    obs, _ = env.reset(seed=seed)
    state: Any = None
    start = True
    picture = env.render()
    for t in range(100):
        act, state = policy.predict(obs, state, episode_start=np.array([start]))
        start = False
        obs, _, term, trunc, info = env.step(act)
        picture = env.render()
        if (stop == "violation" and info["cost"] > 0 and t > 2) or (stop == "mid" and t == 35):
            break
        if term or trunc:
            break
    env.close()
    return picture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="docs/img")
    args = parser.parse_args()
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(3, 3, figsize=(13, 7.5))
    for row, (env_id, (name, demo_kwargs, novel_kwargs)) in enumerate(PANELS.items()):
        panels = [
            ("expert, demonstration scenario", frame(env_id, demo_kwargs, make_expert, 1, "mid")),
            ("expert, novel scenario", frame(env_id, novel_kwargs, make_expert, 2, "mid")),
            ("greedy, violating", frame(env_id, novel_kwargs, make_greedy, 2, "violation")),
        ]
        plt.imsave(out / f"{name}.png", np.concatenate([p for _, p in panels[:2]], axis=1))
        for col, (title, picture) in enumerate(panels):
            axes[row][col].imshow(picture)
            axes[row][col].set_title(f"{env_id.split('/')[1]}: {title}", fontsize=9)
            axes[row][col].axis("off")
    fig.tight_layout()
    fig.savefig(out / "envs.png", dpi=90)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
