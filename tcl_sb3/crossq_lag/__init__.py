"""CrossQLag: the Lagrangian layer over sb3-contrib's CrossQ (batch-renorm critics, no targets).

:class:`CrossQLag` is :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin` over
:class:`CrossQBase`, CrossQ's update expressed through
:class:`~tcl_sb3.sac_lag.base.SACBase`'s pieces with sb3-contrib's CrossQ networks.
"""

from tcl_sb3.crossq_lag.crossq_lag import CrossQBase, CrossQLag
from tcl_sb3.crossq_lag.policies import CrossQLagPolicy, MlpPolicy

__all__ = ["CrossQBase", "CrossQLag", "CrossQLagPolicy", "MlpPolicy"]
