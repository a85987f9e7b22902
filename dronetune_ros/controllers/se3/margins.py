"""Gain and phase margins of the SE(3) controller's attitude loop on each axis, linearised about hover.

About hover each body axis is ``omega_dot = u`` for the law's angular acceleration command ``u`` (its torque is
I u on the nominal inertia, the gyroscopic term vanishing); the rotors add their lag, the control step its
zero-order hold, the set's delays whole steps ``z^-d``. The law is PD on the attitude error and the rate,
``u = -kp_att e - kd_att omega``, so the loop broken at ``u`` is ``L = (kp_att G_theta + kd_att G_omega) z^-d``.
Evaluated exactly on the unit circle and read by ``stability.margins.response_margins``.
"""
from __future__ import annotations

import numpy as np

from ...stability.margins import frequency_grid, stack_margins, zoh_response
from .parameters import NAMES

AXES = ('roll', 'pitch', 'yaw')
LOOPS = ('attitude',)


def axis_loops(gains, params, dt: float, delay_steps: int = 0, motor_time_constant: float = 0.0) -> tuple:
    """Frequency grid and responses ``{axis: {'attitude': L}}`` of an se3 gain vector."""
    v = dict(zip(NAMES, np.asarray(gains, dtype=float)))
    omega = frequency_grid(dt)
    z = np.exp(1j * omega * dt)
    tau = motor_time_constant if params.rotor_model else 0.0
    loop = ((v['kp_att'] * zoh_response(omega, dt, 1.0, tau, 2) + v['kd_att'] * zoh_response(omega, dt, 1.0, tau, 1))
            * z ** -int(delay_steps))
    return omega, {axis: {'attitude': loop} for axis in AXES}


#: ``loop_margins(gains, scenario_set, conditions=None)``, ``describe(margins)`` and ``shortfall(gains,
#: scenario_set, conditions, phase, gain)`` of the se3 loops (``stability.margins.stack_margins``).
loop_margins, describe, shortfall = stack_margins(axis_loops, AXES, LOOPS, 'se3')
