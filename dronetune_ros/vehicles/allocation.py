"""Allocation from geometry: the wrench (T, tau_phi, tau_theta, tau_psi) a quadrotor's rotors make per
squared rotor speed, and its inverse, the mixer. Body frame FLU (x forward, y left, z up); thrust along
body z, so a rotor at (x, y) gives tau_phi = y f and tau_theta = -x f; a rotor spinning ccw seen from
above (spin +1) turns the body the other way, tau_psi = -spin b w^2."""
from __future__ import annotations

import numpy as np

#: The paper's ``+`` layout (Luukkonen's rotors 1-4) for arm length l: (x / l, y / l, spin).
PLUS = ((1.0, 0.0, 1.0), (0.0, -1.0, -1.0), (-1.0, 0.0, 1.0), (0.0, 1.0, -1.0))
AXES = ('thrust', 'roll torque', 'pitch torque', 'yaw torque')


def plus_layout(arm_length: float) -> tuple:
    """The flat rotors (x y spin per rotor) of the paper's ``+`` layout."""
    return tuple(v for x, y, spin in PLUS for v in (x * arm_length, y * arm_length, spin))


def matrix(rotors, thrust_coefficient: float, torque_coefficient: float) -> np.ndarray:
    """A [4, 4]: wrench = A @ w^2 for rotors given flat as (x, y, spin) per rotor."""
    r = np.asarray(rotors, dtype=float).reshape(-1, 3)
    k, b = thrust_coefficient, torque_coefficient
    return np.array([np.full(len(r), k), k * r[:, 1], -k * r[:, 0], -b * r[:, 2]])


def unreachable(A: np.ndarray) -> str | None:
    """The first wrench axis the rotors cannot command independently of the others, or None."""
    rank = np.linalg.matrix_rank(A)
    if rank == 4:
        return None
    for axis in (3, 1, 2, 0):   # yaw first: the usual mistake is spins that do not alternate
        if np.linalg.matrix_rank(np.delete(A, axis, axis=0)) == rank:
            return AXES[axis]
    return AXES[0]


def mixer(A: np.ndarray) -> np.ndarray:
    """M = A^-1: squared rotor speeds per wrench (ValueError when an axis cannot be commanded)."""
    axis = unreachable(A)
    if axis is not None:
        raise ValueError(f'rotors: this layout cannot produce {axis} independently (its allocation matrix has '
                         f'rank {np.linalg.matrix_rank(A)} of 4)')
    return np.linalg.inv(A)
