"""RotorPy's own ``SE3Control`` (UPenn, MIT licence) as a batch controller with the family's interface: each drone
one SE3Control instance, its gains set from an se3 gain vector, fed the measured state as RotorPy's state dict and
the reference row as its flat outputs (jerk, snap and yaw rate zero: the reference carries none), its
``cmd_thrust`` and ``cmd_moment`` the command. The reference the family's own law is checked against, and the
baseline of ``dronetune bench missions`` on the RotorPy plant."""
from __future__ import annotations

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control

from ...model.arrays import reference_rows
from ...model.reference import AX, PSI, VX, X, Z
from ...plants import frames
from .parameters import NAMES


def quad_params(params) -> dict:
    """What SE3Control reads of a vehicle (its mass and inertia; the rest only builds its unused allocator)."""
    from ...plants.rotorpy import rotor_layout
    p = {'rotors': params.rotors, 'arm_length': params.arm_length}
    return {'mass': params.mass, 'Ixx': params.inertia[0], 'Iyy': params.inertia[1], 'Izz': params.inertia[2],
            'Ixy': 0.0, 'Ixz': 0.0, 'Iyz': 0.0, 'c_Dx': 0.0, 'c_Dy': 0.0, 'c_Dz': 0.0, 'num_rotors': 4,
            **rotor_layout(p), 'rotor_speed_min': params.rotor_speed_min, 'rotor_speed_max': params.rotor_speed_max,
            'k_eta': params.thrust_coefficient, 'k_m': params.torque_coefficient, 'k_d': 0.0, 'k_z': 0.0,
            'k_flap': 0.0, 'tau_m': 0.0}


def controller(params, gains) -> SE3Control:
    """An SE3Control of the vehicle ``params`` with the gain vector ``gains`` (RotorPy's attributes set)."""
    v = dict(zip(NAMES, np.asarray(gains, dtype=float)))
    out = SE3Control({**quad_params(params), 'kp_att': v['kp_att'], 'kd_att': v['kd_att']})
    out.kp_pos = np.array([v['kp_pos_x'], v['kp_pos_y'], v['kp_pos_z']])
    out.kd_pos = np.array([v['kd_pos_x'], v['kd_pos_y'], v['kd_pos_z']])
    out.g = params.gravity
    return out


def command(control: SE3Control, measured, ref) -> np.ndarray:
    """(thrust, body torques) RotorPy's controller gives for one measured model state and reference row."""
    p, v, q, w = frames.rigid_body(np.asarray(measured, dtype=float)[None])
    state = {'x': p[0], 'v': v[0], 'q': q[0], 'w': w[0]}
    flat = {'x': np.array([ref[X], ref[X + 1], ref[Z]]), 'x_dot': ref[VX:VX + 3],
            'x_ddot': ref[AX:AX + 3], 'x_dddot': np.zeros(3), 'x_ddddot': np.zeros(3), 'yaw': ref[PSI], 'yaw_dot': 0.0}
    out = control.update(0.0, state, flat)
    return np.array([out['cmd_thrust'], *out['cmd_moment']])


class BatchController:
    """RotorPy's SE3Control for a batch (``repeat`` drones per gain vector), ``compute(measurements, references)``
    as the family's stepwise controller takes them."""

    def __init__(self, params, scenario, gains, repeat: int = 1):
        g = np.atleast_2d(np.asarray(gains, dtype=float))
        self._controls = [controller(params, row) for row in g for _ in range(int(repeat))]
        self._ref = np.array(scenario.reference)

    def reset(self) -> None:
        """SE3Control keeps no state."""

    def compute(self, measurements, references=None) -> np.ndarray:
        n = len(self._controls)
        refs = reference_rows(np.tile(self._ref, (n, 1)) if references is None else references)
        return np.array([command(c, m, r) for c, m, r in zip(self._controls, measurements, refs)])
