"""Plants by name: Python entry points of the group ``dronetune_ros.plants`` (so a third party's
package adds one by declaring ``[project.entry-points."dronetune_ros.plants"] name = "pkg.mod:Class"``),
with this package's own three also found in a source tree that was never installed.
"""
from __future__ import annotations

from importlib import metadata

from ..model import QuadrotorParams, Scenario, ScenarioArrays, read_param_file

GROUP = 'dronetune_ros.plants'
#: This package's plants, as its setup.py declares them.
BUILTIN = {'model': 'dronetune_ros.plants.model:ModelPlant',
           'mujoco': 'dronetune_ros.plants.mujoco:MujocoPlant',
           'rotorpy': 'dronetune_ros.plants.rotorpy:RotorPyPlant'}
#: What a plant of this package needs beyond the core (the ``plants`` extra).
_NEEDS = {'mujoco': 'mujoco', 'rotorpy': 'rotorpy'}


def entry_points() -> dict:
    """name -> entry point of every plant installed (this package's first)."""
    found = {name: metadata.EntryPoint(name, value, GROUP) for name, value in BUILTIN.items()}
    found.update({ep.name: ep for ep in metadata.entry_points(group=GROUP)})
    return found


def names() -> tuple:
    return tuple(entry_points())


def plant_class(name: str):
    """The plant class called ``name``; ValueError naming the plant and what is missing."""
    found = entry_points()
    if name not in found:
        raise ValueError(f'plant must be one of {", ".join(found)}, got {name!r}')
    try:
        return found[name].load()
    except ImportError as err:
        need = _NEEDS.get(name, err.name)
        raise ValueError(f"plant {name!r} needs the {need} package ({err}): pip install 'dronetune_ros[plants]'") \
            from None


def make_plant(name: str, params: QuadrotorParams | None, scenario: Scenario | None, n: int, *,
               scenarios: ScenarioArrays | None = None, kinds=('iae',), options: dict | None = None):
    """Build plant ``name`` for n candidates (x the scenarios of ``scenarios``, if given), the way the
    simulator node builds ``BatchSimulator(params, scenario, n, scenarios=...)`` today."""
    return plant_class(name)(params, scenario, n, scenarios=scenarios, kinds=kinds, options=options)


def options_table(name: str) -> dict:
    """The physics switches of plant ``name``: option -> :class:`~.protocol.Option` (for node parameters)."""
    return dict(getattr(plant_class(name), 'OPTIONS', {}))


def block_options(block: dict, name: str, where: str = 'simulator') -> dict:
    """Plant ``name``'s options in one simulator block, nested (``rotorpy: {aero: false}``) or dotted
    (``rotorpy.aero: false``) as a node reads them; ValueError if the group is not a mapping."""
    group = block.get(name, {})
    if not isinstance(group, dict):
        raise ValueError(f'{where}.{name} must be a mapping of plant options, got {group!r}')
    return {**group, **{key[len(name) + 1:]: value for key, value in block.items() if key.startswith(name + '.')}}


def plant_options(path, name: str) -> dict:
    """Plant ``name``'s options in a parameter file: the ``<name>`` group of its simulator blocks (any
    namespace), as :func:`block_options` reads one."""
    found = {}
    for node, block in read_param_file(path).items():
        if node.rsplit('/', 1)[-1] == 'simulator':
            found.update(block_options(block, name, f'{path}: {node}'))
    return found
