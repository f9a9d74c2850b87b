"""The environment classes (registered under the ``TCL/`` namespace by :mod:`tcl_gym`)."""

from tcl_gym.envs.base import ConstrainedEnv
from tcl_gym.envs.curves import Curve
from tcl_gym.envs.tray_carry import TrayCarryEnv
from tcl_gym.envs.tray_objects import ObjectShape
from tcl_gym.envs.wall_follow import WallFollowEnv
from tcl_gym.envs.wipe import WipeEnv

__all__ = ["ConstrainedEnv", "Curve", "ObjectShape", "TrayCarryEnv", "WallFollowEnv", "WipeEnv"]
