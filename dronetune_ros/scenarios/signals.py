"""The time signals of a scenario, drawn ahead of time: reference profiles, wind, sensor noise.

Everything comes from the generator it is given (seeded per scenario by ``spec.py``), never from
the clock, so the fused rollout, the stepwise simulator and a later ROS run see the same numbers.

Wind = mean + Dryden turbulence + 1-cos gusts. The turbulence follows the low-altitude Dryden
model of MIL-F-8785C (MIL-HDBK-1797): sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w /
(0.177 + 0.000823 h)^0.4, L_w = h, L_u = L_v = h / (0.177 + 0.000823 h)^1.2 (h and L in feet),
shaped by H_u = 1 / (1 + tau s) and H_v = H_w = (1 + sqrt(3) tau s) / (1 + tau s)^2 with
tau = L / V, frozen turbulence carried past the hovering drone at the mean wind speed V (at
least ``MIN_AIRSPEED``). The filters are discretised exactly (Van Loan) and start in their
stationary distribution, so every sample has the Dryden variance. A discrete gust is the 1-cos
shape of CS-25.341: U/2 (1 - cos(2 pi (t - t0) / D)) for t0 <= t <= t0 + D.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.linalg import cholesky, expm, solve_continuous_lyapunov

FEET = 0.3048
#: Mean wind speed (m/s) below which the turbulence is carried past the drone at this speed.
MIN_AIRSPEED = 1.0
AXES = ('phi', 'theta', 'psi', 'z')


def reference(base, moves, times) -> np.ndarray:
    """Setpoints [len(times), 4] of ``base`` (phi_d, theta_d, psi_d, z_d) plus the ``moves``.

    A move is (axis index, start s, ramp s, change): the setpoint of that axis changes by
    ``change`` linearly over ``ramp`` seconds from ``start`` (a step when ramp is 0).
    """
    ref = np.tile(np.asarray(base, dtype=float), (len(times), 1))
    for axis, start, ramp, change in moves:
        if ramp > 0.0:
            ref[:, axis] += change * np.clip((times - start) / ramp, 0.0, 1.0)
        else:
            ref[:, axis] += np.where(times >= start, change, 0.0)
    return ref


def dryden_parameters(w20: float, altitude: float) -> tuple:
    """((sigma_u, sigma_v, sigma_w) in m/s, (L_u, L_v, L_w) in m) of the low-altitude Dryden model."""
    h = altitude / FEET
    sigma_w = 0.1 * w20
    sigma_uv = sigma_w / (0.177 + 0.000823 * h) ** 0.4
    length_uv = h / (0.177 + 0.000823 * h) ** 1.2 * FEET
    return (sigma_uv, sigma_uv, sigma_w), (length_uv, length_uv, altitude)


def _shaping_filter(order: int, tau: float):
    """(F, G, H) of the Dryden shaping filter of ``order`` 1 or 2, with unit stationary output variance."""
    if order == 1:
        F, G, H = np.array([[-1.0 / tau]]), np.array([[1.0]]), np.array([[1.0]])
    else:
        F = np.array([[0.0, 1.0], [-1.0 / tau ** 2, -2.0 / tau]])
        G, H = np.array([[0.0], [1.0]]), np.array([[1.0, math.sqrt(3.0) * tau]])
    P = solve_continuous_lyapunov(F, -G @ G.T)
    return F, G, H / math.sqrt(float((H @ P @ H.T)[0, 0])), P


def _filtered_noise(rng, order: int, tau: float, steps: int, dt: float) -> np.ndarray:
    """``steps`` samples of unit-variance Dryden-shaped noise, started in the stationary distribution."""
    F, G, H, P = _shaping_filter(order, tau)
    n = F.shape[0]
    # Van Loan: exp([[-F, G G^T], [0, F^T]] dt) = [[., Phi^-1 Q], [0, Phi^T]].
    M = expm(np.block([[-F, G @ G.T], [np.zeros((n, n)), F.T]]) * dt)
    phi = M[n:, n:].T
    q = phi @ M[:n, n:]
    x0 = cholesky(P, lower=True) @ rng.standard_normal(n)
    kicks = rng.standard_normal((steps, n)) @ cholesky(0.5 * (q + q.T), lower=True).T
    return _propagate(phi, kicks, x0, H[0])


@njit(cache=True)
def _propagate(phi, kicks, x, h):
    """Outputs h . x_k of x_{k+1} = phi x_k + kicks_k."""
    n = x.shape[0]
    x, nxt, out = x.copy(), np.empty(n), np.empty(kicks.shape[0])
    for k in range(kicks.shape[0]):
        y = 0.0
        for i in range(n):
            y += h[i] * x[i]
        out[k] = y
        for i in range(n):
            v = kicks[k, i]
            for j in range(n):
                v += phi[i, j] * x[j]
            nxt[i] = v
        x, nxt = nxt, x
    return out


def wind(rng_turbulence, spec, steps: int, dt: float) -> np.ndarray:
    """Air velocity (x, y, z) [steps, 3] at the start of every control step of a scenario ``spec``."""
    times = np.arange(steps) * dt
    heading = np.array([math.cos(spec.wind_direction), math.sin(spec.wind_direction)])
    out = np.zeros((steps, 3))
    out[:, :2] = spec.wind_speed * heading
    out[:, 2] = spec.wind_vertical
    if spec.turbulence > 0.0:
        sigmas, lengths = dryden_parameters(spec.turbulence, spec.turbulence_altitude)
        airspeed = max(spec.wind_speed, MIN_AIRSPEED)
        u, v, w = (sigma * _filtered_noise(rng_turbulence, 1 if c == 0 else 2, length / airspeed, steps, dt)
                   for c, (sigma, length) in enumerate(zip(sigmas, lengths)))
        across = np.array([-heading[1], heading[0]])
        out[:, :2] += np.outer(u, heading) + np.outer(v, across)
        out[:, 2] += w
    for start, duration, amplitude, direction in spec.gusts:
        inside = (times >= start) & (times <= start + duration)
        shape = 0.5 * amplitude * (1.0 - np.cos(2.0 * math.pi * (times - start) / duration))
        out[inside, 0] += shape[inside] * math.cos(direction)
        out[inside, 1] += shape[inside] * math.sin(direction)
    return out


def sensor_noise(rng, sigma, bias, steps: int) -> np.ndarray:
    """Noise [steps, 8] added to what the controller measures: bias + sigma * N(0, 1) per channel."""
    sigma, bias = np.asarray(sigma, dtype=float), np.asarray(bias, dtype=float)
    return bias + sigma * rng.standard_normal((steps, len(sigma)))
