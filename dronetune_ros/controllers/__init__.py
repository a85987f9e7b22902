"""Controller families of flight stacks besides the paper's Luukkonen law (``model/kernel.control``): ``px4``,
PX4's multicopter cascade, and ``ardupilot``, ArduCopter's attitude, rate and altitude controllers. Each is
a package with the same parts: ``parameters`` (the stack's names, defaults, ranges, files), ``law`` and
``kernel`` (numba), ``rollout`` (episodes, the stepwise controller), ``tuning`` (what a tuning varies) and
``margins`` (the loops' stability margins)."""
from __future__ import annotations

import importlib

from ..model.params import CONTROLLERS

#: The flight-stack families: every control law of the model's but Luukkonen's.
FAMILIES = tuple(c for c in CONTROLLERS if c != 'luukkonen')


def family(controller: str):
    """The package of the flight-stack family ``controller`` (``controllers.px4``, ...), or None for
    Luukkonen's law."""
    if controller not in FAMILIES:
        return None
    return importlib.import_module(f'{__name__}.{controller}')
