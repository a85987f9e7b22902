"""One parameter, declared once: what every table of the project (node parameters, the model block,
scenario keys, plant options, algorithm settings, vehicle files) is made of."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .range import Range


@dataclass(frozen=True)
class Field:
    """A parameter: its ``default`` (whose type is the parameter's: bool, int, float, str, or a list of
    numbers), a one-line ``description``, its ``unit``, a numeric ``range`` (each element of a list),
    ``choices`` (of a string), a list's ``length`` (None: any, non-empty), whether it is ``read_only``
    once a node runs, and ``constraints``: a rule in words where no range or choice says it."""

    default: object
    description: str
    unit: str = ''
    range: Range | None = None
    choices: tuple = ()
    length: int | None = None
    read_only: bool = True
    constraints: str = ''

    @property
    def rule(self) -> str:
        """The rule in words: the constraints given, else the choices and the range."""
        if self.constraints:
            return self.constraints
        parts = ['one of ' + ', '.join(map(str, self.choices))] if self.choices else []
        if self.range is not None:
            parts.append(self.range.words())
        return '; '.join(parts)

    @property
    def described(self) -> str:
        """The description with its unit, as ``--help``, the docs and a ParameterDescriptor show it."""
        return f'{self.description}, {self.unit}' if self.unit else self.description

    def refusal(self, name: str, value) -> str:
        """The one line that refuses ``value`` for parameter ``name``."""
        return f'parameter {name!r} must be {self.rule}, got {value!r}'

    def check(self, where: str, value):
        """``value`` converted to the field's type, or ValueError ``<where> must be ..., got ...``."""
        kind = type(self.default)
        if kind is list or kind is tuple:
            try:
                out = [float(v) for v in value]
            except (TypeError, ValueError):
                raise ValueError(f'{where} must be a list of numbers, got {value!r}') from None
            if isinstance(value, (str, bytes)) or not out or not np.all(np.isfinite(out)):
                raise ValueError(f'{where} must be a non-empty list of finite numbers, got {value!r}')
            if self.length is not None and len(out) != self.length:
                raise ValueError(f'{where} must be a list of {self.length} numbers, got {value!r}')
            values = out
        elif kind is bool:
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f'{where} must be true or false, got {value!r}')
            return bool(value)
        elif kind is str:
            if self.choices and value not in self.choices:
                raise ValueError(f'{where} must be one of {", ".join(self.choices)}; got {value!r}')
            if not isinstance(value, str):
                raise ValueError(f'{where} must be a string, got {value!r}')
            return value
        else:
            ok = isinstance(value, (int, np.integer)) if kind is int else isinstance(value, (int, float, np.number))
            if isinstance(value, (bool, np.bool_)) or not ok or not math.isfinite(value):
                raise ValueError(f'{where} must be {"an integer" if kind is int else "a number"}, got {value!r}')
            out = kind(value)
            values = [out]
        if self.range is not None and not all(self.range.contains(v) for v in values):
            raise ValueError(f'{where} must be {self.range.words()}, got {value!r}')
        return out
