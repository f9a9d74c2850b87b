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
from tcl_sb3.common.reward_nets import ACTIVATIONS
from tcl_sb3.common.safe_load import NpzArchive, json_int_list, mlp_parameter_shapes

#: File of the shipped demonstrator's actor, in the demonstrations' folder.
EXPERT_FILE = "expert_policy.npz"
_FORMAT = "tcl_sb3.policy_weights/1"

#: The activations a policy-weights file may name (by class name), the same allow-list as
#: the reward nets' :data:`~tcl_sb3.common.reward_nets.ACTIVATIONS`. A name is looked up here,
#: never on ``torch.nn``: a file cannot make the loader build an arbitrary module.
POLICY_ACTIVATIONS: dict[str, type[th.nn.Module]] = {
    cls.__name__: cls for cls in ACTIVATIONS.values()
}


def save_policy_weights(model: Any, path: str | os.PathLike[str]) -> Path:
    """Write the actor of a SAC / SACLag model as plain arrays plus JSON (atomically).

    Args:
        model: A trained SB3 ``SAC`` or :class:`~tcl_sb3.sac_lag.SACLag` with an MLP policy.
        path: The ``.npz`` file to write.

    Returns:
        The path.

    Raises:
        ValueError: If the model has no SAC actor with a ``net_arch``, or its activation is
            not one of :data:`POLICY_ACTIVATIONS`.
    """
    actor = getattr(model, "actor", None)
    net_arch = getattr(actor, "net_arch", None)
    if actor is None or net_arch is None:
        raise ValueError(
            f"save_policy_weights needs a SAC or SACLag model with an MLP actor, got "
            f"{type(model).__name__}."
        )
    activation = actor.activation_fn.__name__
    if POLICY_ACTIVATIONS.get(activation) is not actor.activation_fn:
        raise ValueError(
            f"The actor's activation {activation} cannot be stored; policy weights name one "
            f"of {sorted(POLICY_ACTIVATIONS)}."
        )
    metadata = {
        "format": _FORMAT,
        "algorithm": type(model).__name__,
        "net_arch": [int(n) for n in net_arch],
        "activation_fn": activation,
        "observation_shape": list(model.observation_space.shape),
        "action_shape": list(model.action_space.shape),
    }
    arrays = {
        f"actor/{name}": tensor.detach().cpu().numpy()
        for name, tensor in actor.state_dict().items()
    }
    arrays["metadata"] = np.array(json.dumps(metadata))
    return write_npz_atomic(Path(path), arrays)


def _actor_shapes(obs_dim: int, action_dim: int, net_arch: list[int]) -> dict[str, tuple[int, ...]]:
    """The ``state_dict`` shapes of SB3's SAC actor for these sizes, within the net caps.

    SB3's ``Actor``: ``latent_pi`` (Linear layers 0, 2, ... of ``net_arch``), then the
    ``mu`` and ``log_std`` heads on the last latent layer.
    """
    layers = mlp_parameter_shapes(obs_dim, net_arch, action_dim, what="The actor's net_arch")
    shapes: dict[str, tuple[int, ...]] = {}
    for k, (weight, bias) in enumerate(layers[:-1]):
        shapes[f"latent_pi.{2 * k}.weight"] = weight
        shapes[f"latent_pi.{2 * k}.bias"] = bias
    head_weight, head_bias = layers[-1]
    for head in ("mu", "log_std"):
        shapes[f"{head}.weight"] = head_weight
        shapes[f"{head}.bias"] = head_bias
    return shapes


def load_policy_weights(path: str | os.PathLike[str], env: gym.Env[Any, Any]) -> Any:
    """A :class:`~tcl_sb3.sac_lag.SACLag` whose actor carries the saved weights.

    The model is built for ``env`` with the saved network shape and its actor's weights are
    replaced; use it for ``predict`` (its critics are untrained). The file is read through
    :class:`tcl_sb3.common.safe_load.NpzArchive` (no pickle: it cannot execute code), and
    before anything is built its activation must be one of :data:`POLICY_ACTIVATIONS`, its
    ``net_arch`` within the caps of :mod:`tcl_sb3.common.safe_load` (the model builds the
    actor and eight critic heads of that shape), and the stored weights' shapes those of
    the actor.

    Args:
        path: A file written by :func:`save_policy_weights`.
        env: An env with the observation and action shapes the actor was trained on.

    Returns:
        The model.

    Raises:
        ValueError: On a file that is not such an archive, is over a cap, names another
            activation, or holds shapes that do not match the env or the actor.
    """
    from tcl_sb3.sac_lag import SACLag

    what = f"{str(path)!r} is not a policy-weights file written by save_policy_weights"
    with NpzArchive(path, what=what) as archive:
        metadata = archive.json("metadata")
        if not isinstance(metadata, dict) or metadata.get("format") != _FORMAT:
            found = metadata.get("format") if isinstance(metadata, dict) else None
            raise ValueError(f"{path} has format {found!r}, expected {_FORMAT!r}.")
        try:
            obs_shape = json_int_list(
                metadata.get("observation_shape"), name="observation_shape", minimum=1
            )
            act_shape = json_int_list(metadata.get("action_shape"), name="action_shape", minimum=1)
            net_arch = json_int_list(metadata.get("net_arch"), name="net_arch", minimum=1)
        except ValueError as error:
            raise archive.error(str(error)) from None
        shapes = (list(env.observation_space.shape or ()), list(env.action_space.shape or ()))
        if shapes != (obs_shape, act_shape):
            raise ValueError(
                f"{path} holds an actor for observations {obs_shape} and actions {act_shape}; "
                f"the env has {shapes[0]} and {shapes[1]}."
            )
        activation = POLICY_ACTIVATIONS.get(str(metadata.get("activation_fn")))
        if activation is None:
            raise ValueError(
                f"Unknown activation {metadata.get('activation_fn')!r} in {path}; policy "
                f"weights name one of {sorted(POLICY_ACTIVATIONS)}."
            )
        if len(obs_shape) != 1 or len(act_shape) != 1:
            raise archive.error(
                f"observations {obs_shape} and actions {act_shape} are not flat vectors"
            )
        try:
            expected = _actor_shapes(obs_shape[0], act_shape[0], net_arch)
        except ValueError as error:
            raise archive.error(str(error)) from None
        archive.check_shapes(expected, prefix="actor/")
        stray = [
            key for key in archive.headers if key != "metadata" and not key.startswith("actor/")
        ]
        if stray:
            raise archive.error(f"unexpected entries {stray}")
        weights = {key: th.as_tensor(archive.array(f"actor/{key}")) for key in expected}
    model = SACLag(
        "MlpPolicy",
        env,
        cost_limit=None,
        learning_starts=0,
        buffer_size=1,
        policy_kwargs={"net_arch": net_arch, "activation_fn": activation},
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


__all__ = [
    "EXPERT_FILE",
    "POLICY_ACTIVATIONS",
    "demonstration_expert",
    "load_policy_weights",
    "save_policy_weights",
]
