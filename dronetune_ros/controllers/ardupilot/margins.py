"""Gain and phase margins of ArduCopter's rate loop and angle loop on each axis, linearised about hover.

About hover each body axis is ``omega_dot = g u`` for the rate PID's motor output ``u``: ``g`` is the
rotors' torque per unit of the axis's input (AP_MotorsMatrix's factors, the thrust curve's slope at the
hover throttle, the spin range, each rotor's speed spread over its range, thrust ``k w^2`` linearised at
hover) over the axis's inertia. The rotors add their lag, the control step its zero-order hold, the set's
delays whole steps ``z^-d``. The law as ``law.control`` runs it: the gyro through its biquad ``F(z)``; the
error through the FLTE filter ``E(z)``, the integrator updated before it is used, the derivative of the
filtered error through the FLTD filter ``D(z)``: ``C = E (P + I dt z / (z - 1) + D D(z) (1 - 1/z) / dt)``, so
the rate loop broken at the motor input is ``L_rate = C F G_omega z^-d``. The angle loop, broken at the rate
target with the rate loop closed, has the angle P on its linear part and the fast loop's one step: the
rate target of a step is followed by the next step's rate PIDs, ``L_att = P_ang z^-1 T (C + FF)
G_theta z^-d / (1 + L_rate)`` with the FLTT filter ``T(z)``. Evaluated exactly on the unit circle and read
by ``stability.margins.response_margins``.
"""
from __future__ import annotations

import math

import numpy as np

from ...stability.margins import frequency_grid, stack_margins, zoh_response
from ...vehicles import allocation
from ..filters import biquad, biquad_response, low_pass_response
from .parameters import NAMES, _rotors, factors, lowpass_alpha

AXES = ('roll', 'pitch', 'yaw')
LOOPS = ('rate', 'attitude')
_PREFIX = ('RLL', 'PIT', 'YAW')


def torque_gains(gains, params) -> np.ndarray:
    """Angular acceleration (rad/s^2) per unit of roll, pitch and yaw motor input about hover."""
    v = dict(zip(NAMES, np.asarray(gains, dtype=float)))
    rotors = _rotors(params)
    A = allocation.matrix(rotors.ravel(), params.thrust_coefficient, params.torque_coefficient)
    hover = math.sqrt(params.mass * params.gravity / (params.thrust_coefficient * len(rotors)))
    span = params.rotor_speed_max - params.rotor_speed_min
    spin = v['MOT_SPIN_MAX'] - v['MOT_SPIN_MIN']
    x = min(max(((hover - params.rotor_speed_min) / span - v['MOT_SPIN_MIN']) / spin, 0.0), 1.0)
    slope = (1.0 - v['MOT_THST_EXPO']) + 2.0 * v['MOT_THST_EXPO'] * x   # thrust per actuator of the curve
    dw2 = 2.0 * hover * span * spin / slope * factors(params).T          # d(w^2) per unit input, [rotor, axis]
    return np.abs(np.diag(A[1:4] @ dw2)) / np.asarray(params.inertia)


def axis_loops(gains, params, dt: float, delay_steps: int = 0, motor_time_constant: float = 0.0) -> tuple:
    """Frequency grid and responses ``{axis: {'rate': L_rate, 'attitude': L_att}}`` of an ardupilot gain vector."""
    v = dict(zip(NAMES, np.asarray(gains, dtype=float)))
    omega = frequency_grid(dt)
    z = np.exp(1j * omega * dt)
    tau = motor_time_constant if params.rotor_model else 0.0
    gyro = biquad_response(biquad(v['INS_GYRO_FILTER'], 1.0 / dt), z)
    delay = z ** -int(delay_steps)
    out = {}
    for axis, name, g in zip(AXES, _PREFIX, torque_gains(gains, params)):
        k = {key: v[f'ATC_RAT_{name}_{key}'] for key in ('P', 'I', 'D', 'FF', 'FLTT', 'FLTE', 'FLTD')}
        error = low_pass_response(lowpass_alpha(k['FLTE'], dt), z)
        deriv = low_pass_response(lowpass_alpha(k['FLTD'], dt), z)
        target = low_pass_response(lowpass_alpha(k['FLTT'], dt), z)
        pid = error * (k['P'] + k['I'] * dt * z / (z - 1.0) + k['D'] * deriv * (1.0 - 1.0 / z) / dt)
        rate = pid * gyro * zoh_response(omega, dt, g, tau, 1) * delay
        attitude = (v[f'ATC_ANG_{name}_P'] / z * target * (pid + k['FF']) * zoh_response(omega, dt, g, tau, 2) * delay
                    / (1.0 + rate))
        out[axis] = {'rate': rate, 'attitude': attitude}
    return omega, out


#: ``loop_margins(gains, scenario_set, conditions=None)``, ``describe(margins)`` and ``shortfall(gains,
#: scenario_set, conditions, phase, gain)`` of the ardupilot loops (``stability.margins.stack_margins``).
loop_margins, describe, shortfall = stack_margins(axis_loops, AXES, LOOPS, 'ardupilot')
