"""Constrained Gymnasium environments of the TCL paper.

Importing :mod:`tcl_gym` registers the environments::

    import gymnasium as gym
    import tcl_gym  # noqa: F401

    env = gym.make("TCL/TrayCarry-v0", object="T", start_goal="random")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    info["cost"], info["is_success"], info["goal_reached"]
"""

from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator, register

__version__ = "0.1.0"

#: Episode length T of the paper's 2D tasks.
EPISODE_STEPS = 100

#: The registered 2D environment ids, in the paper's order.
ENV_IDS_2D = ("TCL/TrayCarry-v0", "TCL/WallFollow-v0", "TCL/Wipe-v0")

#: The registered Franka Panda (MuJoCo) environment ids; they need the ``mujoco`` extra,
#: ``pip install "tcl-rl[mujoco]"``, and import MuJoCo only when made.
ENV_IDS_PANDA = ("TCL/PandaTrayCarry-v0", "TCL/PandaWallFollow-v0")

register(
    id="TCL/TrayCarry-v0",
    entry_point="tcl_gym.envs.tray_carry:TrayCarryEnv",
    max_episode_steps=EPISODE_STEPS,
)
register(
    id="TCL/WallFollow-v0",
    entry_point="tcl_gym.envs.wall_follow:WallFollowEnv",
    max_episode_steps=EPISODE_STEPS,
)
register(
    id="TCL/Wipe-v0",
    entry_point="tcl_gym.envs.wipe:WipeEnv",
    max_episode_steps=EPISODE_STEPS,
)

register(
    id="TCL/PandaTrayCarry-v0",
    entry_point="tcl_gym.envs.panda.tray_carry:PandaTrayCarryEnv",
    max_episode_steps=EPISODE_STEPS,
)
register(
    id="TCL/PandaWallFollow-v0",
    entry_point="tcl_gym.envs.panda.wall_follow:PandaWallFollowEnv",
    max_episode_steps=EPISODE_STEPS,
)


def env_class(env_id: str) -> Any:
    """The class registered under an env id, without making an env.

    Args:
        env_id: A registered id, e.g. ``"TCL/TrayCarry-v0"``.

    Returns:
        The entry point (for ``tcl_gym``'s ids, the env class: its ``scenarios``,
        ``mirror_observation_signs`` and other class attributes).

    Raises:
        ValueError: If the id is not registered.
    """
    try:
        entry = gym.spec(env_id).entry_point
    except gym.error.Error:
        raise ValueError(
            f"Unknown env id {env_id!r}; tcl_gym registers {[*ENV_IDS_2D, *ENV_IDS_PANDA]}."
        ) from None
    return load_env_creator(entry) if isinstance(entry, str) else entry


__all__ = ["ENV_IDS_2D", "ENV_IDS_PANDA", "EPISODE_STEPS", "__version__", "env_class"]
