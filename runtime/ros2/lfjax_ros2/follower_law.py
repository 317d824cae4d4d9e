"""The follower's PD law (paper eq. 4, docs/world.md §6): it lives in the numpy runtime,
`lfjax_runtime.follower`, so that the ROS node, the MuJoCo proving ground (`lfjax.sim`) and any other driver run
the same code; this module re-exports it under its older name."""

from lfjax_runtime.follower import (
    HEADING_DEADBAND,
    FollowerLaw,
    clip,
    pd_command,
    point_errors,
    virtual_target,
    wrap,
)

__all__ = ["HEADING_DEADBAND", "FollowerLaw", "clip", "pd_command", "point_errors", "virtual_target", "wrap"]
