"""ROS-free stability analysis of the gain sets, about hover: the closed loop's per-axis poles, damping
and linear response (``poles``), and each axis loop's gain and phase margins (``margins``)."""
from .margins import AxisLoop, axis_loops, describe, gain_set_margins, loop_conditions
from .poles import AXES, AxisPoles, axis_poles, coupling, initial_response, step_jacobian

__all__ = ['AXES', 'AxisLoop', 'AxisPoles', 'axis_loops', 'axis_poles', 'coupling', 'describe', 'gain_set_margins',
           'initial_response', 'loop_conditions', 'step_jacobian']
