"""Missions: reference trajectories in closed form (``trajectories``) and the mission profiles of scenario sets
(``profiles``), whose reference rows carry position, velocity, acceleration, yaw and the path's tangent to the
controllers' outer loops (``model.reference``); docs/missions.md."""
from .profiles import MAX_WAYPOINTS, MISSIONS, Mission
from .trajectories import Trajectory

__all__ = ['MAX_WAYPOINTS', 'MISSIONS', 'Mission', 'Trajectory']
