"""QGroundControl's parameter files (``.params``), as its "Save to file" writes them and "Load from file"
reads them: ``#`` comment lines, then one parameter a line, tab-separated ``Vehicle-Id Component-Id Name
Value Type`` with MAVLink's MAV_PARAM_TYPE codes (9 REAL32, 6 INT32). PX4 keeps each value as a float32,
so a value is written as the float32 the vehicle will hold, with 18 decimals as QGC writes it, and
read as that float32 again: write -> read -> write gives the same file."""
from __future__ import annotations

from pathlib import Path

import numpy as np

#: MAV_PARAM_TYPE codes of the values a PX4 parameter takes.
REAL32, INT32 = 9, 6
HEADER = 'Vehicle-Id Component-Id Name Value Type'


def float32(value: float) -> float:
    """The double that PX4's float32 parameter holds for ``value``."""
    return float(np.float32(value))


def text(values: dict, comments=(), vehicle_id: int = 1, component_id: int = 1) -> str:
    """The file of ``values`` (name -> number); ``comments`` are lines of the header."""
    lines = [f'# {line}'.rstrip() for line in comments] + ['#', f'# {HEADER}']
    for name, value in values.items():
        lines.append(f'{vehicle_id}\t{component_id}\t{name}\t{float32(value):.18f}\t{REAL32}')
    return '\n'.join(lines) + '\n'


def write(path: Path, values: dict, comments=(), vehicle_id: int = 1, component_id: int = 1) -> Path:
    """Write the file of ``values`` to ``path`` (see :func:`text`)."""
    path = Path(path)
    path.write_text(text(values, comments, vehicle_id, component_id))
    return path


def read(path: Path) -> dict:
    """The parameters of a ``.params`` file (name -> its float32 as a float); ValueError naming the line that is not one."""
    values = {}
    for number, line in enumerate(Path(path).read_text(errors='replace').splitlines(), 1):
        if not line.strip() or line.lstrip().startswith('#'):
            continue
        fields = line.split('\t')
        if len(fields) != 5:
            raise ValueError(f'{path}:{number}: a parameter line has 5 tab-separated fields ({HEADER}), '
                             f'got {line!r}')
        _, _, name, text, kind = fields
        try:
            value, code = float(text), int(kind)
        except ValueError:
            raise ValueError(f'{path}:{number}: {name}: value and type must be numbers, got {text!r} and '
                             f'{kind!r}') from None
        if code not in (REAL32, INT32):
            raise ValueError(f'{path}:{number}: {name}: type must be {REAL32} (REAL32) or {INT32} (INT32), got {code}')
        if name in values:
            raise ValueError(f'{path}:{number}: {name} is given twice')
        values[name] = float32(value)
    return values
