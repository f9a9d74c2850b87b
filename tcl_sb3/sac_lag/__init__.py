"""SACLag: Lagrangian soft actor-critic (the constrained RL step of the TCL paper).

:class:`SACLag` is :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin` (cost critics,
multiplier, cost limits) over :class:`~tcl_sb3.sac_lag.base.SACBase` (SAC's update as
pieces, the cost replay buffer, prior-data mixing), which :class:`~tcl_sb3.tcl.TCL` shares.
"""

from tcl_sb3.sac_lag.base import SACBase
from tcl_sb3.sac_lag.buffers import CostReplayBuffer, CostReplayBufferSamples
from tcl_sb3.sac_lag.lagrangian import LagrangianMixin
from tcl_sb3.sac_lag.policies import CnnPolicy, MlpPolicy, SACLagPolicy
from tcl_sb3.sac_lag.sac_lag import SACLag

__all__ = [
    "CnnPolicy",
    "CostReplayBuffer",
    "CostReplayBufferSamples",
    "LagrangianMixin",
    "MlpPolicy",
    "SACBase",
    "SACLag",
    "SACLagPolicy",
]
