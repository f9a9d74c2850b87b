"""A constraint that is a conjunction of feature ranges (the Feature-Constraint baseline's).

``c(s', a) = 1[exists k : f_k < l_k or f_k > u_k]`` with ``xi = 0``, where the features
``f_k`` are components of the observation returned by a step and of the env action. It is
stored in the ``.npz`` + JSON format of :mod:`tcl_sb3.common.constraint` with
``kind = "feature_constraint"``, and read back without running code.
:func:`tcl_sb3.baselines.feature_constraint.learn_feature_constraint` learns one from
demonstrations.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from tcl_sb3.common.checks import check_int_sequence, check_positive_ints
from tcl_sb3.common.constraint import file_metadata, open_file
from tcl_sb3.common.io import write_npz_atomic


class FeatureConstraint:
    """A conjunction of feature ranges: cost 1 when any feature leaves its range, else 0.

    It has the interface of :class:`~tcl_sb3.common.constraint.LearnedConstraint` that
    the transfer step and the evaluation use (batched numpy :meth:`cost`,
    :attr:`threshold`, :meth:`is_violated`, the action box, :meth:`save` /
    :meth:`load` in the same ``.npz`` + JSON format, which runs no code on load), with
    ``kind = "feature_constraint"``. Build it from demonstrations with
    :func:`~tcl_sb3.baselines.feature_constraint.demonstrated_ranges`.

    The features are observation components (``obs_indices``) of the observation
    returned by a step, and optionally action components (``action_indices``) of the env
    action (clipped to the action box, as the envs do).

    Args:
        obs_indices: Observation components constrained to ``[low, high]``.
        low: Lower bounds, one per feature (``obs_indices`` then ``action_indices``).
        high: Upper bounds, one per feature.
        observation_dim: Size of an observation.
        action_low: Lower bound of the env's action box.
        action_high: Upper bound of the env's action box.
        action_indices: Action components constrained too (default none).
        description: Free text stored with the file.

    Raises:
        ValueError: On no feature, an index that is not an integer or out of range, bounds
            that are not real numbers (a string or ``bool`` is not one), of the wrong size,
            not finite, or with ``low > high``, or a bad action box; the message names the
            argument.
    """

    kind: ClassVar[str] = "feature_constraint"

    def __init__(
        self,
        obs_indices: Sequence[int],
        low: Any,
        high: Any,
        *,
        observation_dim: int,
        action_low: Any,
        action_high: Any,
        action_indices: Sequence[int] = (),
        description: str = "",
    ) -> None:
        check_positive_ints(observation_dim=observation_dim)
        self.observation_dim = int(observation_dim)
        act_low = _real_array("action_low", action_low)
        act_high = _real_array("action_high", action_high)
        if act_low.shape != act_high.shape:
            raise ValueError(
                f"`action_low` and `action_high` must have one bound per action component, "
                f"got {act_low.size} and {act_high.size}."
            )
        if not (np.all(np.isfinite(act_low)) and np.all(np.isfinite(act_high))) or np.any(
            act_low >= act_high
        ):
            raise ValueError(
                f"The action box must be finite with low < high, got {act_low}, {act_high}."
            )
        self.action_dim = int(act_low.size)
        self.obs_indices = check_feature_indices(obs_indices, self.observation_dim, "obs_indices")
        self.action_indices = check_feature_indices(
            action_indices, self.action_dim, "action_indices"
        )
        n_features = len(self.obs_indices) + len(self.action_indices)
        if n_features == 0:
            raise ValueError("A feature constraint needs at least one feature.")
        lo = _real_array("low", low)
        hi = _real_array("high", high)
        if lo.shape != (n_features,) or hi.shape != (n_features,):
            raise ValueError(
                f"low and high need one bound per feature ({n_features}), got {lo.shape} and "
                f"{hi.shape}."
            )
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))) or np.any(lo > hi):
            raise ValueError(f"The ranges must be finite with low <= high, got {lo}, {hi}.")
        self.low = lo
        self.high = hi
        self.action_low = act_low
        self.action_high = act_high
        self.description = str(description)

    # ------------------------------------------------------------------ evaluation
    @property
    def threshold(self) -> float:
        """``xi = 0``: a step is valid when every feature is inside its range."""
        return 0.0

    def features(self, obs: Any, actions: Any) -> NDArray[np.float64]:
        """The constrained features of (next observation, env action) batches, ``(..., K)``."""
        obs_arr = np.asarray(obs, dtype=np.float64)
        act = np.asarray(actions, dtype=np.float64)
        if obs_arr.shape[-1:] != (self.observation_dim,):
            raise ValueError(
                f"obs must have shape (..., {self.observation_dim}), got {obs_arr.shape}."
            )
        if act.shape[-1:] != (self.action_dim,):
            raise ValueError(f"actions must have shape (..., {self.action_dim}), got {act.shape}.")
        act = np.clip(act, self.action_low, self.action_high)
        batch_shape = np.broadcast_shapes(obs_arr.shape[:-1], act.shape[:-1])
        obs_b = np.broadcast_to(obs_arr, (*batch_shape, self.observation_dim))
        act_b = np.broadcast_to(act, (*batch_shape, self.action_dim))
        return np.concatenate(
            [obs_b[..., self.obs_indices], act_b[..., self.action_indices]], axis=-1
        )

    def cost(self, obs: Any, actions: Any) -> NDArray[np.float64]:
        """``c(s', a) = 1[any feature outside its range]`` on numpy batches.

        Args:
            obs: Observations returned by the steps, shape ``(..., observation_dim)``.
            actions: The env actions that led to them, shape ``(..., action_dim)``.

        Returns:
            Costs (0.0 or 1.0), shape ``(...)``, ``float64``.
        """
        f = self.features(obs, actions)
        outside = (f < self.low) | (f > self.high)
        return np.any(outside, axis=-1).astype(np.float64)

    def predict(self, obs: Any, actions: Any) -> NDArray[np.float64]:
        """The cost (the name :class:`~tcl_sb3.common.constraint.LearnedConstraint` also has)."""
        return self.cost(obs, actions)

    def is_violated(self, obs: Any, actions: Any) -> NDArray[np.bool_]:
        """``c(s', a) > threshold``, batched."""
        return self.cost(obs, actions) > self.threshold

    # ------------------------------------------------------------------ files
    def _metadata(self) -> dict[str, Any]:
        return {
            **file_metadata(self.kind, self.observation_dim, self.action_low, self.action_high),
            "obs_indices": list(self.obs_indices),
            "action_indices": list(self.action_indices),
            "threshold": self.threshold,
            "description": self.description,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the constraint to ``path`` (an ``.npz`` archive, atomically).

        The ranges are plain arrays (``low``, ``high``) and the rest one JSON
        ``metadata`` string, the format of :meth:`LearnedConstraint.save
        <tcl_sb3.common.constraint.LearnedFunction.save>` with another ``kind``.

        Args:
            path: The file to write.

        Returns:
            The path written.
        """
        path = Path(path)
        arrays = {
            "low": self.low,
            "high": self.high,
            "metadata": np.array(json.dumps(self._metadata())),
        }
        return write_npz_atomic(path, arrays)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> FeatureConstraint:
        """Read a file written by :meth:`save` (no code is executed, no env is needed).

        Args:
            path: The file.

        Returns:
            The constraint.

        Raises:
            FileNotFoundError: If there is no file.
            ValueError: If the file is not such an archive, holds another kind (e.g. a
                ``LearnedConstraint``: load it with :func:`tcl_sb3.transfer.load_constraint`),
                or is malformed.
        """
        # Sizes and JSON checked against tcl_sb3.common.safe_load's caps before any read
        with open_file(path, cls.kind, cls.__name__) as (archive, metadata):
            if set(archive.headers) != {"low", "high", "metadata"}:
                raise archive.error(f"entries {sorted(archive.headers)}")
            arrays = {key: archive.array(key) for key in ("low", "high")}
        try:
            return cls(
                [int(i) for i in metadata["obs_indices"]],
                arrays["low"],
                arrays["high"],
                observation_dim=int(metadata["observation_dim"]),
                action_low=metadata["action_low"],
                action_high=metadata["action_high"],
                action_indices=[int(i) for i in metadata["action_indices"]],
                description=str(metadata.get("description", "")),
            )
        except ValueError as error:
            raise archive.error(str(error)) from None
        except (KeyError, TypeError) as error:
            raise archive.error(f"malformed metadata: {error!r}") from None

    def __repr__(self) -> str:
        ranges = ", ".join(
            f"{name}[{i}] in [{lo:.4g}, {hi:.4g}]"
            for (name, i), lo, hi in zip(
                [("obs", i) for i in self.obs_indices]
                + [("action", i) for i in self.action_indices],
                self.low,
                self.high,
                strict=True,
            )
        )
        return f"FeatureConstraint({ranges})"


def _real_array(name: str, value: Any) -> NDArray[np.float64]:
    """``value`` as a flat ``float64`` array, or a ``ValueError`` naming ``name``.

    Only real numbers are taken: ``np.asarray(["1"], dtype=float)`` would parse strings and
    ``True`` would pass as 1.0, both mistakes rather than bounds.
    """
    try:
        array = np.asarray(value)
    except (ValueError, TypeError) as error:  # ragged nesting
        raise ValueError(
            f"`{name}` must be an array of real numbers, got {value!r} ({error})."
        ) from None
    if array.dtype.kind not in "iuf" or array.size == 0:
        raise ValueError(f"`{name}` must be a non-empty array of real numbers, got {value!r}.")
    return array.astype(np.float64).reshape(-1)


def check_feature_indices(indices: Any, size: int, name: str) -> list[int]:
    """``indices`` as distinct integers in ``[0, size)``, or a ``ValueError`` naming ``name``."""
    out = check_int_sequence(name, indices, minimum=0)
    if any(index >= size for index in out):
        raise ValueError(f"`{name}` must be integers in [0, {size}), got {out}.")
    if len(set(out)) != len(out):
        raise ValueError(f"`{name}` has repeated indices: {out}.")
    return out


__all__ = ["FeatureConstraint", "check_feature_indices"]
