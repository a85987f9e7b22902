"""The plant interface behind the simulator node: what ``BatchSimulator`` offers, as a protocol.

A plant flies n candidates x S scenarios (drone ``c * S + j`` flies candidate c in scenario j) in
lockstep with a controller: ``reset()``, then ``step(commands)`` until ``done``, then ``result()``.
States, measurements and references are in the model's convention (``frames.py``); the commands are
(thrust, tau_phi, tau_theta, tau_psi), the torques read by ``params.torque_input``. Results are
``RolloutResult``s scored by the core's objective and divergence code, so every plant's numbers mean
the same. A plant class is built as ``cls(params, scenario, n, scenarios=..., kinds=..., options=...)``
and declares its own physics switches in ``OPTIONS`` (name -> :class:`Option`); the simulator node
offers them as parameters ``<plant>.<option>``.
"""
from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from ..model import RolloutResult
from ..schema import Field


#: A plant's physics switch is a field of the one schema (a number's range is its check).
Option = Field


def _number(value, field: Field) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
            and math.isfinite(value) and (field.range is None or field.range.contains(float(value))))


def check_options(plant: str, table: dict, given: dict | None) -> dict:
    """``given`` over the defaults of ``table``, each value of its default's type; ValueError naming a bad one."""
    values = {name: option.default for name, option in table.items()}
    for name, value in (given or {}).items():
        if name not in table:
            known = ', '.join(table) or 'none'
            raise ValueError(f'{plant}.{name}: unknown option of plant {plant!r} (known: {known})')
        field = table[name]
        default, choices = field.default, field.choices
        if choices:
            ok = value in choices
        elif isinstance(default, bool):
            ok = isinstance(value, (bool, np.bool_))
        elif isinstance(default, (int, float)):
            ok = _number(value, field) and (isinstance(default, float) or float(value).is_integer())
            value = float(value) if ok and isinstance(default, float) else (int(value) if ok else value)
        elif isinstance(default, list):
            ok = isinstance(value, (list, tuple)) and len(value) == len(default) and all(_number(v, field) for v in value)
            value = [float(v) for v in value] if ok else value
        else:
            ok = False
        if not ok:
            raise ValueError(f'{plant}.{name} must be like its default {default!r} ({table[name].description}), '
                             f'got {value!r}')
        values[name] = value
    return values


@runtime_checkable
class Plant(Protocol):
    """What the simulator node (and ``dronetune validate --plant``) uses of a plant."""

    n: int                      # candidates
    n_drones: int               # candidates x scenarios
    step_index: int
    states: np.ndarray          # [N, 12] the true states
    measurements: np.ndarray    # [N, 12] what the controller may see (delayed, noisy)
    rotor_speeds: np.ndarray    # [N, 4] rad/s (zeros where the plant has no rotors)

    def reset(self) -> np.ndarray: ...                      # start every drone; returns the measurements
    def step(self, commands: np.ndarray) -> np.ndarray: ... # hold commands [N, 4] for dt; the next measurements
    def result(self) -> RolloutResult: ...                  # objectives of the finished episode
    def running_cost(self) -> np.ndarray: ...               # [N] cost so far, for displays

    @property
    def done(self) -> bool: ...

    @property
    def references(self) -> np.ndarray: ...                 # [N, NR] reference rows of the current step

    @property
    def diverged(self) -> np.ndarray: ...                   # [N]
