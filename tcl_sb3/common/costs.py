"""Reading the per-step constraint cost from a step's ``info`` (numpy only, no torch).

:func:`costs_from_infos` is the one door through which an env's cost reaches a learner:
:class:`~tcl_sb3.sac_lag.CostReplayBuffer` stores what it returns and SACLag's rollout
statistics (``rollout/ep_cost_mean``, the multiplier's measurement) are computed from it,
so SACLag, TCL, the baselines and the transfer all check costs the same way.

A cost is accepted when it is a real number (``int``, ``float``, a numpy integer or
floating scalar, or a one-element numpy array of such) that is still finite once cast to
the buffer's dtype (``float32``): ``1e39`` is finite in ``float64`` but ``inf`` in the
buffer, where it would turn the critics' weights to NaN without an error. ``str``,
``bool`` (``True`` is a mistake, not a cost of 1), ``None``, complex numbers and longer
sequences raise ``ValueError`` naming the env index and the value.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np

#: The ``info`` key the per-step constraint cost is read from (the tcl_gym contract).
COST_KEY = "cost"
#: The ``info`` key of the env's own cost once a wrapper presents a learned one in
#: ``info["cost"]`` (the transfer wrapper, ICRL and ICL-Soft's forward step).
TRUE_COST_KEY = "true_cost"

#: The dtype costs are stored in (SB3's buffers store rewards in ``float32`` too).
COST_DTYPE = np.float32


def _real_scalar(value: Any) -> float | None:
    """``value`` as a ``float`` if it is a real number that is not a ``bool``, else ``None``."""
    if isinstance(value, np.ndarray):
        if value.size != 1 or value.dtype.kind not in "iuf":
            return None
        return float(value.reshape(()))
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        return None
    return float(value)


def check_finite_as(value: Any, *, what: str, dtype: type[np.floating[Any]] = COST_DTYPE) -> float:
    """Return ``value`` as a ``float`` if it is a real number finite in ``dtype``.

    Args:
        value: The candidate.
        what: What it is, for the message (``"info['cost'] of env 3"``).
        dtype: The dtype it will be stored in.

    Returns:
        The value as stored (cast to ``dtype``), as a Python ``float``.

    Raises:
        ValueError: If ``value`` is not a real number (``str``, ``bool``, ``None``, complex,
            a sequence), or is NaN, infinite, or out of ``dtype``'s range.
    """
    number = _real_scalar(value)
    if number is None:
        raise ValueError(
            f"{what} must be a real number (int, float or a numpy scalar), got {value!r} "
            f"of type {type(value).__name__}; return a float from the env's step()."
        )
    with np.errstate(over="ignore", invalid="ignore"):
        stored = dtype(number)
    if not np.isfinite(stored):
        limit = float(np.finfo(dtype).max)
        reason = (
            "not finite"
            if not np.isfinite(number)
            else f"outside the range of {np.dtype(dtype).name} (|x| <= {limit:.3g}), the "
            "dtype it is stored in, where it becomes inf"
        )
        raise ValueError(
            f"{what} is {number!r}, which is {reason}; make the env return finite values "
            f"of magnitude below {limit:.3g} (rescale the cost if it is that large)."
        )
    return float(stored)


def check_cost(value: Any, env_index: int) -> float:
    """Check one per-step cost as :func:`costs_from_infos` does (see the module docstring).

    Args:
        value: ``info["cost"]`` of one env.
        env_index: The env's index in its ``VecEnv``, for the message.

    Returns:
        The cost as stored (``float32`` precision), as a Python ``float``.

    Raises:
        ValueError: If the cost is not a real number finite in ``float32``.
    """
    return check_finite_as(value, what=f"info[{COST_KEY!r}] of env {env_index}")


def costs_from_infos(infos: list[dict[str, Any]], required: bool = True) -> np.ndarray:
    """Read and check ``info["cost"]`` of every env of a vectorised step.

    Args:
        infos: The ``infos`` of one ``VecEnv.step``, one dict per env.
        required: Whether a missing key is an error. When ``False`` a missing cost is
            returned as NaN (used by unconstrained runs, whose env may have no cost); a
            cost that is present is checked either way.

    Returns:
        The costs, shape ``(n_envs,)``, ``float32``.

    Raises:
        ValueError: When a cost is missing (and ``required``), or is not a real number
            that is finite in ``float32`` (:func:`check_cost`).
    """
    costs = np.empty(len(infos), dtype=COST_DTYPE)
    for i, info in enumerate(infos):
        if COST_KEY not in info:
            if required:
                raise ValueError(
                    f"The environment's step info has no {COST_KEY!r} key (env {i}; info keys: "
                    f"{sorted(info)}). SACLag reads the per-step constraint cost c(s, a) from "
                    f"info[{COST_KEY!r}]: make the env's step() put it there, e.g. wrap it with "
                    "`tcl_sb3.common.envs.CostWrapper(env, cost_fn)`, or pass `cost_limit=None` "
                    "to train without a constraint."
                )
            costs[i] = np.nan
            continue
        costs[i] = check_cost(info[COST_KEY], i)
    return costs


def true_cost(info: Mapping[str, Any]) -> float:
    """The ground-truth cost of a step's ``info``, even under a learned-cost wrapper.

    ``info["true_cost"]`` where a wrapper moved the env's own cost there, else
    ``info["cost"]``.

    Raises:
        ValueError: If the key is missing, or its value is not a real number that is finite
            in ``float64`` (a ``str``, ``bool`` or ``None`` is refused, as in training).
    """
    if TRUE_COST_KEY in info:
        return check_finite_as(
            info[TRUE_COST_KEY], what=f"info[{TRUE_COST_KEY!r}]", dtype=np.float64
        )
    if COST_KEY not in info:
        raise ValueError(
            f"The environment's info has no {COST_KEY!r} (nor {TRUE_COST_KEY!r}) key; evaluation "
            f"needs the ground-truth constraint cost in info[{COST_KEY!r}] (tcl_gym envs "
            "provide it)."
        )
    return check_finite_as(info[COST_KEY], what=f"info[{COST_KEY!r}]", dtype=np.float64)


__all__ = [
    "COST_DTYPE",
    "COST_KEY",
    "TRUE_COST_KEY",
    "check_cost",
    "check_finite_as",
    "costs_from_infos",
    "true_cost",
]
