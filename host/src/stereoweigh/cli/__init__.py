"""The `stereoweigh` command: a thin layer over the operations modules, one
module per command group."""

from . import box_cmds, calib_cmds, diag_cmds, params_cmds, sim_cmds  # noqa: F401  (they register their commands)
from .root import main

__all__ = ["main"]
