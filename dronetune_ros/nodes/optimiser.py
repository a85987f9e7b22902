"""The optimiser node: runs a tuning (:class:`dronetune_ros.tuning.tuning.Tuning`) and reports it over ROS.

Parameters: ``algorithm`` and that algorithm's own (population_size, iterations, ...), ``seed``,
``lower_bounds``/``upper_bounds``/``initial_gains`` (GAIN_NAMES order; for ``controller: px4`` the order
of ``tuned``, the PX4 parameters varied), ``selection`` (knee or
weighted), ``output_dir``/``run_id``/``resume``, ``backend`` (ros: episodes on the simulator and
controller nodes; inprocess: the model in this process), ``episode_timeout``, ``max_retries``,
``startup_timeout``, and the shared model block. Publishes ``optimiser/progress``
(diagnostic_msgs/DiagnosticStatus) and ``optimiser/pareto_front`` after every generation.
"""
from __future__ import annotations

if __name__ == '__main__':   # a node process (python -m): quiet on SIGINT while it imports (nodes/entry.py)
    from .entry import quiet
    quiet()

import math
import sys
from dataclasses import replace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from ..controllers import family
from ..tuning.campaign import Campaign
from ..tuning.settings import TuningSettings
from ..tuning.tuning import RunDirectoryError, Tuning, eta_seconds, load_finish_modules
from .interface import DEFAULT_DEPTH, DIAGNOSTICS_TOPIC, FRONT_TOPIC, PROGRESS_TOPIC, RESULT_QOS, front_layout
from .messages import pack
from .parameters import declare, declare_model, declare_table, prefer_command_line, reject_unknown
from .ros_evaluator import EpisodeError, RosEvaluator
from .runtime import NamespaceGuard, Spinner, run_node, stopping
from .specs import OPTIMISER, check_optimiser, hint, optimiser_table, worker_namespaces

class OptimiserNode(Node):
    """Thin ROS shell around a :class:`Tuning` with a ROS or in-process evaluator."""

    def __init__(self, argv=()):
        super().__init__('optimiser')
        prefer_command_line(self, argv)
        self.params, self.scenario, self.scenario_set = declare_model(self)
        algorithm = declare(self, 'algorithm', OPTIMISER['algorithm'].default, OPTIMISER['algorithm'].description)
        tune_integral = declare(self, 'tune_integral', OPTIMISER['tune_integral'].default,
                                OPTIMISER['tune_integral'].description)
        controller, first = self.scenario.controller, {'algorithm': algorithm, 'tune_integral': tune_integral}
        if family(controller) is not None:   # the stack's parameters tuned, before the search box that follows them
            first['tuned'] = declare_table(self, {'tuned': optimiser_table(algorithm, controller=controller)['tuned']}
                                           )['tuned']
        table = optimiser_table(algorithm, tune_integral is True, controller, first.get('tuned'), self.params)
        record = {**first, **declare_table(self, {k: v for k, v in table.items() if k not in first})}
        reject_unknown(self)
        check_optimiser(record)
        self.record = record
        self.settings = TuningSettings.campaign(record, self.params, self.scenario, scenarios=self.scenario_set.block,
                                                namespace=self.get_namespace())
        self.generations = max(s.budget[0] for s in self.settings)
        self.budget = sum(s.budget[1] for s in self.settings)
        self._progress_pub = self.create_publisher(DiagnosticStatus, PROGRESS_TOPIC, RESULT_QOS)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DEFAULT_DEPTH)
        self._status = None  # the last progress status, sent again on /diagnostics every second
        self.create_timer(1.0, self._publish_diagnostics, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._front_pub = self.create_publisher(Float64MultiArray, FRONT_TOPIC, RESULT_QOS)
        self.guard = NamespaceGuard(self, 'optimiser', PROGRESS_TOPIC)
        # now, not while services must be answered within 100 ms; after the guard, whose seconds run meanwhile
        load_finish_modules()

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
            s = self.settings[0]
            evaluator = RosEvaluator(self, rec['episode_timeout'], rec['max_retries'], rec['startup_timeout'],
                                     rec['simulator_node'], rec['controller_node'], worker_namespaces(rec['workers']),
                                     evaluation=s.evaluation, tuned=s.tuned)
        settings = self.settings
        if evaluator is not None:
            try:
                evaluator.connect(self.params, self.scenario, scenario_set=self.scenario_set)
            except EpisodeError as err:
                log.error(str(err))
                return 1
            # the run flies the simulator's plant: its fingerprint and the conventional reference say so
            settings = [replace(s, plant=evaluator.plant, plant_options=evaluator.plant_options) for s in settings]
        try:
            tunings = [Tuning(s, evaluator, rec['resume'], rec['overwrite'], record={**rec, 'seed': s.seed})
                       for s in settings]
        except RunDirectoryError as err:
            keys = ('resume', 'overwrite') if 'already holds' in str(err) else ()
            raise ValueError(f'{err}' + (f': run {hint(rec["launcher"], *keys)}' if keys else '')) from None
        campaign = Campaign(tunings)
        for t in tunings:
            log.info(f'{"resuming" if t.resumed else "starting"} {t.settings.algorithm} at generation {t.generation} '
                     f'of {t.settings.budget[0]} ({rec["backend"]} backend); results in {t.files.dir}')
        self._publish_progress(campaign, 'running', {})
        checkpoints = ', '.join(str(t.files.checkpoint) for t in tunings)
        try:
            outcomes = campaign.run(on_generation=lambda infos: self._on_generation(campaign, infos),
                                    should_stop=lambda: stopping() or not self.context.ok())
        except EpisodeError as err:
            log.error(f'stopping at generation {self._generation(campaign)}: {err}. The checkpoint {checkpoints} '
                      f'holds the generations done; continue with {hint(rec["launcher"], "resume")}')
            self._publish_progress(campaign, 'failed', {}, level=DiagnosticStatus.ERROR, message=str(err))
            return 1
        except (KeyboardInterrupt, ExternalShutdownException):   # SIGINT/SIGTERM (runtime.Stop)
            outcomes = None
        if outcomes is None:
            log.info(f'interrupted at generation {self._generation(campaign)}: checkpoint {checkpoints}; '
                     f'continue with {hint(rec["launcher"], "resume")}')
            return 0
        if rec['record']:
            for tuning in tunings:
                self._record(tuning)
        best = min(outcomes, key=lambda o: o.cost)  # of several runs, the lowest cost of their chosen sets
        if evaluator is not None:
            try:
                evaluator.hand_over(best.gains)  # `ros2 param get controller kp_phi` shows the result
            except (EpisodeError, ValueError) as err:
                log.warning(f'the controller could not be left with the chosen gains: {err}')
        for outcome in outcomes:
            log.info(f'done: {outcome.summary["evaluations"]} evaluations; chosen by {outcome.method}: cost '
                     f'{outcome.cost:.6g} (conventional {outcome.summary["reference_cost"]:.6g}); results in '
                     f'{outcome.run_dir}')
        self._publish_progress(campaign, 'done', {'chosen_cost': best.cost, 'front_size': len(best.F)})
        for pub in (self._progress_pub, self._diagnostics_pub):   # delivered before the process ends
            pub.wait_for_all_acked(Duration(seconds=2))
        return 0

    @staticmethod
    def _generation(campaign: Campaign) -> int:
        return min(t.generation for t in campaign.tunings)

    def _record(self, tuning: Tuning) -> None:
        """The bag of each generation's best episode, ``<run_dir>/episodes`` (``record: true``)."""
        from .recording import best_of_generations, what_is_recorded, write_bag
        result, s = tuning.algorithm.result(), tuning.settings
        sizes = np.diff([0] + [h['evaluations'] for h in result.history])
        gains = best_of_generations(result.X_evaluated, result.F_evaluated, sizes, s.scenario.weights)
        if s.family is not None:   # the tuned parameters over the vehicle's defaults
            gains = s.family.tuning.TUNING.full(gains, s.tuned, s.params)
        windup = (s.integral_limit, s.integral_gate) if s.tune_integral else (None, None)
        exact, what = what_is_recorded(s.plant, s.scenario_set)
        path = write_bag(tuning.files.dir / 'episodes', gains, s.params, s.scenario, self.get_namespace(), *windup,
                         what=what)
        log = self.get_logger().info if exact else self.get_logger().warning
        log(f'recorded in {path} {what} ({len(gains)} generations)')

    def _on_generation(self, campaign: Campaign, entries: list) -> None:
        keys = ('best_cost', 'mean_cost', 'front_size', 'hypervolume')
        first, info = entries[0]
        self._publish_progress(campaign, 'running', {k: v for k, v in info.items() if k in keys})
        X, F = first.front()
        self._front_pub.publish(pack(front_layout(X.shape[1]), [info['generation']], np.hstack([X, F])))
        for tuning, info in entries:
            shown = ', '.join(f'{k} {v:.6g}' for k, v in info.items() if k in keys)
            prefix = f'{tuning.settings.run_id}: ' if len(campaign.tunings) > 1 else ''
            self.get_logger().info(f'{prefix}generation {info["generation"] + 1}/{tuning.settings.budget[0]}: {shown}')

    def _publish_progress(self, campaign: Campaign, state: str, figures: dict, level=DiagnosticStatus.OK,
                          message: str | None = None) -> None:
        if not self.context.ok():
            return
        tunings = campaign.tunings
        elapsed = max(t.seconds['run'] for t in tunings)
        generation = self._generation(campaign)
        values = {'state': state, 'generation': generation, 'generations': self.generations,
                  'evaluations': sum(t.algorithm.n_evals for t in tunings), 'budget': self.budget, **figures,
                  'elapsed': elapsed, 'eta': eta_seconds(elapsed, generation, self.generations),
                  'run_dir': ', '.join(str(t.files.dir) for t in tunings), 'runs': len(tunings)}
        self._status = DiagnosticStatus(
            level=level, name=self.get_fully_qualified_name(), hardware_id='dronetune_optimiser',
            message=message or f'{state}: generation {generation} of {self.generations}',
            values=[KeyValue(key=k, value=_text(v)) for k, v in values.items()])
        self._progress_pub.publish(self._status)
        self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        """The tuning's status on /diagnostics, for rqt_robot_monitor and the diagnostic aggregator."""
        if self._status is not None and self.context.ok():
            msg = DiagnosticArray(status=[self._status])
            msg.header.stamp = self.get_clock().now().to_msg()
            self._diagnostics_pub.publish(msg)


def _text(value) -> str:
    if isinstance(value, float):  # numpy floats too: repr(float(x)) reads back exactly
        return 'nan' if math.isnan(value) else repr(float(value))
    return str(value)


def main(argv=None) -> int:
    return run_node('optimiser', OptimiserNode, argv)


if __name__ == '__main__':
    sys.exit(main())
