"""Controller families besides the paper's Luukkonen law (``model/kernel.control``): ``px4``, PX4's multicopter
cascade, ``ardupilot``, ArduCopter's attitude, rate, altitude and position controllers, and ``se3``, the geometric
SE(3) tracking controller. Each is
a package with the same parts: ``parameters`` (the stack's names, defaults, ranges, files), ``law`` and
``kernel`` (numba), ``rollout`` (episodes, the stepwise controller), ``tuning`` (what a tuning varies) and
``margins`` (the loops' stability margins)."""
from __future__ import annotations

import importlib

from ..model.params import CONTROLLERS

#: The controller families: every control law of the model's but Luukkonen's.
FAMILIES = tuple(c for c in CONTROLLERS if c != 'luukkonen')
#: The families that are flight stacks, with their ground stations' parameter files.
FLIGHT_STACKS = ('px4', 'ardupilot')


def family(controller: str):
    """The package of the flight-stack family ``controller`` (``controllers.px4``, ...), or None for
    Luukkonen's law."""
    if controller not in FAMILIES:
        return None
    return importlib.import_module(f'{__name__}.{controller}')
