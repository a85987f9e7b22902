"""Mission Planner and MAVProxy parameter files (``.parm``, ``.param``), as ArduPilot's ground stations save
and load them: ``#`` comment lines, then one parameter a line, ``NAME,VALUE`` (Mission Planner) or
``NAME VALUE`` (MAVProxy, ArduPilot's Tools/Frame_params). ArduPilot keeps each value as a float32, so a
value is written as the shortest decimal that reads back as that float32: write -> read -> write gives the
same file."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from .qgc import float32

_NAME = re.compile(r'[A-Z][A-Z0-9_]{0,15}')   # ArduPilot's names: upper case, at most 16 characters


def number(value: float) -> str:
    """The shortest decimal of the float32 ArduPilot holds for ``value``."""
    return np.format_float_positional(np.float32(value), unique=True, trim='-')


def text(values: dict, comments=()) -> str:
    """The file of ``values`` (name -> number), ``NAME,VALUE`` a line; ``comments`` are lines of the header."""
    lines = [f'# {line}'.rstrip() for line in comments]
    lines += [f'{name},{number(value)}' for name, value in values.items()]
    return '\n'.join(lines) + '\n'


def read(path: Path) -> dict:
    """The parameters of a ``.parm`` file (name -> its float32 as a float); ValueError naming the line that is
    not one."""
    values = {}
    for count, line in enumerate(Path(path).read_text(errors='replace').splitlines(), 1):
        body = line.split('#', 1)[0].strip()
        if not body:
            continue
        fields = re.split(r'\s*,\s*|\s+', body)
        if len(fields) != 2:
            raise ValueError(f'{path}:{count}: a parameter line is NAME,VALUE (or NAME VALUE), got {line!r}')
        name, text_value = fields
        if not _NAME.fullmatch(name):
            raise ValueError(f'{path}:{count}: {name!r} is not an ArduPilot parameter name (A-Z, 0-9, _, at most '
                             '16 characters)')
        try:
            value = float(text_value)
        except ValueError:
            raise ValueError(f'{path}:{count}: {name}: the value must be a number, got {text_value!r}') from None
        if not np.isfinite(value) or not np.isfinite(np.float32(value)):
            raise ValueError(f'{path}:{count}: {name}: the value must be a finite float32, got {text_value!r}')
        if name in values:
            raise ValueError(f'{path}:{count}: {name} is given twice')
        values[name] = float32(value)
    return values
