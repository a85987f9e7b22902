"""``dronetune bench ros``: the paper run through three node processes beside the in-process backend.

Both runs are ``dronetune tune`` runs of ``config/paper.yaml`` (aggregation BBO, population 50,
30 iterations, 10 s at 100 Hz: 1,500 episodes, 30,000 lockstep steps for batches of 50) into a
temporary directory. ``*_seconds_paper_run`` is the optimiser's run loop (generation 0 to the last
tell, checkpoints included), without process start-up; the wall times with start-up are beside.
The two runs' objectives are compared candidate by candidate. While the ROS run goes, a probe in
another thread asks each node for a parameter every 0.1 s and records how long the answers take
(services must be answered within 100 ms at any time, episodes included).
"""
from __future__ import annotations

import json
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

GOAL_SECONDS = 20.0


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--params-file', help='experiment file (default: config/paper.yaml)')
    parser.add_argument('--lockstep-cpu', type=int, default=None,
                        help='CPU shared by the simulator and controller (default: the last one; -1: any)')


def _objectives(run_dir: Path) -> np.ndarray:
    from ..results import OBJECTIVE_COLUMNS, read_csv
    table = read_csv(run_dir / 'evaluations.csv')
    return np.column_stack([table[c] for c in OBJECTIVE_COLUMNS])


class LatencyProbe:
    """Asks the three nodes of the root namespace for a parameter every ``period`` s, in a thread of its
    own with a ROS context of its own, and records the answer times in ms per node while the
    optimiser reports its tuning running (not while the nodes start)."""

    NODES = ('simulator', 'controller', 'optimiser')

    def __init__(self, period: float = 0.1):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticStatus
        from rcl_interfaces.srv import GetParameters
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        from ..nodes.processes import localhost_dds
        from ..nodes.simulator import RESULT_QOS
        localhost_dds()
        self.period, self.request = period, GetParameters.Request(names=['use_sim_time'])
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('dronetune_bench_probe', context=self.context)
        self.clients = {n: self.node.create_client(GetParameters, f'{n}/get_parameters') for n in self.NODES}
        self.running = False
        self.node.create_subscription(DiagnosticStatus, 'optimiser/progress', self._on_progress, RESULT_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.ms = {n: [] for n in self.NODES}
        self.stopped = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _on_progress(self, msg) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.running = values.get('state') == 'running' and int(values.get('generation', 0)) >= 1

    def _run(self) -> None:
        while not self.stopped.is_set():
            for name, client in self.clients.items():
                if not self.running or not client.service_is_ready():
                    self.executor.spin_once(timeout_sec=0.01)
                    continue
                start = time.perf_counter()
                future = client.call_async(self.request)
                self.executor.spin_until_future_complete(future, timeout_sec=5.0)
                if future.done() and self.running:
                    self.ms[name].append((time.perf_counter() - start) * 1e3)
                else:
                    client.remove_pending_request(future)
            self.stopped.wait(self.period)

    def close(self) -> dict:
        """Stop; per node: answers counted, median and worst answer time in ms."""
        self.stopped.set()
        self.thread.join(10.0)
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
        return {n: {'answers': len(v), 'p50_ms': float(np.median(v)) if v else None,
                    'max_ms': float(np.max(v)) if v else None} for n, v in self.ms.items()}


def measure(experiment: Path, cpu: int | None) -> dict:
    """Run the experiment on both backends and return the figures."""
    from ..tune import tune
    with tempfile.TemporaryDirectory(prefix='dronetune-bench-ros-') as tmp:
        runs, latency = {}, {}
        for backend in ('ros', 'inprocess'):
            probe = LatencyProbe() if backend == 'ros' else None
            try:
                result = tune(experiment, backend, Path(tmp) / backend, cpu=cpu)
            finally:
                if probe is not None:
                    latency = probe.close()
            if result.returncode:
                raise ValueError(f'the {backend} run failed: {result.failure or result.returncode}')
            runs[backend] = (result, result.summary())
        (ros, s_ros), (inproc, s_in) = runs['ros'], runs['inprocess']
        F_ros, F_in = _objectives(ros.run_dir), _objectives(inproc.run_dir)
        same_front = (ros.run_dir / 'front.csv').read_text() == (inproc.run_dir / 'front.csv').read_text()
    lockstep = s_ros['evaluator']
    return {
        'ros_seconds_paper_run': s_ros['seconds']['run'],
        'inprocess_seconds_paper_run': s_in['seconds']['run'],
        'ratio_ros_to_inprocess': s_ros['seconds']['run'] / s_in['seconds']['run'],
        'ros_wall_seconds': ros.wall_seconds,
        'inprocess_wall_seconds': inproc.wall_seconds,
        'episodes': s_ros['evaluations'],
        'lockstep_episodes': lockstep['episodes'],
        'lockstep_steps': lockstep['lockstep_steps'],
        'lockstep_seconds': lockstep['lockstep_seconds'],
        'lockstep_steps_per_s': lockstep['lockstep_steps_per_s'],
        'lockstep_ms_per_step': 1e3 / lockstep['lockstep_steps_per_s'],
        'lockstep_cpu': cpu,
        'max_abs_objective_diff': float(np.max(np.abs(F_ros - F_in))) if F_ros.shape == F_in.shape else None,
        'same_front': same_front,
        'service_latency_ms': latency,
        'service_latency_max_ms': max((v['max_ms'] or 0.0) for v in latency.values()),
        'goal_seconds': GOAL_SECONDS,
        'meets_goal': s_ros['seconds']['run'] <= GOAL_SECONDS,
    }


def run(args) -> int:
    from ..nodes.processes import lockstep_cpu
    from ..tune import config_file
    experiment = Path(args.params_file) if args.params_file else config_file('paper.yaml')
    cpu = lockstep_cpu(args.lockstep_cpu)
    figures = measure(experiment, cpu)
    if args.json:
        print(json.dumps(figures))
        return 0
    f = figures
    print(f'paper run ({f["episodes"]} episodes, {f["lockstep_steps"]} lockstep steps in {f["lockstep_episodes"]} '
          f'batches; simulator and controller on CPU {f["lockstep_cpu"] if f["lockstep_cpu"] is not None else "any"})')
    print(f'  ROS, three processes  {f["ros_seconds_paper_run"]:7.2f} s   (wall with start-up {f["ros_wall_seconds"]:.1f} s; '
          f'goal <= {GOAL_SECONDS:.0f} s: {"met" if f["meets_goal"] else "NOT met"})')
    print(f'  in process            {f["inprocess_seconds_paper_run"]:7.2f} s   (wall {f["inprocess_wall_seconds"]:.1f} s)')
    print(f'  ratio ROS / in process {f["ratio_ros_to_inprocess"]:6.1f}')
    print(f'  lockstep              {f["lockstep_steps_per_s"]:7.0f} steps/s  ({f["lockstep_ms_per_step"]:.3f} ms per step)')
    print(f'  same objectives: max |diff| {f["max_abs_objective_diff"]}; same front: {f["same_front"]}')
    answers = ', '.join(f'{n} {v["answers"]} answers, median {v["p50_ms"] or 0:.1f} ms, worst {v["max_ms"] or 0:.1f} ms'
                        for n, v in f['service_latency_ms'].items())
    print(f'  get_parameters during the run: {answers} (goal: within 100 ms)')
    return 0
