"""Learned constraints and rewards: batched numpy use, and a file format that runs no code.

A :class:`LearnedFunction` is a signed sum of reward nets,
``f(obs, action) = offset + sum_k sign_k * net_k(obs, action)``, on the ``tcl_gym``
convention (``obs`` is the observation *returned by* the step, ``action`` the env action
that led to it; see :mod:`tcl_sb3.common.reward_nets`). Two kinds:

* :class:`LearnedConstraint`: a cost ``c(s, a)`` with its threshold ``xi``. TCL's is
  ``c = -r_c = r_p - r`` (the task reward minus the total reward, paper Sec.
  "Generalization of Learned Constraints") with ``xi = max_{(s,a) in D_E} c(s, a)``;
  baselines that learn a cost net directly use one term.
* :class:`LearnedReward`: a reward, e.g. TCL's task reward ``r_p``.

:class:`Constraint` is what the transfer step reads of any constraint: a learned one or
FC's :class:`~tcl_sb3.common.feature_constraint.FeatureConstraint`.

Both have a torch :meth:`~LearnedFunction.forward` on tensors (normalised actions, for
training code) and numpy methods (env actions, clipped to the action box as the envs do:
:meth:`LearnedConstraint.cost`, :meth:`LearnedReward.reward`, :meth:`~LearnedFunction.predict`).

Files are ``.npz`` archives of plain arrays (never unpickled): the weights and one JSON
``metadata`` string (kind, format version, each net's architecture, activation,
observation indices and sizes, the action box, the threshold). Loading needs neither the
env nor the training code. It reads through :class:`tcl_sb3.common.safe_load.NpzArchive`:
the archive's sizes, the JSON's length and depth, and each net's size are checked against
the caps of :mod:`tcl_sb3.common.safe_load`, and each net's parameter shapes against the
stored weights' headers, before any net is built or any weight read. A malformed or
oversized file (a pickle, a truncated archive, weights that do not match the
architecture, a net over the caps) raises ``ValueError``. Writes are atomic (a temporary
file in the same folder, then ``os.replace``).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, ClassVar, Protocol, TypeVar

import numpy as np
import torch as th
from torch import nn

from tcl_sb3.common.io import write_npz_atomic
from tcl_sb3.common.reward_nets import (
    RewardNet,
    reward_net_from_config,
    reward_net_parameter_shapes,
)
from tcl_sb3.common.safe_load import NpzArchive, json_finite

#: The ``format`` field of the metadata, and its version.
FILE_FORMAT = "tcl_sb3.learned_function"
FILE_VERSION = 1

_TERM_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

SelfLearnedFunction = TypeVar("SelfLearnedFunction", bound="LearnedFunction")


#: Which loader reads a file of each ``kind``, for the message when another one is asked to.
_LOADERS = {
    "constraint": "LearnedConstraint.load or tcl_sb3.transfer.load_constraint",
    "reward": "LearnedReward.load",
    "feature_constraint": "FeatureConstraint.load or tcl_sb3.transfer.load_constraint",
}


def file_metadata(
    kind: str, observation_dim: int, action_low: np.ndarray, action_high: np.ndarray
) -> dict[str, Any]:
    """The fields every constraint or reward file's metadata starts with.

    Args:
        kind: The file's kind (``"constraint"``, ``"reward"``, ``"feature_constraint"``).
        observation_dim: Size of an observation.
        action_low: Lower bound of the action box.
        action_high: Upper bound of the action box.

    Returns:
        ``format``, ``version``, ``kind``, the sizes and the action box.
    """
    return {
        "format": FILE_FORMAT,
        "version": FILE_VERSION,
        "kind": kind,
        "observation_dim": int(observation_dim),
        "action_dim": int(np.size(action_low)),
        "action_low": np.asarray(action_low).tolist(),
        "action_high": np.asarray(action_high).tolist(),
    }


@contextlib.contextmanager
def open_file(
    path: str | os.PathLike[str], kind: str, class_name: str
) -> Iterator[tuple[NpzArchive, dict[str, Any]]]:
    """An open constraint or reward file and its metadata, checked to be of ``kind``.

    Args:
        path: The file.
        kind: The kind the caller reads.
        class_name: The class reading it, for messages.

    Yields:
        The archive (read within :mod:`tcl_sb3.common.safe_load`'s caps; its ``error``
        names the file) and the metadata.

    Raises:
        FileNotFoundError: If there is no file.
        ValueError: On another format, version or kind (the message names the loader of
            the kind found).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"No {class_name} file at {str(path)!r}.")
    what = f"{str(path)!r} is not a {class_name} file written by {class_name}.save"
    with NpzArchive(path, what=what) as archive:
        metadata = archive.json("metadata")
        if not isinstance(metadata, dict) or metadata.get("format") != FILE_FORMAT:
            raise archive.error("unknown format")
        if metadata.get("version") != FILE_VERSION:
            raise ValueError(
                f"{what}: format version {metadata.get('version')!r}, this tcl_sb3 reads "
                f"version {FILE_VERSION}."
            )
        if metadata.get("kind") != kind:
            loader = _LOADERS.get(str(metadata.get("kind")), "LearnedFunction.load")
            raise ValueError(
                f"{str(path)!r} holds a {metadata.get('kind')!r}, not a {kind!r}; load it with "
                f"{loader}."
            )
        yield archive, metadata


class Constraint(Protocol):
    """What the transfer step reads of a learned constraint (duck-typed).

    :class:`LearnedConstraint` (TCL and the neural baselines) and
    :class:`~tcl_sb3.common.feature_constraint.FeatureConstraint` (FC) have it.
    """

    @property
    def threshold(self) -> float:
        """``xi``: ``c(s, a) <= xi`` is valid."""
        ...

    @property
    def observation_dim(self) -> int:
        """Size of the observations the cost reads."""
        ...

    @property
    def action_dim(self) -> int:
        """Size of the actions the cost reads."""
        ...

    def cost(self, obs: Any, actions: Any) -> Any:
        """The batched cost ``c(next_obs, env_actions)``."""
        ...


class LearnedFunction(nn.Module):
    """``offset + sum_k sign_k * net_k(obs, action)`` with numpy use and safe files.

    Args:
        terms: Name -> ``(sign, net)``; names are identifiers, all nets share the
            observation and action sizes.
        action_low: Lower bound of the env's action box (env units).
        action_high: Upper bound of the env's action box.
        offset: A constant added to the sum.
        description: Free text stored with the file (e.g. how it was learned).

    Raises:
        ValueError: On no terms, a bad name, nets of different sizes, a non-finite offset,
            or an action box that is not finite or does not match the nets' action size.
    """

    kind: ClassVar[str] = "function"

    def __init__(
        self,
        terms: Mapping[str, tuple[float, RewardNet]],
        *,
        action_low: Any,
        action_high: Any,
        offset: float = 0.0,
        description: str = "",
    ) -> None:
        super().__init__()
        if not terms:
            raise ValueError("A learned function needs at least one (sign, net) term.")
        nets = {}
        signs = {}
        for name, (sign, net) in terms.items():
            if not _TERM_NAME.match(name):
                raise ValueError(f"Term names must be identifiers, got {name!r}.")
            if not isinstance(net, RewardNet):
                raise ValueError(f"Term {name!r} must be a RewardNet, got {type(net).__name__}.")
            nets[name] = net
            signs[name] = float(sign)
        first = next(iter(nets.values()))
        self.observation_dim = first.observation_dim
        self.action_dim = first.action_dim
        for name, net in nets.items():
            if (net.observation_dim, net.action_dim) != (self.observation_dim, self.action_dim):
                raise ValueError(
                    f"Term {name!r} has sizes ({net.observation_dim}, {net.action_dim}), "
                    f"the others ({self.observation_dim}, {self.action_dim})."
                )
        low = np.asarray(action_low, dtype=np.float64).reshape(-1)
        high = np.asarray(action_high, dtype=np.float64).reshape(-1)
        if low.shape != (self.action_dim,) or high.shape != (self.action_dim,):
            raise ValueError(
                f"The action box must have {self.action_dim} bounds, got {low.shape} and "
                f"{high.shape}."
            )
        if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
            raise ValueError(f"The action box must be finite with low < high, got {low}, {high}.")
        self.nets = nn.ModuleDict(nets)
        self.signs = signs
        # The same modules, typed (nn.ModuleDict's values are plain Modules)
        self._terms: dict[str, RewardNet] = dict(nets)
        self.action_low = low
        self.action_high = high
        self.offset = float(offset)
        if not math.isfinite(self.offset):
            raise ValueError(f"The offset must be finite, got {offset!r}.")
        self.description = str(description)
        self.eval()

    # ------------------------------------------------------------------ evaluation
    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The function on tensors (differentiable).

        Args:
            obs: Observations after the step, shape ``(batch, observation_dim)``.
            actions: *Normalised* actions in ``[-1, 1]``, shape ``(batch, action_dim)``.

        Returns:
            Values, shape ``(batch,)``.
        """
        total: th.Tensor | None = None
        for name, net in self._terms.items():
            value = self.signs[name] * net(obs, actions)
            total = value if total is None else total + value
        assert total is not None
        return total + self.offset

    def normalize_actions(self, actions: Any) -> np.ndarray:
        """Env actions -> the normalised actions the nets read (clipped to the box first).

        Args:
            actions: Env actions, shape ``(..., action_dim)``.

        Returns:
            Actions in ``[-1, 1]``, ``float32``.
        """
        act = np.asarray(actions, dtype=np.float64)
        if act.shape[-1:] != (self.action_dim,):
            raise ValueError(f"actions must have shape (..., {self.action_dim}), got {act.shape}.")
        act = np.clip(act, self.action_low, self.action_high)
        return (2.0 * (act - self.action_low) / (self.action_high - self.action_low) - 1.0).astype(
            np.float32
        )

    def predict(self, obs: Any, actions: Any) -> np.ndarray:
        """The function on numpy batches, without gradient.

        Args:
            obs: Observations returned by the steps, shape ``(..., observation_dim)``.
            actions: The env actions that led to them, shape ``(..., action_dim)``.

        Returns:
            Values, shape ``(...)``, ``float64``.
        """
        obs_arr = np.asarray(obs, dtype=np.float32)
        if obs_arr.shape[-1:] != (self.observation_dim,):
            raise ValueError(
                f"obs must have shape (..., {self.observation_dim}), got {obs_arr.shape}."
            )
        act = self.normalize_actions(actions)
        batch_shape = np.broadcast_shapes(obs_arr.shape[:-1], act.shape[:-1])
        obs_flat = np.broadcast_to(obs_arr, (*batch_shape, self.observation_dim)).reshape(
            -1, self.observation_dim
        )
        act_flat = np.broadcast_to(act, (*batch_shape, self.action_dim)).reshape(
            -1, self.action_dim
        )
        device = next(iter(self._terms.values())).device
        with th.no_grad():  # np.array copies the read-only broadcast views
            out = self(
                th.as_tensor(np.array(obs_flat), device=device),
                th.as_tensor(np.array(act_flat), device=device),
            )
        return out.cpu().numpy().astype(np.float64).reshape(batch_shape)

    # ------------------------------------------------------------------ files
    def _metadata(self) -> dict[str, Any]:
        return {
            **file_metadata(self.kind, self.observation_dim, self.action_low, self.action_high),
            "offset": self.offset,
            "description": self.description,
            "terms": [
                {"name": name, "sign": self.signs[name], "net": net.config()}
                for name, net in self._terms.items()
            ],
        }

    @classmethod
    def _extra_init_kwargs(cls, metadata: Mapping[str, Any]) -> dict[str, Any]:
        """Constructor arguments of a subclass read back from the metadata."""
        return {}

    @staticmethod
    def _term_configs(
        metadata: Mapping[str, Any],
    ) -> dict[str, tuple[float, dict[str, Any], dict[str, tuple[int, ...]]]]:
        """Each term's sign, net config and parameter shapes, read from the metadata.

        Raises:
            ValueError: On a malformed term or a net over the caps of
                :mod:`tcl_sb3.common.safe_load` (nothing is built).
        """
        terms = metadata.get("terms")
        if not isinstance(terms, list) or not terms:
            raise ValueError("its metadata has no list of terms")
        configs: dict[str, tuple[float, dict[str, Any], dict[str, tuple[int, ...]]]] = {}
        for term in terms:
            if not isinstance(term, dict) or not {"name", "sign", "net"} <= set(term):
                raise ValueError("a term is not a {name, sign, net} object")
            name = term["name"]
            if not isinstance(name, str) or not _TERM_NAME.match(name) or name in configs:
                raise ValueError(f"term name {name!r} is not a new identifier")
            shapes = reward_net_parameter_shapes(term["net"])
            sign = json_finite(term["sign"], name=f"term {name!r}'s sign")
            configs[name] = (sign, term["net"], shapes)
        return configs

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the function to ``path`` (an ``.npz`` archive, atomically).

        Args:
            path: The file to write (the name is used as given; ``.npz`` is conventional).

        Returns:
            The path written.
        """
        path = Path(path)
        arrays: dict[str, np.ndarray] = {}
        for name, net in self.nets.items():
            for key, tensor in net.state_dict().items():
                arrays[f"{name}.{key}"] = tensor.detach().cpu().numpy()
        arrays["metadata"] = np.array(json.dumps(self._metadata()))
        return write_npz_atomic(path, arrays)

    @classmethod
    def load(
        cls: type[SelfLearnedFunction],
        path: str | os.PathLike[str],
        device: str | th.device = "cpu",
    ) -> SelfLearnedFunction:
        """Read a file written by :meth:`save` (no code is executed, no env is needed).

        Args:
            path: The file.
            device: Torch device of the nets.

        Returns:
            The function.

        Raises:
            ValueError: If the file is not such an archive, is of another kind (a task
                reward given to ``LearnedConstraint.load``), or its weights do not match
                its architecture.
            FileNotFoundError: If there is no file.
        """
        with open_file(path, cls.kind, cls.__name__) as (archive, metadata):
            # Every net's shapes against the caps and the stored weights' headers first:
            # nothing is built or read beyond the headers until the whole file has passed
            try:
                configs = cls._term_configs(metadata)
            except ValueError as error:
                raise archive.error(str(error)) from None
            for name, (_, _, shapes) in configs.items():
                archive.check_shapes(shapes, prefix=f"{name}.")
            stray = [
                key
                for key in archive.headers
                if key != "metadata" and key.split(".", 1)[0] not in configs
            ]
            if stray:
                raise archive.error(f"unexpected entries {stray}")
            states = {
                name: {key: th.as_tensor(archive.array(f"{name}.{key}")) for key in shapes}
                for name, (_, _, shapes) in configs.items()
            }
            try:
                terms: dict[str, tuple[float, RewardNet]] = {}
                for name, (sign, config, _) in configs.items():
                    net = reward_net_from_config(config)
                    state = states[name]
                    for key, value in state.items():
                        if value.dtype.is_floating_point and not bool(th.isfinite(value).all()):
                            raise ValueError(f"weight {name}.{key} is not finite")
                    net.load_state_dict(state, strict=True)
                    terms[name] = (sign, net)
                function = cls(
                    terms,
                    action_low=metadata["action_low"],
                    action_high=metadata["action_high"],
                    offset=json_finite(metadata["offset"], name="offset"),
                    description=str(metadata.get("description", "")),
                    **cls._extra_init_kwargs(metadata),
                )
            except ValueError as error:
                raise archive.error(str(error)) from None
            except (KeyError, TypeError, RuntimeError) as error:
                raise archive.error(f"malformed metadata or weights: {error!r}") from None
        return function.to(device)


class LearnedConstraint(LearnedFunction):
    """A learned constraint cost ``c(s, a)`` and its threshold ``xi`` (``c <= xi`` is valid).

    For TCL, ``c = r_p - r`` with the terms ``task_reward`` (``+1``) and ``reward``
    (``-1``): :meth:`from_decomposition`.

    Args:
        terms: Name -> ``(sign, net)`` (see :class:`LearnedFunction`).
        threshold: ``xi``; TCL uses the paper's ``max_{(s,a) in D_E} c(s, a)``.
        action_low: Lower bound of the env's action box.
        action_high: Upper bound of the env's action box.
        offset: A constant added to the cost.
        description: Free text stored with the file.

    Raises:
        ValueError: On a non-finite threshold (and see :class:`LearnedFunction`).
    """

    kind: ClassVar[str] = "constraint"

    def __init__(
        self,
        terms: Mapping[str, tuple[float, RewardNet]],
        *,
        threshold: float,
        action_low: Any,
        action_high: Any,
        offset: float = 0.0,
        description: str = "",
    ) -> None:
        threshold = float(threshold)
        if not math.isfinite(threshold):
            raise ValueError(f"The threshold must be finite, got {threshold}.")
        super().__init__(
            terms,
            action_low=action_low,
            action_high=action_high,
            offset=offset,
            description=description,
        )
        self.threshold = threshold

    @classmethod
    def from_decomposition(
        cls,
        reward_net: RewardNet,
        task_reward_net: RewardNet,
        *,
        threshold: float,
        action_low: Any,
        action_high: Any,
        description: str = "",
    ) -> LearnedConstraint:
        """TCL's constraint ``c = -r_c = r_p - r`` from the total and the task reward.

        Args:
            reward_net: The learned total reward ``r``.
            task_reward_net: The learned task reward ``r_p``.
            threshold: ``xi``.
            action_low: Lower bound of the env's action box.
            action_high: Upper bound of the env's action box.
            description: Free text stored with the file.

        Returns:
            The constraint.
        """
        return cls(
            {"task_reward": (1.0, task_reward_net), "reward": (-1.0, reward_net)},
            threshold=threshold,
            action_low=action_low,
            action_high=action_high,
            description=description,
        )

    def cost(self, obs: Any, actions: Any) -> np.ndarray:
        """The learned cost ``c(s, a)`` on numpy batches (see :meth:`LearnedFunction.predict`)."""
        return self.predict(obs, actions)

    def is_violated(self, obs: Any, actions: Any) -> np.ndarray:
        """``c(s, a) > threshold``, batched (the learned constraint's 0/1 violation)."""
        return self.cost(obs, actions) > self.threshold

    def _metadata(self) -> dict[str, Any]:
        return {**super()._metadata(), "threshold": self.threshold}

    @classmethod
    def _extra_init_kwargs(cls, metadata: Mapping[str, Any]) -> dict[str, Any]:
        return {"threshold": json_finite(metadata["threshold"], name="threshold")}

    def __repr__(self) -> str:
        terms = " ".join(f"{'+' if self.signs[n] >= 0 else '-'} {n}" for n in self.nets)
        offset = f"{self.offset:.6g} " if self.offset else ""
        return f"LearnedConstraint(c = {offset}{terms}, threshold={self.threshold:.6g})"


class LearnedReward(LearnedFunction):
    """A learned reward ``r(s, a)``, e.g. TCL's task reward ``r_p``.

    Usable as the ``task_reward`` of :class:`tcl_sb3.transfer.RewardDecompositionWrapper`.
    """

    kind: ClassVar[str] = "reward"

    def reward(self, obs: Any, actions: Any) -> np.ndarray:
        """The learned reward on numpy batches (see :meth:`LearnedFunction.predict`)."""
        return self.predict(obs, actions)

    def __repr__(self) -> str:
        return f"LearnedReward(terms={list(self.nets)})"


__all__ = [
    "FILE_FORMAT",
    "FILE_VERSION",
    "Constraint",
    "LearnedConstraint",
    "LearnedFunction",
    "LearnedReward",
    "file_metadata",
    "open_file",
]
