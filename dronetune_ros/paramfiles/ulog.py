"""The parameters stored in a PX4 flight log (ULog, read with PX4's pyulog): the values the vehicle flew
with when the log began, each the float32 PX4 holds."""
from __future__ import annotations

from pathlib import Path

from .qgc import float32


def read(path) -> dict:
    """Name -> value of the log's parameters at its start; ValueError in one line naming a file that is not a
    ULog or holds no parameters (a log cut short before them)."""
    from pyulog import ULog
    from pyulog.core import ULogException
    path = Path(path)
    try:
        log = ULog(str(path), [], True)   # no data messages: the definitions and parameters alone
    except ULogException as err:
        raise ValueError(f'{path}: not a PX4 ULog ({err})') from None
    except OSError as err:
        raise ValueError(f'{path}: cannot read it ({err.strerror or err})') from None
    if not log.initial_parameters:
        raise ValueError(f'{path}: the log holds no parameters (cut short before them, or not written by PX4)')
    return {name: float32(value) for name, value in log.initial_parameters.items()}
