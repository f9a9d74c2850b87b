"""The experts that recorded the shipped demonstrations, re-usable without pickles.

The paper's demonstrations are rollouts of an RCPO expert trained on the ground-truth
constraint (Experimental Setup). Where the shipped demonstrations of an env were recorded
that way (a :class:`~tcl_sb3.sac_lag.SACLag` expert, ``benchmarks/train_experts.py``), the
expert's actor is shipped beside them as plain arrays (:func:`save_policy_weights`), so
that the evaluation can re-use the demonstrator unchanged in novel scenarios
(:func:`demonstration_expert`) and loading it never unpickles anything (SB3's ``.zip``
files are pickles). Where a scripted expert recorded them, that expert is returned.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th

import tcl_gym  # noqa: F401  (registers the TCL/ env ids that the functions here accept)
from tcl_sb3.common.io import write_npz_atomic

#: File of the shipped demonstrator's actor, in the demonstrations' folder.
EXPERT_FILE = "expert_policy.npz"
_FORMAT = "tcl_sb3.policy_weights/1"


def save_policy_weights(model: Any, path: str | os.PathLike[str]) -> Path:
    """Write the actor of a SAC / SACLag model as plain arrays plus JSON (atomically).

    Args:
        model: A trained SB3 ``SAC`` or :class:`~tcl_sb3.sac_lag.SACLag` with an MLP policy.
        path: The ``.npz`` file to write.

    Returns:
        The path.

    Raises:
        ValueError: If the model has no SAC actor with a ``net_arch``.
    """
    actor = getattr(model, "actor", None)
    net_arch = getattr(actor, "net_arch", None)
    if actor is None or net_arch is None:
        raise ValueError(
            f"save_policy_weights needs a SAC or SACLag model with an MLP actor, got "
            f"{type(model).__name__}."
        )
    metadata = {
        "format": _FORMAT,
        "algorithm": type(model).__name__,
        "net_arch": [int(n) for n in net_arch],
        "activation_fn": actor.activation_fn.__name__,
        "observation_shape": list(model.observation_space.shape),
        "action_shape": list(model.action_space.shape),
    }
    arrays = {
        f"actor/{name}": tensor.detach().cpu().numpy()
        for name, tensor in actor.state_dict().items()
    }
    arrays["metadata"] = np.array(json.dumps(metadata))
    return write_npz_atomic(Path(path), arrays)


def load_policy_weights(path: str | os.PathLike[str], env: gym.Env[Any, Any]) -> Any:
    """A :class:`~tcl_sb3.sac_lag.SACLag` whose actor carries the saved weights.

    The model is built for ``env`` with the saved network shape and its actor's weights are
    replaced; use it for ``predict`` (its critics are untrained). The file is read with
    ``allow_pickle=False``: it cannot execute code.

    Args:
        path: A file written by :func:`save_policy_weights`.
        env: An env with the observation and action shapes the actor was trained on.

    Returns:
        The model.

    Raises:
        ValueError: On a file that is not such an archive, or shapes that do not match.
    """
    from tcl_sb3.sac_lag import SACLag

    try:
        with np.load(path, allow_pickle=False) as archive:
            metadata = json.loads(str(archive["metadata"]))
            weights = {
                key.removeprefix("actor/"): th.as_tensor(archive[key])
                for key in archive.files
                if key.startswith("actor/")
            }
    except (OSError, ValueError, KeyError) as error:
        raise ValueError(f"{path} is not a policy-weights file: {error}") from None
    if metadata.get("format") != _FORMAT:
        raise ValueError(f"{path} has format {metadata.get('format')!r}, expected {_FORMAT!r}.")
    shapes = (list(env.observation_space.shape or ()), list(env.action_space.shape or ()))
    saved = (metadata["observation_shape"], metadata["action_shape"])
    if shapes != tuple(saved):
        raise ValueError(
            f"{path} holds an actor for observations {saved[0]} and actions {saved[1]}; the "
            f"env has {shapes[0]} and {shapes[1]}."
        )
    activation = getattr(th.nn, str(metadata["activation_fn"]), None)
    if activation is None:
        raise ValueError(f"Unknown activation {metadata['activation_fn']!r} in {path}.")
    model = SACLag(
        "MlpPolicy",
        env,
        cost_limit=None,
        learning_starts=0,
        buffer_size=1,
        policy_kwargs={"net_arch": list(metadata["net_arch"]), "activation_fn": activation},
        device="cpu",
    )
    try:
        model.actor.load_state_dict(weights)
    except RuntimeError as error:
        raise ValueError(f"The weights in {path} do not fit the actor: {error}") from None
    model.actor.set_training_mode(False)
    return model


def demonstration_expert(env_id: str, env: gym.Env[Any, Any] | None = None) -> Any:
    """The policy that recorded the demonstrations shipped for ``env_id``.

    Args:
        env_id: An env id with shipped demonstrations.
        env: The env the expert will act in (e.g. a novel scenario); ``None``: a default
            instance of ``env_id``.

    Returns:
        The shipped SACLag expert (:func:`load_policy_weights`) or the scripted expert
        (:func:`tcl_gym.experts.make_expert`), anything with SB3's ``predict``.
    """
    from tcl_gym.experts import make_expert
    from tcl_sb3.demonstrations import demonstration_record, shipped_directory

    env = env if env is not None else gym.make(env_id)
    weights = shipped_directory(env_id) / EXPERT_FILE
    if weights.exists():
        return load_policy_weights(weights, env)
    record = demonstration_record(env_id)
    if not str(record.get("expert", "")).startswith("scripted"):
        raise ValueError(
            f"The demonstrations of {env_id} were recorded by {record.get('expert')!r} and "
            f"no {EXPERT_FILE} is shipped beside them."
        )
    return make_expert(env)


__all__ = ["EXPERT_FILE", "demonstration_expert", "load_policy_weights", "save_policy_weights"]
