"""ROS-free stability analysis of the gain sets: per-axis margins of the loop linearised about hover."""
from .margins import AxisLoop, axis_loops, describe, gain_set_margins, loop_conditions

__all__ = ['AxisLoop', 'axis_loops', 'describe', 'gain_set_margins', 'loop_conditions']
