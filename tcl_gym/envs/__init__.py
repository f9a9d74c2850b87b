"""The environment classes (registered under the ``TCL/`` namespace by :mod:`tcl_gym`)."""
# TEMPORARY during parallel development: no eager imports (made eager once all envs exist).
