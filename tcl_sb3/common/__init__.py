"""Code shared by the tcl_sb3 algorithms: Lagrange multipliers, toy envs and wrappers.

Import from the submodules (:mod:`tcl_sb3.common.lagrange`, :mod:`tcl_sb3.common.envs`);
this package imports nothing so that it stays light.
"""
