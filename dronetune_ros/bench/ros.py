"""``dronetune bench ros``: the ROS path beside the in-process one, measured side by side in one run.

Parts (``--parts``, default all):

- ``paper``: ``dronetune tune`` of ``config/paper.yaml`` (aggregation BBO, population 50, 30
  iterations, 10 s at 100 Hz: 1,500 episodes, 30,000 lockstep steps for batches of 50) through the
  nodes (a pair process and the optimiser; once more with the three nodes in processes of their own,
  ``*_separate``) and in process. ``*_seconds_paper_run`` is the optimiser's run loop (generation 0 to
  the last tell, checkpoints included), without process start-up; the wall times with start-up are
  beside. The two runs' objectives are compared candidate by candidate. A second run through the
  nodes has a probe ask each node for a parameter every 0.1 s and record how long the answers take
  (services must be answered within 100 ms at any time, episodes included); its requests slow the
  lockstep, so the speed figures are the first run's.
- ``floor``: a bare rclpy round trip of the same messages (:mod:`.roundtrip`) between two processes
  on the lockstep CPU (``floor_ms_per_step_<n>``, the floor of the simulator and controller started
  apart) and between two nodes of one process on one thread (``floor_ms_per_step_<n>_one_process``,
  the floor of a ``pair`` process, the default), of 50 drones and of the robust part's batches (800
  and 1,600 drones). With the robust part, the one-process floor times its lockstep steps is what
  the bare round trips alone take (``robust_floor_seconds_workers_*``).
- ``discovery``: how long a newcomer takes to see an older publisher in its namespace
  (:mod:`.discovery`), idle and with every CPU busy, beside the namespace guard's wait.
- ``reproduce``: the wall time of ``dronetune reproduce --quick`` on each backend (its runs advance
  together: a lockstep episode carries every run's candidates), and whether the CSVs agree; over
  ROS once more with another process keeping one CPU busy (``reproduce_quick_ros_seconds_one_cpu_busy``).
- ``robust``: the robust tuning of ``config/robust.yaml`` (50 candidates x 32 scenarios, 30
  generations: 48,000 episodes) in process (numba on every CPU) and through the nodes with 1 pair
  (anywhere, stepping on one thread; and ``workers_1_threads_2``, the nodes' ``threads: 2``) and 2
  pairs (one on each CPU; batches of 50 and of 25 candidates), results compared.

The reproduce and robust parts run each configuration ``--repeats`` times (default 2), in turn, and
count the best run, as ``bench sim`` does: on this machine the same deterministic robust run through
the nodes took 9.8 to 15.1 s, others' load on the host being the difference (``*_runs`` keep every
run's figure).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import yaml

GOAL_SECONDS = 20.0
PARTS = ('paper', 'floor', 'discovery', 'reproduce', 'robust')
#: The goals of issues 8, 10 and 14, as (figure, comparison) over the figures.
GOALS = {
    'paper_run_at_most_20_s': lambda f: f['ros_seconds_paper_run'] <= GOAL_SECONDS,
    'lockstep_50_at_most_0.2_ms_or_1.5x_floor': lambda f: (f['lockstep_ms_per_step_50'] <= 0.2
                                                           or f['lockstep_ms_per_step_50'] <= 1.5 * f['floor_ms_per_step_50']),
    'reproduce_quick_ros_at_most_2x_inprocess': lambda f: f['reproduce_quick_ros_seconds']
                                                          <= 2 * f['reproduce_quick_inprocess_seconds'],
    'robust_2_workers_at_most_0.6x_1_worker': lambda f: f['robust_seconds_workers_2'] <= 0.6 * f['robust_seconds_workers_1'],
    # the in-process run uses both CPUs, as do the ROS runs with 2 pairs and with 1 pair on two threads
    'robust_ros_at_most_3x_inprocess': lambda f: f['robust_seconds_ros_best'] <= 3 * f['robust_seconds_inprocess'],
}


def add_arguments(parser) -> None:
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--parts', default=','.join(PARTS), help=f'comma-separated, of {", ".join(PARTS)} (default: all)')
    parser.add_argument('--params-file', help='experiment file of the paper part (default: config/paper.yaml)')
    parser.add_argument('--repeats', type=int, default=2,
                        help='runs of each configuration of the reproduce and robust parts, alternating; the best '
                             'counts (default 2)')
    parser.add_argument('--lockstep-cpu', type=int, default=None,
                        help='CPU shared by the simulator and controller (default: the last one; -1: any)')


def _objectives(run_dir: Path) -> np.ndarray:
    from ..tuning.files import OBJECTIVE_COLUMNS, read_csv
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
        from ..nodes.interface import PROGRESS_TOPIC, RESULT_QOS
        localhost_dds()
        self.period, self.request = period, GetParameters.Request(names=['use_sim_time'])
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('dronetune_bench_probe', context=self.context)
        self.clients = {n: self.node.create_client(GetParameters, f'{n}/get_parameters') for n in self.NODES}
        self.running = False
        self.node.create_subscription(DiagnosticStatus, PROGRESS_TOPIC, self._on_progress, RESULT_QOS)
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


def paper(experiment: Path, cpu: int | None) -> dict:
    """The paper run through the three nodes and in process, then once more through the nodes with the
    latency probe asking them for parameters (its requests cost the lockstep time, so the speed
    figures come from the run without it)."""
    from ..commands.tune import tune
    with tempfile.TemporaryDirectory(prefix='dronetune-bench-ros-') as tmp:
        runs, latency = {}, {}
        for name, backend in (('ros', 'ros'), ('separate', 'ros'), ('inprocess', 'inprocess'), ('probed', 'ros')):
            probe = LatencyProbe() if name == 'probed' else None
            try:
                result = tune(experiment, backend, Path(tmp) / name, cpu=cpu, separate=name == 'separate')
            finally:
                if probe is not None:
                    latency = probe.close()
            if result.returncode:
                raise ValueError(f'the {name} run failed: {result.failure or result.returncode}')
            runs[name] = (result, result.summary())
        (ros, s_ros), (inproc, s_in) = runs['ros'], runs['inprocess']
        F_ros, F_in = _objectives(ros.run_dir), _objectives(inproc.run_dir)
        same_front = (ros.run_dir / 'front.csv').read_text() == (inproc.run_dir / 'front.csv').read_text()
    lockstep = s_ros['evaluator']
    figures = {
        'ros_seconds_paper_run': s_ros['seconds']['run'],
        'inprocess_seconds_paper_run': s_in['seconds']['run'],
        'ratio_ros_to_inprocess': s_ros['seconds']['run'] / s_in['seconds']['run'],
        'ros_wall_seconds': ros.wall_seconds,
        'inprocess_wall_seconds': inproc.wall_seconds,
        'episodes': s_ros['evaluations'],
        'lockstep_episodes': lockstep['episodes'],
        'lockstep_batch_size': lockstep['batch_size'],
        'lockstep_steps': lockstep['lockstep_steps'],
        'lockstep_seconds': lockstep['lockstep_seconds'],
        'lockstep_steps_per_s': lockstep['lockstep_steps_per_s'],
        'lockstep_ms_per_step': 1e3 / lockstep['lockstep_steps_per_s'],
        'lockstep_cpu': cpu,
        'max_abs_objective_diff': float(np.max(np.abs(F_ros - F_in))) if F_ros.shape == F_in.shape else None,
        'same_front': same_front,
        'ros_seconds_paper_run_separate': runs['separate'][1]['seconds']['run'],
        'lockstep_ms_per_step_separate': 1e3 / runs['separate'][1]['evaluator']['lockstep_steps_per_s'],
        'ros_seconds_paper_run_probed': runs['probed'][1]['seconds']['run'],
        'service_latency_ms': latency,
        'service_latency_max_ms': max((v['max_ms'] or 0.0) for v in latency.values()),
    }
    if lockstep['batch_size'] == 50:
        figures['lockstep_ms_per_step_50'] = figures['lockstep_ms_per_step']
        figures['lockstep_ms_per_step_50_separate'] = figures['lockstep_ms_per_step_separate']
    return figures


def robust_batch(workers: int) -> int:
    """Drones in one lockstep step of the robust part with ``workers`` pairs: its candidates split
    between them, times the scenarios."""
    from ..model import read_param_file
    from ..commands.tune import config_file
    blocks = read_param_file(config_file('robust.yaml'))
    return -(-blocks['/**/optimiser']['population_size'] // workers) * blocks['/**']['scenarios']['n_scenarios']


def floor_sizes() -> dict:
    """Drones per round trip of the floor part and round trips measured: the paper's batch of 50, and
    the robust part's batches with 2 workers and with 1."""
    return {50: 3000, robust_batch(2): 1000, robust_batch(1): 1000}


def floor(cpu: int | None) -> dict:
    from .roundtrip import floor as round_trip
    from .roundtrip import floor_one_process
    figures = {}
    for n, steps in floor_sizes().items():
        for suffix, f in (('', round_trip(n, steps, cpu)), ('_one_process', floor_one_process(n, steps))):
            figures[f'floor_ms_per_step_{n}{suffix}'] = f['floor_ms_per_step']
            figures[f'floor_ms_per_step_{n}{suffix}_mean'] = f['floor_ms_per_step_mean']
    return figures


def discovery() -> dict:
    from ..nodes.runtime import GUARD_SECONDS
    from .discovery import discovery_ms
    idle, busy = discovery_ms(10), discovery_ms(10, busy=True)
    return {'discovery_ms_idle': idle, 'discovery_ms_busy': busy, 'discovery_ms_worst': max(idle + busy),
            'guard_seconds': GUARD_SECONDS}


def reproduce(repeats: int = 1) -> dict:
    """``dronetune reproduce --quick`` on both backends, as commands, ``repeats`` times in turn: the best
    wall seconds of each (``*_runs``: every one), and the CSVs compared; over ROS once more with one
    CPU kept busy by another process (``ros_one_cpu_busy``)."""
    from ..nodes.processes import node_environment
    from .load import busy_cpus
    seconds, dirs = {}, {}
    plan = [('ros', 'ros', 0), ('inprocess', 'inprocess', 0)] * repeats + [('ros_one_cpu_busy', 'ros', 1)]
    with tempfile.TemporaryDirectory(prefix='dronetune-bench-reproduce-') as tmp:
        for k, (label, backend, busy) in enumerate(plan):
            out = Path(tmp) / f'{label}_{k}'
            dirs.setdefault(label, out)
            with busy_cpus(busy):
                start = time.perf_counter()
                run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'reproduce', '--quick', '--out',
                                      str(out), '--backend', backend], capture_output=True, text=True,
                                     env=node_environment())
                seconds.setdefault(label, []).append(time.perf_counter() - start)
            if run.returncode:
                raise ValueError(f'reproduce --backend {backend} failed: {run.stderr.strip().splitlines()[-1:]}')
        timed = {'runtime.csv', 'claims.csv', 'claim_parts.csv'}   # the thread-timing experiment and its claim
        differ = sorted(p.name for p in dirs['inprocess'].glob('*.csv') if p.name not in timed
                        and p.read_bytes() != (dirs['ros'] / p.name).read_bytes())
    best = {label: min(runs) for label, runs in seconds.items()}
    return {'reproduce_quick_ros_seconds': best['ros'], 'reproduce_quick_inprocess_seconds': best['inprocess'],
            'reproduce_quick_ros_seconds_runs': seconds['ros'],
            'reproduce_quick_inprocess_seconds_runs': seconds['inprocess'],
            'reproduce_quick_ros_seconds_one_cpu_busy': best['ros_one_cpu_busy'],
            'reproduce_quick_ratio': best['ros'] / best['inprocess'], 'reproduce_quick_csvs_differing': differ}


def robust(repeats: int = 1) -> dict:
    """config/robust.yaml in process and through the nodes with 1 pair (on one thread, the default,
    and on two: ``threads: 2``) and 2 pairs, ``repeats`` times in turn: the best run seconds of each
    (``*_runs``: every one), and the evaluations compared."""
    from ..model import read_param_file
    from ..commands.tune import config_file, tune
    figures, tables, seconds, walls = {}, {}, {}, {}
    blocks = read_param_file(config_file('robust.yaml'))
    plan = (('inprocess', 'inprocess', 1, 1), ('workers_1', 'ros', 1, 1), ('workers_1_threads_2', 'ros', 1, 2),
            ('workers_2', 'ros', 2, 1)) * repeats
    with tempfile.TemporaryDirectory(prefix='dronetune-bench-robust-') as tmp:
        for k, (label, backend, workers, threads) in enumerate(plan):
            batch = -(-blocks['/**/optimiser']['population_size'] // workers)
            experiment = Path(tmp) / f'{label}.yaml'
            experiment.write_text(yaml.safe_dump({node: {'ros__parameters': values} for node, values in {
                **blocks, '/**/simulator': {'batch_size': batch, 'publish_clock': False, 'threads': threads},
                '/**/controller': {'batch_size': batch, 'threads': threads}}.items()}, sort_keys=False))
            result = tune(experiment, backend, Path(tmp) / f'{label}_{k}', workers=workers)
            if result.returncode:
                raise ValueError(f'the robust run ({label}) failed: {result.failure or result.returncode}')
            summary = result.summary()
            seconds.setdefault(label, []).append(summary['seconds']['run'])
            if backend == 'ros':
                figures[f'robust_lockstep_steps_{label}'] = summary['evaluator']['lockstep_steps']
            walls.setdefault(label, []).append(result.wall_seconds)
            tables[label, k] = (result.run_dir / 'evaluations.csv').read_text()
    for label, runs in seconds.items():
        figures[f'robust_seconds_{label}'], figures[f'robust_seconds_{label}_runs'] = min(runs), runs
        figures[f'robust_wall_seconds_{label}'] = min(walls[label])
    figures['robust_episodes'] = blocks['/**/optimiser']['population_size'] * blocks['/**/optimiser']['iterations'] \
        * blocks['/**']['scenarios']['n_scenarios']
    figures['robust_same_evaluations'] = len(set(tables.values())) == 1
    figures['robust_ratio_workers_2_to_1'] = figures['robust_seconds_workers_2'] / figures['robust_seconds_workers_1']
    figures['robust_seconds_ros_best'] = min(figures[f'robust_seconds_{label}'] for label in
                                             ('workers_1', 'workers_1_threads_2', 'workers_2'))
    figures['robust_ratio_ros_to_inprocess'] = figures['robust_seconds_ros_best'] / figures['robust_seconds_inprocess']
    return figures


def measure(experiment: Path, cpu: int | None, parts=PARTS, repeats: int = 1) -> dict:
    """The figures of ``parts``, and which goals they meet."""
    unknown = sorted(set(parts) - set(PARTS))
    if unknown:
        raise ValueError(f'unknown part {unknown[0]!r}; the parts are {", ".join(PARTS)}')
    figures = {'load_average': os.getloadavg()}
    if 'paper' in parts:
        figures.update(paper(experiment, cpu))
    if 'floor' in parts:
        figures.update(floor(cpu))
    if 'discovery' in parts:
        figures.update(discovery())
    if 'reproduce' in parts:
        figures.update(reproduce(repeats))
    if 'robust' in parts:
        figures.update(robust(repeats))
    for workers in (1, 2):   # the workers step side by side
        steps = figures.get(f'robust_lockstep_steps_workers_{workers}')
        ms = steps and figures.get(f'floor_ms_per_step_{robust_batch(workers)}_one_process')
        if ms:
            figures[f'robust_floor_seconds_workers_{workers}'] = ms * 1e-3 * steps / workers
    figures['load_average_after'] = os.getloadavg()
    goals = {}
    for name, met in GOALS.items():
        try:
            goals[name] = bool(met(figures))
        except KeyError:
            pass  # a part not measured
    figures['goals'] = goals
    return figures


def _runs(seconds: list) -> str:
    return ', '.join(f'{x:.1f}' for x in seconds)


def run(args) -> int:
    from ..nodes.processes import lockstep_cpu
    from ..commands.tune import config_file
    experiment = Path(args.params_file) if args.params_file else config_file('paper.yaml')
    cpu = lockstep_cpu(args.lockstep_cpu)
    if args.repeats < 1:
        raise ValueError(f'--repeats must be at least 1, got {args.repeats}')
    figures = measure(experiment, cpu, [p.strip() for p in args.parts.split(',') if p.strip()], args.repeats)
    if args.json:
        print(json.dumps(figures))
        return 0
    f = figures
    print(f'load average {", ".join(f"{x:.2f}" for x in f["load_average"])} (1, 5, 15 min) at the start')
    if 'ros_seconds_paper_run' in f:
        print(f'paper run ({f["episodes"]} episodes, {f["lockstep_steps"]} lockstep steps in {f["lockstep_episodes"]} '
              f'batches; simulator and controller on CPU {f["lockstep_cpu"] if f["lockstep_cpu"] is not None else "any"})')
        print(f'  ROS, pair + optimiser {f["ros_seconds_paper_run"]:7.2f} s   (wall with start-up '
              f'{f["ros_wall_seconds"]:.1f} s)')
        print(f'  ROS, three processes  {f["ros_seconds_paper_run_separate"]:7.2f} s   (lockstep '
              f'{f["lockstep_ms_per_step_separate"]:.3f} ms per step)')
        print(f'  in process            {f["inprocess_seconds_paper_run"]:7.2f} s   (wall {f["inprocess_wall_seconds"]:.1f} s)')
        print(f'  ratio ROS / in process {f["ratio_ros_to_inprocess"]:6.1f}')
        print(f'  lockstep              {f["lockstep_steps_per_s"]:7.0f} steps/s  ({f["lockstep_ms_per_step"]:.3f} ms per step)')
        print(f'  same objectives: max |diff| {f["max_abs_objective_diff"]}; same front: {f["same_front"]}')
        answers = ', '.join(f'{n} {v["answers"]} answers, median {v["p50_ms"] or 0:.1f} ms, worst {v["max_ms"] or 0:.1f} ms'
                            for n, v in f['service_latency_ms'].items())
        print(f'  get_parameters during the run: {answers} (goal: within 100 ms)')
    if 'floor_ms_per_step_50' in f:
        for label, suffix in (('two processes', ''), ('one process', '_one_process')):
            print(f'bare rclpy round trip, {label} (median; mean): ' + ', '.join(
                f'{n} drones {f[f"floor_ms_per_step_{n}{suffix}"]:.3f} ms ({f[f"floor_ms_per_step_{n}{suffix}_mean"]:.3f})'
                for n in floor_sizes()))
    if 'discovery_ms_worst' in f:
        print('a newcomer sees an older publisher in its namespace after ' + '; '.join(
            f'{label} median {np.median(f[key]):.0f} ms, worst {max(f[key]):.0f} ms'
            for label, key in (('idle:', 'discovery_ms_idle'), ('every CPU busy:', 'discovery_ms_busy')))
              + f' (the namespace guard waits {f["guard_seconds"]:.0f} s)')
    if 'reproduce_quick_ros_seconds' in f:
        print(f'reproduce --quick (best of {_runs(f["reproduce_quick_ros_seconds_runs"])} and '
              f'{_runs(f["reproduce_quick_inprocess_seconds_runs"])} s): ROS {f["reproduce_quick_ros_seconds"]:.1f} s, '
              f'in process {f["reproduce_quick_inprocess_seconds"]:.1f} s (ratio {f["reproduce_quick_ratio"]:.2f}); ROS with one '
              f'CPU kept busy {f["reproduce_quick_ros_seconds_one_cpu_busy"]:.1f} s; CSVs that differ '
              f'(timing aside): {", ".join(f["reproduce_quick_csvs_differing"]) or "none"}')
    if 'robust_seconds_inprocess' in f:
        print(f'robust tuning ({f["robust_episodes"]:,} episodes): in process {f["robust_seconds_inprocess"]:.1f} s, '
              f'ROS 1 worker {f["robust_seconds_workers_1"]:.1f} s (on two threads '
              f'{f["robust_seconds_workers_1_threads_2"]:.1f} s), 2 workers {f["robust_seconds_workers_2"]:.1f} s '
              f'(2 / 1: {f["robust_ratio_workers_2_to_1"]:.2f}; best ROS / in process '
              f'{f["robust_ratio_ros_to_inprocess"]:.2f}); '
              f'same evaluations: {f["robust_same_evaluations"]}')
        print('  runs: ' + '; '.join(f'{label} {_runs(f[f"robust_seconds_{label}_runs"])} s' for label in
                                     ('inprocess', 'workers_1', 'workers_1_threads_2', 'workers_2')))
        if 'robust_floor_seconds_workers_1' in f:
            print(f'  the bare round trips of those lockstep steps alone: 1 worker {f["robust_floor_seconds_workers_1"]:.1f} s, '
                  f'2 workers {f["robust_floor_seconds_workers_2"]:.1f} s')
    for name, met in f['goals'].items():
        print(f'goal {name}: {"met" if met else "NOT met"}')
    return 0
