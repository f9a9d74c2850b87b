"""SACLag: Lagrangian soft actor-critic (the constrained RL step of the TCL paper)."""

from tcl_sb3.sac_lag.buffers import CostReplayBuffer, CostReplayBufferSamples
from tcl_sb3.sac_lag.policies import CnnPolicy, MlpPolicy, SACLagPolicy
from tcl_sb3.sac_lag.sac_lag import SACLag

__all__ = [
    "CnnPolicy",
    "CostReplayBuffer",
    "CostReplayBufferSamples",
    "MlpPolicy",
    "SACLag",
    "SACLagPolicy",
]
