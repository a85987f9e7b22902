"""The optimiser node: runs a tuning (:class:`dronetune_ros.run.Tuning`) and reports it over ROS.

Parameters: ``algorithm`` and that algorithm's own (population_size, iterations, ...), ``seed``,
``lower_bounds``/``upper_bounds``/``initial_gains`` (GAIN_NAMES order), ``selection`` (knee or
weighted), ``output_dir``/``run_id``/``resume``, ``backend`` (ros: episodes on the simulator and
controller nodes; inprocess: the model in this process), ``episode_timeout``, ``max_retries``,
``startup_timeout``, and the shared model block. Publishes ``optimiser/progress``
(diagnostic_msgs/DiagnosticStatus) and ``optimiser/pareto_front`` after every generation.
"""
from __future__ import annotations

import math
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from ..run import Tuning, TuningSettings, eta_seconds
from .messages import FRONT, pack
from .parameters import declare, declare_model, declare_table, reject_unknown
from .ros_evaluator import EpisodeError, RosEvaluator
from .runtime import NamespaceGuard, Spinner, run_node
from .simulator import RESULT_QOS
from .specs import OPTIMISER, check_optimiser, optimiser_table

class OptimiserNode(Node):
    """Thin ROS shell around a :class:`Tuning` with a ROS or in-process evaluator."""

    def __init__(self):
        super().__init__('optimiser')
        self.params, self.scenario = declare_model(self)
        algorithm = declare(self, 'algorithm', OPTIMISER['algorithm'].default, OPTIMISER['algorithm'].description)
        table = optimiser_table(algorithm)
        record = {'algorithm': algorithm, **declare_table(self, {k: v for k, v in table.items() if k != 'algorithm'})}
        reject_unknown(self)
        check_optimiser(record)
        self.record = record
        self.settings = TuningSettings.from_parameters(record, self.params, self.scenario)
        self.generations, self.budget = self.settings.budget
        self._progress_pub = self.create_publisher(DiagnosticStatus, 'optimiser/progress', RESULT_QOS)
        self._front_pub = self.create_publisher(Float64MultiArray, 'optimiser/pareto_front', RESULT_QOS)
        self.guard = NamespaceGuard(self, 'optimiser', 'optimiser/progress')

    def run(self, executor) -> int:
        self.guard.wait(executor)  # before anything touches the simulator or controller
        spinner = Spinner(executor)  # services and parameters answered while the tuning computes
        try:
            return self._tune()
        finally:
            spinner.stop()

    def _tune(self) -> int:
        log, rec = self.get_logger(), self.record
        evaluator = None
        if rec['backend'] == 'ros':
            evaluator = RosEvaluator(self, rec['episode_timeout'], rec['max_retries'], rec['startup_timeout'])
        tuning = Tuning(self.settings, evaluator, rec['resume'], rec['overwrite'], record=rec)  # refuses early
        if evaluator is not None:
            try:
                evaluator.connect(self.params, self.scenario)
            except EpisodeError as err:
                log.error(str(err))
                return 1
        log.info(f'{"resuming" if tuning.resumed else "starting"} {self.settings.algorithm} at generation '
                 f'{tuning.generation} of {self.generations} ({rec["backend"]} backend); results in {tuning.files.dir}')
        self._publish_progress(tuning, 'running', {})
        try:
            outcome = tuning.run(on_generation=lambda info: self._on_generation(tuning, info),
                                 should_stop=lambda: not self.context.ok())
        except EpisodeError as err:
            log.error(f'stopping at generation {tuning.generation}: {err}. The checkpoint {tuning.files.checkpoint} '
                      'holds the generations done; continue with resume: true (dronetune tune --resume)')
            self._publish_progress(tuning, 'failed', {}, level=DiagnosticStatus.ERROR, message=str(err))
            return 1
        except KeyboardInterrupt:
            outcome = None
        except Exception:
            # SIGINT/SIGTERM shut the context down under a wait (ExternalShutdownException) or a publish.
            if self.context.ok():
                raise
            outcome = None
        if outcome is None:
            log.info(f'interrupted at generation {tuning.generation}: checkpoint {tuning.files.checkpoint}; '
                     'continue with resume: true (dronetune tune --resume)')
            return 0
        sel = outcome.summary['selection']
        log.info(f'done: {outcome.summary["evaluations"]} evaluations; chosen by {outcome.method}: cost '
                 f'{outcome.cost:.6g} (conventional {outcome.summary["reference_cost"]:.6g}); results in {outcome.run_dir}')
        self._publish_progress(tuning, 'done', {'chosen_cost': sel['cost'], 'front_size': len(outcome.F)})
        self._progress_pub.wait_for_all_acked(Duration(seconds=2))
        return 0

    def _on_generation(self, tuning: Tuning, info: dict) -> None:
        figures = {k: v for k, v in info.items() if k in ('best_cost', 'mean_cost', 'front_size', 'hypervolume')}
        self._publish_progress(tuning, 'running', figures)
        X, F = tuning.front()
        self._front_pub.publish(pack(FRONT, [info['generation']], np.hstack([X, F])))
        self.get_logger().info(f'generation {info["generation"] + 1}/{self.generations}: '
                               + ', '.join(f'{k} {v:.6g}' for k, v in figures.items()))

    def _publish_progress(self, tuning: Tuning, state: str, figures: dict, level=DiagnosticStatus.OK,
                          message: str | None = None) -> None:
        if not self.context.ok():
            return
        elapsed = tuning.seconds['run']
        values = {'state': state, 'generation': tuning.generation, 'generations': self.generations,
                  'evaluations': tuning.algorithm.n_evals, 'budget': self.budget, **figures,
                  'elapsed': elapsed, 'eta': eta_seconds(elapsed, tuning.generation, self.generations),
                  'run_dir': str(tuning.files.dir)}
        self._progress_pub.publish(DiagnosticStatus(
            level=level, name=self.get_fully_qualified_name(), hardware_id='',
            message=message or f'{state}: generation {tuning.generation} of {self.generations}',
            values=[KeyValue(key=k, value=_text(v)) for k, v in values.items()]))


def _text(value) -> str:
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else repr(value)
    return str(value)


def main(argv=None) -> int:
    return run_node('optimiser', OptimiserNode, argv)


if __name__ == '__main__':
    sys.exit(main())
