"""ROS-free analysis of a tuned controller: the closed loop linearised about hover."""
from .closed_loop import AXES, AxisPoles, axis_poles, coupling, initial_response, step_jacobian

__all__ = ['AXES', 'AxisPoles', 'axis_poles', 'coupling', 'initial_response', 'step_jacobian']
