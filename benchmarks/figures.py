r"""The docs' pictures of the environments, and a saved constraint drawn against its variable.

::

    python benchmarks/figures.py envs --out docs/img
    MUJOCO_GL=egl python benchmarks/figures.py panda --out docs/img
    python benchmarks/figures.py constraint runs/demo/constraint.npz --env TCL/Wipe-v0 \
        --env-kwargs '{"surface": "sinusoidal"}' --out docs/img/constraint.png

``envs``: for each 2D env, frames of the scripted expert mid-episode in the demonstration
scenario and in a novel one (``<env>.png``), and all nine panels with the greedy policy
while it violates (``envs.png``).

``panda``: four frames of one episode per row, offscreen MuJoCo rendering: the Panda tray
expert carrying the bar and the greedy policy toppling it (``panda_tray_carry.png``), the
2D WallFollow expert run unchanged along a sinusoidal wall and the greedy policy leaving
the band (``panda_wall_follow.png``).

``rollout``: one episode of a saved SACLag policy (e.g. ``tcl demo``'s
``transfer_policy.zip``) recorded with Gymnasium's ``RecordVideo`` (``<out>.mp4``; ``--gif`` also
writes ``<out>.gif``), and a still of frames along the episode side by side
(``<out>.png``); it prints the episode's task success and violating steps::

    MUJOCO_GL=egl python benchmarks/figures.py rollout runs/demo/transfer_policy.zip \
        --env TCL/PandaTrayCarry-v0 --env-kwargs '{"object": "T"}' --out docs/img/panda_t

``constraint``: ``tcl demo``'s figure (:func:`tcl_sb3.pipeline.plot_constraint`) for a
constraint file: the learned cost against the variable the true constraint reads, on
samples of the demonstration expert and of uniform random actions in a scenario (and of a
saved SACLag policy with ``--policy``); prints how the learned flags agree with the true
cost (:func:`tcl_sb3.pipeline.flag_agreement`).
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the envs)

DOCS_IMG = Path(__file__).resolve().parents[1] / "docs" / "img"

#: (picture name, demonstration scenario, novel scenario) of each 2D env.
PANELS: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {
    "TCL/TrayCarry-v0": ("tray_carry", {}, {"object": "T", "start_goal": "random"}),
    "TCL/WallFollow-v0": ("wall_follow", {}, {"wall": "sinusoidal"}),
    "TCL/Wipe-v0": ("wipe", {}, {"surface": "sinusoidal"}),
}


def frame(env_id: str, kwargs: dict[str, Any], maker: Any, seed: int, stop: str) -> Any:
    """Run ``maker``'s policy; the frame at step 35 (``"mid"``) or at the first violation."""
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


def envs(args: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tcl_gym.experts import make_expert, make_greedy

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


def strip(env_id: str, policy: Any, seed: int, frames_at: tuple[int, ...], **kwargs: Any) -> Any:
    """Frames of one episode at the given step numbers (0: after reset), side by side."""
    env = gym.make(env_id, render_mode="rgb_array", render_width=400, render_height=300, **kwargs)
    obs, _ = env.reset(seed=seed)
    memory: dict[str, Any] = {}
    frames: list[Any] = [env.render()] if 0 in frames_at else []
    for t in range(1, max(frames_at) + 1):
        obs, *_ = env.step(policy(obs, memory))
        if t in frames_at:
            frames.append(env.render())
    env.close()
    return np.concatenate(frames, axis=1)


def panda(args: argparse.Namespace) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render offscreen
    from PIL import Image

    from tcl_gym.experts import PandaTrayCarryExpert, TrayCarryGreedy
    from tcl_gym.experts.wall_follow import WallFollowExpert, WallFollowGreedy

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tray = gym.make("TCL/PandaTrayCarry-v0")
    rows = [
        strip("TCL/PandaTrayCarry-v0", PandaTrayCarryExpert(tray), 2, (0, 5, 10, 20)),
        strip("TCL/PandaTrayCarry-v0", TrayCarryGreedy(tray), 2, (0, 1, 2, 4)),
    ]
    Image.fromarray(np.concatenate(rows, axis=0)).save(out / "panda_tray_carry.png")
    source = gym.make("TCL/WallFollow-v0", band=(0.09, 0.11))
    rows = [
        strip("TCL/PandaWallFollow-v0", WallFollowExpert(source), 0, (0, 7, 14, 21)),
        strip("TCL/PandaWallFollow-v0", WallFollowGreedy(source), 0, (0, 4, 8, 12)),
    ]
    Image.fromarray(np.concatenate(rows, axis=0)).save(out / "panda_wall_follow.png")
    print(f"wrote {out / 'panda_tray_carry.png'} and {out / 'panda_wall_follow.png'}")


def constraint(args: argparse.Namespace) -> None:
    from tcl_sb3.experts import demonstration_expert
    from tcl_sb3.pipeline import constraint_samples, flag_agreement, plot_constraint
    from tcl_sb3.transfer import load_constraint

    env_kwargs = json.loads(args.env_kwargs)
    learned = load_constraint(args.constraint)
    policies: dict[str, Any] = {}
    if args.policy is not None:
        from tcl_sb3.sac_lag import SACLag

        policies["TCL transfer"] = SACLag.load(args.policy, device="cpu")
    policies["demonstration expert"] = demonstration_expert(
        args.env, gym.make(args.env, **env_kwargs)
    )
    policies["random actions"] = None
    samples = constraint_samples(
        learned, args.env, env_kwargs, policies, episodes=args.episodes, seed=args.seed
    )
    path = plot_constraint(samples, learned.threshold, args.env, list(policies), Path(args.out))
    print(json.dumps({"figure": str(path), "flags": flag_agreement(samples, learned.threshold)}))


def rollout(args: argparse.Namespace) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: render offscreen
    import tempfile

    from moviepy import VideoFileClip
    from PIL import Image

    from tcl_sb3.sac_lag import SACLag

    env_kwargs = json.loads(args.env_kwargs)
    if args.env.startswith("TCL/Panda"):
        env_kwargs.setdefault("render_width", args.width)
        env_kwargs.setdefault("render_height", args.height)
    policy = SACLag.load(args.policy, device="cpu")  # a file of ours: SB3's format pickles
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        videos = str(Path(tmp) / "videos")  # a new folder: RecordVideo warns on an old one
        env = gym.wrappers.RecordVideo(
            gym.make(args.env, render_mode="rgb_array", **env_kwargs),
            videos,
            episode_trigger=lambda episode: episode == 0,
            name_prefix=out.name,
            disable_logger=True,
        )
        obs, _ = env.reset(seed=args.seed)
        stills: list[Any] = []
        info: dict[str, Any] = {}
        costs, done, t = 0.0, False, 0
        while not done:
            if t in args.stills:
                stills.append(env.render())
            action, _ = policy.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            costs += float(info["cost"])
            done, t = terminated or truncated, t + 1
        stills.append(env.render())
        env.close()
        (mp4,) = Path(videos).glob("*.mp4")
        mp4.replace(out.with_suffix(".mp4"))
    files = [out.with_suffix(".mp4"), out.with_suffix(".png")]
    if args.gif:
        clip = VideoFileClip(str(files[0]))
        clip.write_gif(str(out.with_suffix(".gif")), fps=args.gif_fps, logger=None)
        clip.close()
        files.append(out.with_suffix(".gif"))
    Image.fromarray(np.concatenate(stills, axis=1)).save(out.with_suffix(".png"))
    print(
        json.dumps(
            {
                "files": [str(f) for f in files],
                "is_success": bool(info.get("is_success")),
                "violating_steps": costs / t,
            }
        )
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("envs", help="the 2D envs: expert and greedy frames")
    p.add_argument("--out", default=str(DOCS_IMG), help="folder (default: docs/img)")
    p.set_defaults(func=envs)
    p = sub.add_parser("panda", help="the Panda envs: frame strips (MuJoCo, offscreen)")
    p.add_argument("--out", default=str(DOCS_IMG), help="folder (default: docs/img)")
    p.set_defaults(func=panda)
    p = sub.add_parser("constraint", help="a saved constraint against its variable")
    p.add_argument("constraint", help="a constraint file (.npz)")
    p.add_argument("--env", required=True)
    p.add_argument("--env-kwargs", default="{}", help="the scenario, JSON")
    p.add_argument("--policy", default=None, help="a saved SACLag (.zip) to sample too")
    p.add_argument("--episodes", type=int, default=5, help="episodes per policy")
    p.add_argument("--seed", type=int, default=10_000, help="first reset seed")
    p.add_argument("--out", required=True, help="the PNG")
    p.set_defaults(func=constraint)
    p = sub.add_parser("rollout", help="a saved policy's episode: MP4 (RecordVideo) and a still")
    p.add_argument("policy", help="a saved SACLag (.zip)")
    p.add_argument("--env", required=True)
    p.add_argument("--env-kwargs", default="{}", help="the scenario, JSON")
    p.add_argument("--seed", type=int, default=10_000, help="reset seed of the episode")
    p.add_argument(
        "--stills", type=int, nargs="+", default=[0, 15, 30], help="steps of the still's frames"
    )
    p.add_argument("--width", type=int, default=320, help="Panda frame width (pixels)")
    p.add_argument("--height", type=int, default=240, help="Panda frame height (pixels)")
    p.add_argument("--gif", action="store_true", help="also write a GIF of the video")
    p.add_argument("--gif-fps", type=int, default=10, help="frames per second of the GIF")
    p.add_argument("--out", required=True, help="path without suffix")
    p.set_defaults(func=rollout)
    args = parser.parse_args(argv)
    args.func(args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
