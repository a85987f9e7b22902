"""One way to open a backend: where the episodes of a command run, in process or through ROS nodes."""
from __future__ import annotations

from contextlib import contextmanager

BACKENDS = ('inprocess', 'ros')


@contextmanager
def open_evaluator(backend: str, params, scenario, **ros):
    """Yield the evaluator for ``backend``: None in process (the caller's model evaluates), or a connected
    :class:`~dronetune_ros.nodes.ros_evaluator.RosEvaluator` over simulator and controller processes
    started for it and stopped on exit (``ros`` are :func:`~dronetune_ros.nodes.ros_evaluator.ros_backend`'s
    options: ``batch_size``, ``workers``, ``scenario_set``, ``simulator``, ``objectives``, ...)."""
    if backend == 'inprocess':
        yield None
    elif backend == 'ros':
        try:
            from .nodes.ros_evaluator import ros_backend
        except ImportError as err:
            raise ValueError(f'--backend ros needs ROS 2 (rclpy) in this environment: {err}') from None
        with ros_backend(params, scenario, **ros) as evaluator:
            yield evaluator
    else:
        raise ValueError(f'unknown backend {backend!r}; choose one of {", ".join(BACKENDS)}')
