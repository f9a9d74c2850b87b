"""Reading the per-step constraint cost from a step's ``info`` (numpy only, no torch)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: The ``info`` key the per-step constraint cost is read from (the tcl_gym contract).
COST_KEY = "cost"


def costs_from_infos(infos: list[dict[str, Any]], required: bool = True) -> np.ndarray:
    """Read ``info["cost"]`` of every env of a vectorised step.

    Args:
        infos: The ``infos`` of one ``VecEnv.step``, one dict per env.
        required: Whether a missing key is an error. When ``False`` a missing cost is
            returned as NaN (used by unconstrained runs, whose env may have no cost).

    Returns:
        The costs, shape ``(n_envs,)``, ``float32``.

    Raises:
        ValueError: When a cost is missing (and ``required``), or is not a finite number.
    """
    costs = np.empty(len(infos), dtype=np.float32)
    for i, info in enumerate(infos):
        cost = info.get(COST_KEY)
        if cost is None:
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
        try:
            value = float(cost)
        except (TypeError, ValueError):
            raise ValueError(
                f"info[{COST_KEY!r}] must be a number, got {cost!r} (env {i})."
            ) from None
        if not math.isfinite(value):
            raise ValueError(f"info[{COST_KEY!r}] must be finite, got {value} (env {i}).")
        costs[i] = value
    return costs
