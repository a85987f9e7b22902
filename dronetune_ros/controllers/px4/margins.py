"""Gain and phase margins of PX4's rate loop and attitude loop on each axis, linearised about hover.

About hover each body axis is ``omega_dot = g u`` for the normalised torque ``u``: ``g`` is the rotors'
torque per unit of the axis's normalised command (PX4's mix of the vehicle's rotors, each rotor's speed
spread over its range, thrust ``k w^2`` linearised at the hover speed) over the axis's inertia. The
rotors add their lag ``1 / (tau s + 1)``, the control step its zero-order hold, and the set's delays
whole steps ``z^-d``. The law as ``law.control`` runs it: the rate measured through the gyro's biquad
``F(z)``, ``u = (P + I dt / (z - 1)) (r - F omega) - D A(z) (1 - 1/z) / dt F omega + FF r``
(``A`` PX4's first-order D-term filter, the integrator used before its update), so the rate loop broken
at the torque command is ``L_rate = ((P + I dt / (z - 1)) + D A (1 - 1/z) / dt) F G_omega z^-d``; the
attitude loop, broken at the rate setpoint with the rate loop closed, is
``L_att = P_att (P + I dt / (z - 1) + FF) G_theta z^-d / (1 + L_rate)``. Their frequency responses are
evaluated exactly on the unit circle and read by ``stability.margins.response_margins``.
"""
from __future__ import annotations

import math

import numpy as np

from ...stability.margins import frequency_grid, stack_margins, zoh_response
from ...vehicles import allocation
from ..filters import biquad, biquad_response, low_pass_response
from .parameters import NAMES, _rotors, alpha, normalised_allocation

AXES = ('roll', 'pitch', 'yaw')
LOOPS = ('rate', 'attitude')


def torque_gains(params) -> np.ndarray:
    """Angular acceleration (rad/s^2) per unit of normalised roll, pitch and yaw torque about hover."""
    rotors = _rotors(params)
    mix, _ = normalised_allocation(params)
    A = allocation.matrix(rotors.ravel(), params.thrust_coefficient, params.torque_coefficient)   # wrench per w^2
    hover = math.sqrt(params.mass * params.gravity / (params.thrust_coefficient * len(rotors)))
    span = params.rotor_speed_max - params.rotor_speed_min
    dw2 = 2.0 * hover * span * mix[:, :3]          # d(w^2) per unit normalised torque, [rotor, axis]
    torque = A[1:4] @ dw2                          # [torque axis, command axis]
    return np.abs(np.diag(torque)) / np.asarray(params.inertia)


def axis_loops(gains, params, dt: float, delay_steps: int = 0, motor_time_constant: float = 0.0) -> dict:
    """Frequency grid and responses ``{axis: {'rate': L_rate, 'attitude': L_att}}`` of a px4 gain vector."""
    v = dict(zip(NAMES, np.asarray(gains, dtype=float)))
    omega = frequency_grid(dt)
    z = np.exp(1j * omega * dt)
    tau = motor_time_constant if params.rotor_model else 0.0
    gyro = biquad_response(biquad(v['IMU_GYRO_CUTOFF'], 1.0 / dt), z)
    d_filter = low_pass_response(alpha(v['IMU_DGYRO_CUTOFF'], dt), z)
    delay = z ** -int(delay_steps)
    out = {}
    for axis, name, g in zip(AXES, ('ROLL', 'PITCH', 'YAW'), torque_gains(params)):
        k = v[f'MC_{name}RATE_K']
        p, i, d, ff = k * v[f'MC_{name}RATE_P'], k * v[f'MC_{name}RATE_I'], k * v[f'MC_{name}RATE_D'], v[f'MC_{name}RATE_FF']
        pi = p + i * dt / (z - 1.0)
        rate = (pi + d * d_filter * (1.0 - 1.0 / z) / dt) * gyro * zoh_response(omega, dt, g, tau, 1) * delay
        outer = v[f'MC_{name}_P']   # the yaw P over the yaw weight, times the weight of a pure yaw error
        attitude = outer * (pi + ff) * zoh_response(omega, dt, g, tau, 2) * delay / (1.0 + rate)
        out[axis] = {'rate': rate, 'attitude': attitude}
    return omega, out


#: ``loop_margins(gains, scenario_set, conditions=None)``, ``describe(margins)`` and ``shortfall(gains,
#: scenario_set, conditions, phase, gain)`` of the px4 loops (``stability.margins.stack_margins``).
loop_margins, describe, shortfall = stack_margins(axis_loops, AXES, LOOPS, 'px4')
