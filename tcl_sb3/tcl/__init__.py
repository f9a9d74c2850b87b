"""TCL: transferable constraint learning (the paper's method).

:class:`TCL` (and with it stable-baselines3 and the environments) is imported on first
use. Its reward nets are :mod:`tcl_sb3.common.reward_nets`, shared with the baselines; its
settings beyond SAC's are :class:`RewardLearningConfig` and :class:`DecompositionConfig`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from tcl_sb3.common.reward_nets import MlpRewardNet, RewardNet
from tcl_sb3.tcl.config import DecompositionConfig, RewardLearningConfig

if TYPE_CHECKING:
    from tcl_sb3.tcl.tcl import TCL


def __getattr__(name: str) -> Any:
    if name == "TCL":
        return importlib.import_module("tcl_sb3.tcl.tcl").TCL
    raise AttributeError(f"module 'tcl_sb3.tcl' has no attribute {name!r}")


__all__ = ["TCL", "DecompositionConfig", "MlpRewardNet", "RewardLearningConfig", "RewardNet"]
