"""Parameter declaration shared by the nodes: from the tables of :mod:`.specs`, typed, described,
and failing with the key's name.

Every node declares the whole shared model (the ``/**`` block: physical and scenario keys) so that
one parameter file serves all three, and refuses keys it does not know, so a typo in a parameter
file stops the node at start instead of being ignored.
"""
from __future__ import annotations

from dataclasses import replace

import yaml
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from ..model import QuadrotorParams, Scenario, split_config
from ..model.params import RclLoader, is_ros_standard, vehicle_keys
from ..tuning.files import ros_value
from ..scenarios import ScenarioSet, nest
from . import rcl
from .specs import MODEL, SCENARIO_PREFIX, TYPE_NAMES, Spec, kind as rcl_kind

#: ``--ros-args`` options that take a value (the value is not an argument of its own).
_WITH_VALUE = {'-r', '--remap', '--params-file', '-e', '--enclave', '--log-level', '--log-config-file',
               '--log-file-name'}


def command_line_parameters(argv) -> dict:
    """The ``-p name:=value`` parameters of the ``--ros-args`` sections of ``argv``, typed as rcl types
    them (the value is YAML), later ones winning."""
    out, ros, tokens = {}, False, iter(argv)
    for token in tokens:
        if token == '--ros-args':
            ros = True
        elif token == '--':
            ros = False
        elif ros and token in ('-p', '--param'):
            name, sep, text = next(tokens, '').partition(':=')
            if sep and name:
                out[name] = yaml.load(text, Loader=RclLoader)
        elif ros and token in _WITH_VALUE:
            next(tokens, None)
    return out


def prefer_command_line(node, argv) -> None:
    """Make ``-p`` values win over every parameter file. rcl applies a node's blocks in the order their
    names first appear, so a ``/**/optimiser`` block read after a ``/**`` block (where ``-p`` values
    go) would silently beat ``-p name:=value``; this puts the command line back on top."""
    for name, value in command_line_parameters(argv).items():
        if value is not None:
            rcl.set_parameter_override(node, name, value)


def declare(node, name: str, default, description: str, *, read_only: bool = True, constraints: str = '',
            spec=None):
    """Declare one parameter typed by ``default``; returns its value (arrays as lists of floats).

    A number with a range (``spec.range``) carries it in its descriptor, so ``ros2 param describe``
    shows it and rcl refuses a value outside it; a value of the wrong type or out of range raises
    ValueError naming the key (``spec.refusal``'s words).
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only,
                                     additional_constraints=constraints)
    kind = rcl_kind(default)
    if spec is not None and spec.range is not None and kind in (int, float):
        lo, hi = spec.range.ros_bounds(kind is int)
        if kind is int:
            descriptor.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=1)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    typed = Parameter.Type.DOUBLE_ARRAY if ros_value(default) == [] else ros_value(default)  # rclpy types [] as bytes
    try:
        value = node.declare_parameter(name, typed, descriptor).value
    except InvalidParameterTypeException:
        # rclpy keeps the values of --params-file and -p as overrides.
        given = rcl.parameter_overrides(node)[name].value
        raise ValueError(f'parameter {name!r} must be {TYPE_NAMES[kind]}, got {ros_value(given)!r}') from None
    except InvalidParameterValueException:
        raise ValueError(spec.refusal(name, ros_value(rcl.parameter_overrides(node)[name].value))) from None
    if value is None:   # a typed empty list nobody set
        return []
    return ros_value(list(value)) if not isinstance(value, (str, bool, int, float)) else value


def declare_table(node, table: dict) -> dict:
    """Declare every parameter of a table of :class:`~.specs.Spec`; returns name -> value."""
    return {name: declare(node, name, spec.default, spec.described, read_only=spec.read_only,
                          constraints=spec.rule, spec=spec) for name, spec in table.items()}


def declare_plant(node, plant: str) -> dict:
    """Declare the physics switches of ``plant`` (read-only ``<plant>.<option>``, typed by their defaults)
    and return its checked options; ValueError naming an unknown plant or a bad option.

    The option groups of the other plants one parameter file may hold (``config/plant_check.yaml``)
    are declared as given, described as unused, and logged once, so they neither stop the node nor pass unseen.
    """
    from ..plants import check_options, names, options_table
    table = options_table(plant)
    given = {name: declare(node, f'{plant}.{name}', option.default, option.described, constraints=option.rule,
                           spec=option) for name, option in table.items()}
    others = sorted(k for k in rcl.parameter_overrides(node)
                    if '.' in k and k.split('.', 1)[0] in names() and k.split('.', 1)[0] != plant)
    unused = ParameterDescriptor(description=f'option of another plant: unused by this simulator (plant {plant})',
                                 read_only=True)
    for name in others:
        node.declare_parameter(name, rcl.parameter_overrides(node)[name].value, unused)
    if others:
        node.get_logger().info(f'plant {plant}: ignoring the options of other plants ({", ".join(others)})')
    return check_options(plant, table, given)


def declare_identity(node) -> float:
    """Declare the read-only ``instance_id``: a random id of this node process, which it puts in the
    headers of its lockstep messages (an id no parameter file may set)."""
    from .messages import random_id
    if 'instance_id' in rcl.parameter_overrides(node):
        raise ValueError("parameter 'instance_id' is chosen by the node at start; remove it from the parameter file")
    return declare(node, 'instance_id', random_id(), 'random id of this process, in its lockstep message headers')


def declare_model(node) -> tuple[QuadrotorParams, Scenario, ScenarioSet]:
    """Declare the shared model keys and the scenario set (read-only) and validate them as the core does.

    A ``scenarios:`` mapping of a parameter file reaches the node as dotted parameters
    (``scenarios.n_scenarios``, ``scenarios.success.band``, ...); each is declared with the value and
    type it was given, and together they are the set (:class:`~dronetune_ros.scenarios.ScenarioSet`).
    """
    source = f'{node.get_name()} parameters'
    values = declare_table(node, {'vehicle': MODEL['vehicle']})
    try:
        figures = vehicle_keys(values)   # the vehicle's figures are the defaults of the physical keys
    except ValueError as err:
        raise ValueError(f'{source}: {err}') from None
    values.update(declare_table(node, {name: replace(spec, default=ros_value(figures[name])) if name in figures else spec
                                       for name, spec in MODEL.items() if name != 'vehicle'}))
    params, scenario = split_config(values, source=source, figures=figures)
    descriptor = ParameterDescriptor(description='scenario set (see docs/robust.md)', read_only=True)
    flat = {name: node.declare_parameter(name, override.value, descriptor).value  # the type it was given
            for name, override in list(rcl.parameter_overrides(node).items()) if name.startswith(SCENARIO_PREFIX)}
    block = nest({name: list(v) if not isinstance(v, (str, bool, int, float)) else v
                  for name, v in flat.items()}).get('scenarios', {})
    return params, scenario, ScenarioSet(block, params, scenario, source=f'{node.get_name()} parameters: scenarios')


def reject_unknown(node, partner_keys=()) -> None:
    """Raise ValueError naming the first parameter given to ``node`` that it does not declare (nor a
    node sharing its process, whose ``-p`` values reach it too, declares: ``partner_keys``)."""
    unknown = sorted(k for k in rcl.parameter_overrides(node)
                     if not node.has_parameter(k) and not is_ros_standard(k) and k not in partner_keys)
    if unknown:
        raise ValueError(f'unknown parameter {unknown[0]!r} for node {node.get_name()} '
                         f'(known: {", ".join(sorted(node.get_parameters_by_prefix("")))})')


__all__ = ['Spec', 'command_line_parameters', 'prefer_command_line', 'declare', 'declare_table', 'declare_identity',
           'declare_model', 'declare_plant', 'reject_unknown']
