"""The problem the reproduction optimises, evaluated in-process or through the ROS nodes."""
from __future__ import annotations

from contextlib import contextmanager

BACKENDS = ('inprocess', 'ros')


@contextmanager
def open_problem(backend: str, params, scenario, batch_size: int, workers: int = 1):
    """Yield a DroneTuningProblem whose episodes run on ``backend``.

    'ros' starts ``workers`` pair processes (simulator and controller nodes), one per CPU, for
    ``batch_size`` drones each (a generation's candidates are lockstep episodes of up to that many,
    spread over the pairs) and stops them on exit.
    """
    from ..optim.drone import DroneTuningProblem

    if backend == 'inprocess':
        yield DroneTuningProblem(params, scenario)
    elif backend == 'ros':
        try:
            from ..nodes.ros_evaluator import ros_backend
        except ImportError as err:
            raise ValueError(f'--backend ros needs ROS 2 (rclpy) in this environment: {err}') from None
        with ros_backend(params, scenario, batch_size=batch_size, workers=workers) as evaluator:
            yield DroneTuningProblem(params, scenario, evaluator=evaluator)
    else:
        raise ValueError(f'unknown backend {backend!r}; choose one of {", ".join(BACKENDS)}')
