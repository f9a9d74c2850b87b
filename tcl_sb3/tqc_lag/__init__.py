"""TQCLag: the Lagrangian layer over sb3-contrib's TQC (truncated quantile critics).

:class:`TQCLag` is :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin` over
:class:`TQCBase`, TQC's update expressed through :class:`~tcl_sb3.sac_lag.base.SACBase`'s
pieces with sb3-contrib's TQC networks.
"""

from tcl_sb3.tqc_lag.policies import MlpPolicy, TQCLagPolicy
from tcl_sb3.tqc_lag.tqc_lag import TQCBase, TQCLag

__all__ = ["MlpPolicy", "TQCBase", "TQCLag", "TQCLagPolicy"]
