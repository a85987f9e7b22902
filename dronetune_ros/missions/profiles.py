"""Missions as scenario profiles: what each one flies (its trajectory from the drawn keys) and its reference rows.

Every mission starts at rest at the scenario's start point (x, y of the base scenario, its altitude setpoint)
with the start yaw, so the reference begins where a drone hovering there is:

``position_hold``  hold the start point (in the set's wind, gusts and turbulence)
``position_step``  after ``step_time``, move by ``position_step`` (x y z): a step, or the minimum-snap
                   rest-to-rest move over ``ramp_time`` when that is > 0
``circle``         a horizontal circle of ``mission_radius`` at ``mission_speed``, its centre along
                   ``mission_direction``, the speed reached over ``mission_ramp``
``lemniscate``     Gerono's figure-eight of half-length ``mission_radius``, its long axis along
                   ``mission_direction``, at a mean ``mission_speed``
``waypoints``      the minimum-snap spline through ``waypoints`` points drawn each within ``waypoint_spread``
                   (horizontally) and ``waypoint_height`` (vertically) of the previous one, from ``step_time``,
                   at a peak ``mission_speed`` (``trajectories.tour_times``)
``takeoff_land``   from ``step_time``: climb ``transit_height``, fly ``transit_distance`` along
                   ``mission_direction``, descend ``transit_height``, each leg rest to rest, the transit at a
                   peak ``mission_speed``, the climb and descent at a peak ``vertical_speed``

``yaw_along`` 1 turns the yaw setpoint toward the horizontal path's heading at 45 deg/s at most (PX4's
MPC_YAWRAUTO_MAX); 0 holds the start yaw.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.arrays import reference_rows
from ..model.reference import AX, MISSION, PSI, TX, TY, VX, X, Z
from . import trajectories as tr

MISSIONS = ('position_hold', 'position_step', 'circle', 'lemniscate', 'waypoints', 'takeoff_land')
#: The most waypoints a waypoints mission draws.
MAX_WAYPOINTS = 20


@dataclass(frozen=True)
class Mission:
    """A mission with every value drawn: its ``kind``, start point and yaw, and the keys its kind reads."""

    kind: str
    start: tuple
    yaw: float
    yaw_along: bool
    speed: float
    radius: float
    direction: float
    ramp: float
    step_time: float
    ramp_time: float
    step: tuple
    waypoints: tuple
    height: float
    distance: float
    vertical_speed: float

    def trajectory(self, times) -> tr.Trajectory:
        """The mission's reference at ``times`` (s)."""
        t, p0 = np.asarray(times, dtype=float), np.asarray(self.start, dtype=float)
        mode = 'along' if self.yaw_along else 'fixed'
        if self.kind == 'position_hold':
            return tr.hover(t, p0, self.yaw)
        if self.kind == 'position_step':
            end = p0 + np.asarray(self.step)
            if self.ramp_time > 0.0:
                return tr.rest_to_rest(t, p0, end, self.step_time, self.ramp_time, self.yaw, mode)
            return tr.sequence(t, [(0.0, tr.hover(t, p0, self.yaw)), (self.step_time, tr.hover(t, end, self.yaw))])
        if self.kind == 'circle':
            return tr.circle(t, p0, self.radius, self.speed, self.direction, ramp=self.ramp, yaw=self.yaw,
                             yaw_mode=mode)
        if self.kind == 'lemniscate':
            return tr.lemniscate(t, p0, self.radius, self.speed, self.direction, ramp=self.ramp, yaw=self.yaw,
                                 yaw_mode=mode)
        if self.kind == 'waypoints':
            points = np.vstack([p0, np.asarray(self.waypoints, dtype=float).reshape(-1, 3)])
            return tr.minimum_snap(t, points, tr.tour_times(points, self.speed), self.step_time, self.yaw, mode)
        if self.kind == 'takeoff_land':
            across = self.distance * np.array([math.cos(self.direction), math.sin(self.direction), 0.0])
            up = np.array([0.0, 0.0, self.height])
            points = [p0, p0 + up, p0 + up + across, p0 + across]
            legs = tr.segment_times(points, self.speed)
            legs[[0, 2]] = tr.segment_times(points[:2], self.vertical_speed)[0]
            pieces, begin = [], self.step_time
            for leg, duration in enumerate(legs):
                pieces.append((begin if leg else 0.0,
                               tr.rest_to_rest(t, points[leg], points[leg + 1], begin, duration, self.yaw, 'fixed')))
                begin += duration
            out = tr.sequence(t, pieces)
            return out if not self.yaw_along else tr.Trajectory(out.time, out.position, out.velocity,
                                                                  out.acceleration,
                                                                  tr.heading(out.time, out.velocity, self.yaw),
                                                                  out.tangent)
        raise ValueError(f'unknown mission {self.kind!r} (known: {", ".join(MISSIONS)})')

    def rows(self, times) -> np.ndarray:
        """The mission's reference rows [len(times), NR] (``model.reference``)."""
        return rows(self.trajectory(times))


def rows(trajectory: tr.Trajectory) -> np.ndarray:
    """Reference rows [K, NR] of a trajectory: yaw and altitude setpoints in the first four, then the trajectory."""
    out = reference_rows(np.zeros((len(trajectory.time), 4)))
    out[:, PSI] = trajectory.yaw
    out[:, Z] = trajectory.position[:, 2]
    out[:, X:X + 2] = trajectory.position[:, :2]
    out[:, VX:VX + 3] = trajectory.velocity
    out[:, AX:AX + 3] = trajectory.acceleration
    out[:, TX:TY + 1] = trajectory.tangent
    out[:, MISSION] = 1.0
    return out
