"""Frames and attitude conventions between the model's state and a rigid-body simulator's, vectorised over drones.

The model's state is (x, y, z, vx, vy, vz, phi, theta, psi, dphi, dtheta, dpsi): world frame z up,
ZYX Euler angles (R = Rz(psi) Ry(theta) Rx(phi), body to world) and their rates. Rigid-body
simulators keep a unit quaternion and the body rates omega = W(eta) eta_dot, with Luukkonen's

    W = [[1, 0, -s_theta], [0, c_phi, s_phi c_theta], [0, -s_phi, c_phi c_theta]].

Quaternions here are (x, y, z, w), scipy's and RotorPy's order (MuJoCo's is w first).
"""
from __future__ import annotations

import numpy as np


def _trig(eta):
    eta = np.asarray(eta, dtype=float)
    return np.sin(eta[..., 0]), np.cos(eta[..., 0]), np.sin(eta[..., 1]), np.cos(eta[..., 1])


def body_rates(eta, eta_dot) -> np.ndarray:
    """omega = W(eta) eta_dot, [N, 3]."""
    sp, cp, st, ct = _trig(eta)
    d = np.asarray(eta_dot, dtype=float)
    return np.stack([d[..., 0] - st * d[..., 2], cp * d[..., 1] + sp * ct * d[..., 2],
                     -sp * d[..., 1] + cp * ct * d[..., 2]], axis=-1)


def euler_rates(eta, omega) -> np.ndarray:
    """eta_dot = W(eta)^-1 omega, [N, 3]."""
    sp, cp, st, ct = _trig(eta)
    w = np.asarray(omega, dtype=float)
    v = (sp * w[..., 1] + cp * w[..., 2]) / ct
    return np.stack([w[..., 0] + st * v, cp * w[..., 1] - sp * w[..., 2], v], axis=-1)


def body_torques(eta, tau, body) -> np.ndarray:
    """The torques about the body axes [N, 3] that a command's ``tau`` [N, 3] stands for.

    ``body`` (per drone, or one flag): tau is a body torque already (``torque_input: body``);
    else tau is the generalised force on the Euler angles (``euler``), and the body torque that
    does the same virtual work is W(eta)^-T tau.
    """
    sp, cp, st, ct = _trig(eta)
    t = np.asarray(tau, dtype=float)
    tan, sec = st / ct, 1.0 / ct
    mapped = np.stack([t[..., 0], sp * tan * t[..., 0] + cp * t[..., 1] + sp * sec * t[..., 2],
                       cp * tan * t[..., 0] - sp * t[..., 1] + cp * sec * t[..., 2]], axis=-1)
    return np.where(np.asarray(body, dtype=bool)[..., None], t, mapped)


def quaternion(eta) -> np.ndarray:
    """(x, y, z, w) unit quaternions [N, 4] of ZYX Euler angles [N, 3]."""
    eta = np.asarray(eta, dtype=float)
    h = 0.5 * eta
    sr, cr, sp, cp, sy, cy = np.sin(h[..., 0]), np.cos(h[..., 0]), np.sin(h[..., 1]), np.cos(h[..., 1]), \
        np.sin(h[..., 2]), np.cos(h[..., 2])
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy], axis=-1)


def euler(q, psi_near=None) -> np.ndarray:
    """ZYX Euler angles [N, 3] of (x, y, z, w) quaternions [N, 4] (normalised here).

    Yaw comes out in (-pi, pi]; with ``psi_near`` [N] it is moved by whole turns to the value
    nearest to it, so that a yaw followed step by step stays continuous as the model's does.
    """
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    phi = np.arctan2(2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
    theta = -np.arcsin(np.clip(2.0 * (x * z - w * y), -1.0, 1.0))
    psi = np.arctan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))
    if psi_near is not None:
        psi = psi + 2.0 * np.pi * np.round((np.asarray(psi_near, dtype=float) - psi) / (2.0 * np.pi))
    return np.stack([phi, theta, psi], axis=-1)


def rigid_body(states):
    """(position, velocity, quaternion, body rates) of model states [N, 12]."""
    s = np.asarray(states, dtype=float)
    return s[:, 0:3].copy(), s[:, 3:6].copy(), quaternion(s[:, 6:9]), body_rates(s[:, 6:9], s[:, 9:12])


def model_states(position, velocity, q, omega, psi_near=None) -> np.ndarray:
    """Model states [N, 12] of rigid-body states (world position and velocity, (x, y, z, w), body rates)."""
    eta = euler(q, psi_near)
    return np.concatenate([np.asarray(position, dtype=float), np.asarray(velocity, dtype=float), eta,
                           euler_rates(eta, omega)], axis=-1)
