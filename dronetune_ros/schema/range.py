"""Numeric ranges of parameters: what a value must satisfy, in words and as the closed bounds of a
ROS ``ParameterDescriptor`` (``floating_point_range`` / ``integer_range``), so that ``ros2 param
describe`` shows them and rcl refuses a value outside them."""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """``low`` <= x <= ``high`` (None: unbounded), an end excluded where it is ``*_open``."""

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False

    def contains(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return self.high is None or not (value > self.high or (self.high_open and value == self.high))

    def words(self) -> str:
        """``> 0``, ``>= 1``, ``<= 3600``, ``> 0 and <= 1``: the rule as the error messages say it."""
        parts = []
        if self.low is not None:
            parts.append(f'{">" if self.low_open else ">="} {self.low:g}')
        if self.high is not None:
            parts.append(f'{"<" if self.high_open else "<="} {self.high:g}')
        return ' and '.join(parts)

    def ros_bounds(self, integer: bool) -> tuple:
        """(from_value, to_value) of the closed range ROS can state: an open end moves to the next
        representable value (the next integer, or the next double), an absent one to the type's limit."""
        if integer:
            lo = -(2 ** 63) if self.low is None else math.floor(self.low) + 1 if self.low_open else math.ceil(self.low)
            hi = 2 ** 63 - 1 if self.high is None else math.ceil(self.high) - 1 if self.high_open else math.floor(self.high)
            return int(lo), int(hi)
        lo = -math.inf if self.low is None else math.nextafter(self.low, math.inf) if self.low_open else float(self.low)
        hi = math.inf if self.high is None else math.nextafter(self.high, -math.inf) if self.high_open else float(self.high)
        return lo, hi


#: The ranges most parameters have.
POSITIVE = Range(0.0, low_open=True)
NON_NEGATIVE = Range(0.0)
AT_LEAST_ONE = Range(1)
