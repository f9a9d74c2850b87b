"""Stable-baselines3 algorithms of transferable constraint learning (TCL).

Importing :mod:`tcl_sb3` is light: the algorithms (and torch) load on first use::

    from tcl_sb3 import SACLag

    model = SACLag("MlpPolicy", env, cost_limit=0.1)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tcl_sb3.common.lazy import lazy_attributes

if TYPE_CHECKING:
    from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
    from tcl_sb3.crossq_lag import CrossQLag
    from tcl_sb3.sac_lag import SACLag
    from tcl_sb3.tcl import TCL, DecompositionConfig, RewardLearningConfig
    from tcl_sb3.tqc_lag import TQCLag
    from tcl_sb3.transfer import RewardDecompositionWrapper

__version__ = "0.1.0"

#: Public name -> module that defines it (imported lazily by ``__getattr__``).
_LAZY = {
    "SACLag": "tcl_sb3.sac_lag",
    "TQCLag": "tcl_sb3.tqc_lag",
    "CrossQLag": "tcl_sb3.crossq_lag",
    "TCL": "tcl_sb3.tcl",
    "RewardLearningConfig": "tcl_sb3.tcl",
    "DecompositionConfig": "tcl_sb3.tcl",
    "LearnedConstraint": "tcl_sb3.common.constraint",
    "LearnedReward": "tcl_sb3.common.constraint",
    "RewardDecompositionWrapper": "tcl_sb3.transfer",
}

__getattr__ = lazy_attributes(__name__, _LAZY)


__all__ = [
    "TCL",
    "CrossQLag",
    "DecompositionConfig",
    "LearnedConstraint",
    "LearnedReward",
    "RewardDecompositionWrapper",
    "RewardLearningConfig",
    "SACLag",
    "TQCLag",
    "__version__",
]
