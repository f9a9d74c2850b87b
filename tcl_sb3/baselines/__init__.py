"""The paper's five baseline constraint learners (Sec. "Baseline Methods"), and a registry.

Each produces a constraint that :func:`tcl_sb3.transfer.transfer` and
:mod:`tcl_sb3.evaluation` use unchanged:

* :class:`GAILConstraint` (GC, Ho and Ermon 2016 / Malik et al. 2021) and
  :class:`AIRLConstraint` (AC, Fu et al. 2018): imitation's adversarial trainers given the
  task reward (need ``pip install --no-deps imitation==1.0.1``);
* :class:`ICLSoft` (Gaurav et al. 2023) and :class:`ICRL` (Malik et al. 2021): SACLag with
  the task reward and a learned cost, alternated with constraint updates;
* :class:`FeatureConstraint` (FC, CBN-IRL's feature ranges, Park et al. 2020).

:data:`~tcl_sb3.baselines.registry.METHODS` declares each method once (short name, label,
what it is given, its learner) and learns with any of them through one signature,
``METHODS[name].learn(env, seed=..., total_timesteps=...)``. Importing this package is
light: the classes load on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tcl_sb3.common.lazy import lazy_attributes

if TYPE_CHECKING:
    from tcl_sb3.baselines.airl_constraint import AIRLConstraint
    from tcl_sb3.baselines.feature_constraint import FeatureConstraint
    from tcl_sb3.baselines.gail_constraint import GAILConstraint
    from tcl_sb3.baselines.icl_soft import ICLSoft
    from tcl_sb3.baselines.icrl import ICRL
    from tcl_sb3.baselines.registry import METHODS, MethodSpec

#: Public name -> module that defines it (imported lazily by ``__getattr__``).
_LAZY = {
    "AIRLConstraint": "tcl_sb3.baselines.airl_constraint",
    "FeatureConstraint": "tcl_sb3.baselines.feature_constraint",
    "GAILConstraint": "tcl_sb3.baselines.gail_constraint",
    "ICLSoft": "tcl_sb3.baselines.icl_soft",
    "ICRL": "tcl_sb3.baselines.icrl",
    "METHODS": "tcl_sb3.baselines.registry",
    "MethodSpec": "tcl_sb3.baselines.registry",
}

__getattr__ = lazy_attributes(__name__, _LAZY)


__all__ = [
    "ICRL",
    "METHODS",
    "AIRLConstraint",
    "FeatureConstraint",
    "GAILConstraint",
    "ICLSoft",
    "MethodSpec",
]
