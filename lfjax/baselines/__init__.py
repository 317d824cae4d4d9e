"""Controllers that need no learning, with the learners' policy interface."""

from lfjax.baselines.apf import APFController
from lfjax.baselines.random_policy import RandomPolicy
from lfjax.baselines.waypoint import WaypointController

__all__ = ["APFController", "RandomPolicy", "WaypointController"]
