"""The one declarative schema, ROS-free: every parameter the project accepts is a :class:`Field`
(default and so type, description, unit, range, choices, length, writability), and every check,
``ParameterDescriptor``, ``--help`` line and docs table is made from it. See docs/architecture.md,
"Adding a parameter"."""
from .field import Field
from .range import AT_LEAST_ONE, NON_NEGATIVE, POSITIVE, Range

__all__ = ['AT_LEAST_ONE', 'NON_NEGATIVE', 'POSITIVE', 'Field', 'Range']
