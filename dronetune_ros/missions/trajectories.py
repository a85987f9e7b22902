"""Reference trajectories of missions: position, velocity and acceleration (world ENU, m, m/s, m/s^2), the yaw
and the horizontal path tangent at given times, each in closed form (no finite differences).

- ``hover``: hold a point.
- ``rest_to_rest``: the minimum-snap move from rest to rest, p0 + d (35 u^4 - 84 u^5 + 70 u^6 - 20 u^7),
  u = (t - t0) / T: the one-segment case of ``minimum_snap`` (position steps, takeoff, landing).
- ``circle`` and ``lemniscate`` (Gerono's figure-eight, x = a sin phi, y = a sin phi cos phi): a closed curve
  p(phi) flown with a phase whose rate ramps smoothly from 0 to its cruise value (``phase``), so the reference
  starts at rest where the drone does.
- ``minimum_snap``: the degree-7 spline through waypoints, at rest (velocity, acceleration and jerk 0) at both
  ends, with derivatives continuous up to the 6th at the interior waypoints: the stationary point of
  int |snap|^2 dt with the waypoints fixed (Mellinger and Kumar 2011), unique for given segment times.
- ``sequence``: pieces one after another (takeoff, transit, landing).

Legs get the time a rest-to-rest move of their length takes at a peak speed (``segment_times``), a tour through
waypoints is slowed together until its spline's peak is that speed (``tour_times``), and a yaw along the path
turns toward the heading at a limited rate (``heading``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Below this horizontal speed (m/s) a reference has no direction of its own: its tangent is carried over.
STILL = 1e-6
#: Above this horizontal speed (m/s) a yaw along the path turns toward the heading, at most at YAW_RATE (rad/s):
#: PX4's MPC_YAWRAUTO_MAX default, 45 deg/s (v1.15, multicopter_position_control_limits_params.c).
MOVING, YAW_RATE = 0.1, math.radians(45.0)


@dataclass(frozen=True)
class Trajectory:
    """A reference sampled at ``time`` [K]: ``position``, ``velocity``, ``acceleration`` [K, 3] and ``yaw`` [K]
    (rad), and ``tangent`` [K, 2]: the unit horizontal direction of travel, along which the along-track error is
    measured (carried over where the reference stands still; the first direction it will take before it moves)."""

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    yaw: np.ndarray
    tangent: np.ndarray


def tangent(velocity: np.ndarray, default=(1.0, 0.0)) -> np.ndarray:
    """Unit horizontal directions [K, 2] of ``velocity`` [K, 3]; where it stands still, the last direction (the
    first one to come before any, ``default`` if it never moves)."""
    v = np.asarray(velocity, dtype=float)[:, :2]
    speed = np.hypot(v[:, 0], v[:, 1])
    moving = speed > STILL
    out = np.empty_like(v)
    if not moving.any():
        out[:] = default
        return out
    out[moving] = v[moving] / speed[moving, None]
    index = np.where(moving, np.arange(len(v)), -1)
    last = np.maximum.accumulate(index)
    first = int(np.argmax(moving))
    last[last < 0] = first
    return out[last]


def heading(t, velocity, start: float, rate: float = YAW_RATE) -> np.ndarray:
    """Yaw turning toward the horizontal velocity's heading at most ``rate`` (rad/s), from ``start``: the heading
    is taken where the reference moves faster than ``MOVING`` (held elsewhere), unwrapped, and followed by a
    rate-limited yaw, as PX4 limits the yaw of its auto modes (MPC_YAWRAUTO_MAX)."""
    t, v = np.asarray(t, dtype=float), np.asarray(velocity, dtype=float)
    speed = np.hypot(v[:, 0], v[:, 1])
    target = np.where(speed > MOVING, np.arctan2(v[:, 1], v[:, 0]), np.nan)
    out = np.empty(len(t))
    yaw, aim = float(start), float(start)
    for k in range(len(t)):
        if not math.isnan(target[k]):
            aim = target[k] + 2.0 * math.pi * round((aim - target[k]) / (2.0 * math.pi))   # the branch nearest
        if k:
            step = rate * (t[k] - t[k - 1])
            yaw += min(max(aim - yaw, -step), step)
        out[k] = yaw
    return out


def _finish(t, p, v, a, yaw, yaw_mode: str) -> Trajectory:
    if yaw_mode == 'along':
        yaw = heading(t, v, yaw)
    elif yaw_mode == 'fixed':
        yaw = np.full(len(t), float(yaw))
    else:
        raise ValueError(f'yaw must be fixed or along, got {yaw_mode!r}')
    return Trajectory(t, p, v, a, yaw, tangent(v))


def hover(t, point, yaw: float = 0.0) -> Trajectory:
    """Hold ``point`` with yaw ``yaw``."""
    t = np.asarray(t, dtype=float)
    p = np.tile(np.asarray(point, dtype=float), (len(t), 1))
    zero = np.zeros_like(p)
    return Trajectory(t, p, zero, zero.copy(), np.full(len(t), float(yaw)), tangent(zero))


#: Coefficients of the rest-to-rest minimum-snap polynomial 35 u^4 - 84 u^5 + 70 u^6 - 20 u^7.
_REST = np.array([0.0, 0.0, 0.0, 0.0, 35.0, -84.0, 70.0, -20.0])


def _poly(coefficients, u, order: int) -> np.ndarray:
    """The ``order``-th derivative in u of the polynomial sum c_k u^k at ``u``."""
    c = np.polynomial.polynomial.polyder(coefficients, order) if order else coefficients
    return np.polynomial.polynomial.polyval(u, c)


def rest_to_rest(t, start, end, t0: float, duration: float, yaw: float = 0.0, yaw_mode: str = 'fixed') -> Trajectory:
    """From rest at ``start`` to rest at ``end``, moving over [t0, t0 + duration] by the minimum-snap polynomial."""
    t = np.asarray(t, dtype=float)
    if not duration > 0.0:
        raise ValueError(f'a move takes a duration > 0, got {duration!r}')
    start, d = np.asarray(start, dtype=float), np.asarray(end, dtype=float) - np.asarray(start, dtype=float)
    u = np.clip((t - t0) / duration, 0.0, 1.0)
    inside = ((t > t0) & (t < t0 + duration))[:, None]
    p = start + _poly(_REST, u, 0)[:, None] * d
    v = np.where(inside, _poly(_REST, u, 1)[:, None] * d / duration, 0.0)
    a = np.where(inside, _poly(_REST, u, 2)[:, None] * d / duration ** 2, 0.0)
    return _finish(t, p, v, a, yaw, yaw_mode)


def phase(t, rate: float, ramp: float) -> tuple:
    """A phase phi(t) (and its first two derivatives) whose rate rises from 0 to ``rate`` over ``ramp`` seconds
    by the smoothstep 3 u^2 - 2 u^3 and stays there: phi = rate ramp (u^3 - u^4 / 2) on the ramp, then
    rate (t - ramp / 2)."""
    t = np.asarray(t, dtype=float)
    if ramp <= 0.0:
        return rate * t, np.full(len(t), float(rate)), np.zeros(len(t))
    u = np.clip(t / ramp, 0.0, 1.0)
    on = t < ramp
    phi = np.where(on, rate * ramp * (u ** 3 - 0.5 * u ** 4), rate * (t - 0.5 * ramp))
    dphi = np.where(on, rate * (3.0 * u ** 2 - 2.0 * u ** 3), rate)
    ddphi = np.where(on, rate * (6.0 * u - 6.0 * u ** 2) / ramp, 0.0)
    return phi, dphi, ddphi


def _along_curve(t, curve, rate: float, ramp: float, yaw: float, yaw_mode: str) -> Trajectory:
    """The closed curve ``curve(phi)`` -> (p, dp/dphi, d2p/dphi2) flown with :func:`phase`."""
    phi, dphi, ddphi = phase(t, rate, ramp)
    p, dp, ddp = curve(phi)
    return _finish(np.asarray(t, dtype=float), p, dp * dphi[:, None], ddp * (dphi ** 2)[:, None] + dp * ddphi[:, None],
                   yaw, yaw_mode)


def circle(t, start, radius: float, speed: float, direction: float = 0.0, clockwise: bool = False,
           ramp: float = 0.0, yaw: float = 0.0, yaw_mode: str = 'fixed') -> Trajectory:
    """A horizontal circle of ``radius`` through ``start``, its centre ``radius`` away in the direction
    ``direction`` (rad), flown at ``speed`` (m/s) once the ramp is over: curvature 1 / radius, centripetal
    acceleration speed^2 / radius."""
    if not (radius > 0.0 and speed >= 0.0):
        raise ValueError(f'a circle needs radius > 0 and speed >= 0, got {radius!r} and {speed!r}')
    start = np.asarray(start, dtype=float)
    sense = -1.0 if clockwise else 1.0
    at = direction + math.pi     # the start's angle seen from the centre

    def curve(phi):
        angle = at + sense * phi
        c, s, z = np.cos(angle), np.sin(angle), np.zeros(len(phi))
        p = start + radius * np.stack([c - math.cos(at), s - math.sin(at), z], axis=1)   # exactly the start at 0
        dp = sense * radius * np.stack([-s, c, z], axis=1)
        ddp = -radius * np.stack([c, s, z], axis=1)
        return p, dp, ddp

    return _along_curve(t, curve, speed / radius, ramp, yaw, yaw_mode)


def lemniscate_length(size: float) -> float:
    """Length of Gerono's lemniscate x = a sin phi, y = a sin phi cos phi over one lap (phi in [0, 2 pi])."""
    phi = np.linspace(0.0, 2.0 * math.pi, 20001)
    speed = size * np.hypot(np.cos(phi), np.cos(2.0 * phi))
    return float(np.sum(0.5 * (speed[1:] + speed[:-1]) * np.diff(phi)))


def lemniscate(t, start, size: float, speed: float, direction: float = 0.0, ramp: float = 0.0, yaw: float = 0.0,
               yaw_mode: str = 'fixed') -> Trajectory:
    """Gerono's figure-eight x' = a sin phi, y' = a sin phi cos phi (a = ``size``, the half-length), its crossing
    at ``start`` and its long axis along ``direction``; ``speed`` is the mean speed of a lap once the ramp is over."""
    if not (size > 0.0 and speed >= 0.0):
        raise ValueError(f'a lemniscate needs size > 0 and speed >= 0, got {size!r} and {speed!r}')
    start = np.asarray(start, dtype=float)
    c, s = math.cos(direction), math.sin(direction)

    def curve(phi):
        sin, cos = np.sin(phi), np.cos(phi)
        local = (size * sin, size * sin * cos)
        d1 = (size * cos, size * np.cos(2.0 * phi))
        d2 = (-size * sin, -2.0 * size * np.sin(2.0 * phi))
        z = np.zeros(len(phi))
        rotate = lambda x, y: np.stack([c * x - s * y, s * x + c * y, z], axis=1)   # noqa: E731
        return start + rotate(*local), rotate(*d1), rotate(*d2)

    return _along_curve(t, curve, speed * 2.0 * math.pi / lemniscate_length(size), ramp, yaw, yaw_mode)


def snap_spline(waypoints, durations) -> list:
    """Coefficients [segments][3 axes][8] (in u = local time / duration) of the minimum-snap spline: through
    ``waypoints`` [n + 1, 3] with segment ``durations`` [n], at rest at both ends (velocity, acceleration, jerk
    0), derivatives 1-6 continuous at the interior waypoints: 8 n conditions on 8 n coefficients per axis."""
    w = np.asarray(waypoints, dtype=float)
    T = np.asarray(durations, dtype=float)
    n = len(T)
    if w.ndim != 2 or w.shape[1] != 3 or len(w) != n + 1 or n < 1:
        raise ValueError(f'a spline takes n + 1 waypoints of 3 numbers and n durations, got {w.shape} and {T.shape}')
    if not np.all(T > 0.0):
        raise ValueError(f'segment durations must be > 0, got {T.tolist()}')

    def row(order, u, scale):
        """The ``order``-th time derivative of sum c_k u^k at u, as a row over c (u = t / scale)."""
        out = np.zeros(8)
        for k in range(order, 8):
            out[k] = math.perm(k, order) * u ** (k - order) / scale ** order
        return out

    A = np.zeros((8 * n, 8 * n))
    b = np.zeros((8 * n, 3))
    r = 0
    for i in range(n):
        for u, point in ((0.0, w[i]), (1.0, w[i + 1])):
            A[r, 8 * i:8 * i + 8] = row(0, u, T[i])
            b[r] = point
            r += 1
    for order in (1, 2, 3):
        A[r, 0:8] = row(order, 0.0, T[0])
        r += 1
        A[r, 8 * (n - 1):8 * n] = row(order, 1.0, T[-1])
        r += 1
    for i in range(n - 1):
        for order in range(1, 7):
            A[r, 8 * i:8 * i + 8] = row(order, 1.0, T[i])
            A[r, 8 * (i + 1):8 * (i + 2)] = -row(order, 0.0, T[i + 1])
            r += 1
    c = np.linalg.solve(A, b)
    return [c[8 * i:8 * i + 8].T for i in range(n)]


def minimum_snap(t, waypoints, durations, t0: float = 0.0, yaw: float = 0.0, yaw_mode: str = 'fixed') -> Trajectory:
    """The minimum-snap spline through ``waypoints`` (:func:`snap_spline`), starting at ``t0``; before it at the
    first waypoint, after it at the last, at rest."""
    t = np.asarray(t, dtype=float)
    T = np.asarray(durations, dtype=float)
    coefficients = snap_spline(waypoints, T)
    knots = t0 + np.concatenate([[0.0], np.cumsum(T)])
    segment = np.clip(np.searchsorted(knots, t, side='right') - 1, 0, len(T) - 1)
    p, v, a = (np.empty((len(t), 3)) for _ in range(3))
    for i, c in enumerate(coefficients):
        here = segment == i
        u = np.clip((t[here] - knots[i]) / T[i], 0.0, 1.0)
        inside = ((t[here] > t0) & (t[here] < knots[-1]))[:, None]
        p[here] = np.stack([_poly(c[q], u, 0) for q in range(3)], axis=1)
        v[here] = np.where(inside, np.stack([_poly(c[q], u, 1) for q in range(3)], axis=1) / T[i], 0.0)
        a[here] = np.where(inside, np.stack([_poly(c[q], u, 2) for q in range(3)], axis=1) / T[i] ** 2, 0.0)
    return _finish(t, p, v, a, yaw, yaw_mode)


#: A rest-to-rest move's peak speed over its mean: the polynomial's slope at u = 1/2.
PEAK = 35.0 / 16.0


def segment_times(waypoints, speed: float) -> np.ndarray:
    """Durations of the legs between ``waypoints`` for a peak ``speed`` (m/s): the time a rest-to-rest move of the
    leg's length takes with that peak (PEAK x distance / speed; a spline's legs, not stopping, fly slower), 0.5 s
    at least."""
    w = np.asarray(waypoints, dtype=float)
    distance = np.linalg.norm(np.diff(w, axis=0), axis=1)
    return np.maximum(PEAK * distance / speed, 0.5)


def tour_times(waypoints, speed: float) -> np.ndarray:
    """Durations of a minimum-snap tour through ``waypoints`` whose peak speed is ``speed``: each leg's
    rest-to-rest time (:func:`segment_times`), then all slowed together by the factor the spline's peak speed
    exceeds ``speed`` by (its speeds scale as 1 / the factor). Between close or turning waypoints the spline
    overshoots the legs' rest-to-rest peak: with the legs' times alone, tours of 2.7 m/s peaked at up to 10 m/s and
    15 m/s^2 (config/px4_x500_missions_holdout.yaml)."""
    durations = segment_times(waypoints, speed)
    coefficients = snap_spline(waypoints, durations)
    u = np.linspace(0.0, 1.0, 201)
    peak = max(float(np.max(np.linalg.norm(np.stack([_poly(c[q], u, 1) for q in range(3)], axis=1), axis=1))) / T
               for c, T in zip(coefficients, durations))
    return durations * max(1.0, peak / speed)


def sequence(t, pieces) -> Trajectory:
    """Pieces [(start time, Trajectory over all of ``t``)] one after another: each holds from its start time until
    the next one's."""
    t = np.asarray(t, dtype=float)
    out = {name: np.array(getattr(pieces[0][1], name), dtype=float) for name in
           ('position', 'velocity', 'acceleration', 'yaw')}
    for begin, piece in pieces[1:]:
        after = t >= begin
        for name in out:
            out[name][after] = getattr(piece, name)[after]
    return Trajectory(t, out['position'], out['velocity'], out['acceleration'], out['yaw'], tangent(out['velocity']))
