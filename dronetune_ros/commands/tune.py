"""``dronetune tune``: a tuning through the simulator, controller and optimiser node processes.

The nodes get ``config/quadrotor.yaml`` and then the experiment file (default ``config/paper.yaml``),
run in processes of their own, and are stopped by pid at the end or on Ctrl-C, SIGTERM or SIGHUP
(the checkpoint stays, ``--resume`` continues); they also end if this process is killed. Before any
node starts, the experiment is checked as the nodes would check it, and the run directory as the
optimiser would (an existing run needs ``--overwrite`` or ``--resume``). A progress bar on stderr
follows ``optimiser/progress``. With ``--backend inprocess`` only the optimiser runs, evaluating in
its own process.
"""
from __future__ import annotations

import json
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import add_vehicle_argument
from ..backend import BACKENDS
from ..controllers import family
from ..model.params import default_params_file, read_param_file



def config_file(name: str) -> Path:
    """A file of the package's ``config/`` directory (source tree, else the installed share)."""
    return default_params_file().parent / name


def add_arguments(parser) -> None:
    parser.add_argument('--params-file', help='experiment parameter file, read after config/quadrotor.yaml '
                        '(default: config/paper.yaml, the paper\'s aggregation BBO run)')
    add_vehicle_argument(parser, 'tune every node for')
    parser.add_argument('--backend', choices=BACKENDS, default='ros',
                        help='ros: the nodes in processes of their own (default); inprocess: the optimiser '
                             'evaluates itself')
    parser.add_argument('--out', default='results', help='output directory (default: results)')
    parser.add_argument('--resume', action='store_true', help='continue a stopped run from its checkpoint')
    parser.add_argument('--overwrite', action='store_true', help='replace a run already in the run directory')
    parser.add_argument('--record', action='store_true',
                        help="write each generation's best episode as a rosbag2 bag (MCAP) in the run directory")
    parser.add_argument('--namespace', help='ROS namespace of the nodes (e.g. /w0), for runs side by side')
    parser.add_argument('--runs', type=int, default=None,
                        help='independent runs with seeds seed, seed+1, ... tuned together (one lockstep for all)')
    parser.add_argument('--workers', type=int, default=1,
                        help='simulator/controller pairs running episodes side by side, each on a CPU of its own '
                             '(default 1)')
    parser.add_argument('--separate', action='store_true',
                        help='start each simulator and controller as a process of its own (default: one pair '
                             'process holding both, whose lockstep does not cross processes)')
    parser.add_argument('--lockstep-cpu', type=int, default=None,
                        help='CPU of the simulator and controller (default: any for a pair process, the last one '
                             'with --separate; -1: any)')


@dataclass
class TuneResult:
    """How a tuning ended."""

    returncode: int
    interrupted: bool
    run_dir: Path
    log_dir: Path
    wall_seconds: float
    failure: str = ''
    run_dirs: list = field(default_factory=list)  # every run's directory (the first is run_dir)

    def summary(self, run_dir: Path | None = None) -> dict | None:
        path = (run_dir or self.run_dir) / 'summary.json'
        return json.loads(path.read_text()) if path.exists() else None


class ProgressBar:
    """One line on a terminal (redrawn), or a line per generation elsewhere."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty, self.last = self.stream.isatty(), None

    def update(self, values: dict) -> None:
        gen, total = int(values['generation']), int(values['generations'])
        if not self.tty and gen == self.last:
            return
        done = int(30 * gen / max(total, 1))
        if 'best_cost' in values:
            figure = f'best cost {float(values["best_cost"]):.4f}'
        elif 'hypervolume' in values:
            figure = f'front {values.get("front_size", "?")}, HV {float(values["hypervolume"]):.3g}'
        else:
            figure = values['state']
        eta = float(values['eta'])
        line = (f'[{"#" * done}{"." * (30 - done)}] {gen}/{total} generations, {values["evaluations"]}/'
                f'{values["budget"]} evaluations, {figure}, {float(values["elapsed"]):.1f} s'
                + ('' if eta != eta else f', eta {eta:.0f} s'))
        self.stream.write(f'\r{line}\033[K' if self.tty else line + '\n')
        self.stream.flush()
        self.last = gen

    def close(self) -> None:
        if self.tty and self.last is not None:
            self.stream.write('\n')


class ProgressWatcher:
    """Follows ``optimiser/progress`` in a ROS context of its own."""

    def __init__(self, namespace: str | None, on_status):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticStatus
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        from ..nodes.processes import localhost_dds
        from ..nodes.interface import PROGRESS_TOPIC, RESULT_QOS
        localhost_dds()
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('dronetune_tune', namespace=namespace or '', context=self.context)
        self.node.create_subscription(DiagnosticStatus, PROGRESS_TOPIC,
                                      lambda msg: on_status({kv.key: kv.value for kv in msg.values}), RESULT_QOS)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self, timeout: float) -> None:
        self.executor.spin_once(timeout_sec=timeout)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


class Interrupts:
    """SIGINT, SIGTERM and SIGHUP (the terminal closed) ask the run to stop: the first is noted and the loop
    stops between its steps, since an exception raised wherever the main thread is can land inside rclpy's C++
    layer or between a node's start and its clean-up (docs/ros.md, "Signals and faults")."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __enter__(self):
        self.signal = None
        self._previous = {sig: signal.signal(sig, self._note) for sig in self.SIGNALS}
        return self

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)

    def _note(self, signum, frame) -> None:
        if self.signal is None:
            self.signal = signum


def _node_blocks(files, namespace: str) -> dict:
    """The parameters each node will get from ``files`` (later files and blocks win), matched as rcl
    matches node names in ``namespace``."""
    from ..nodes.specs import matches
    out = {node: {} for node in ('simulator', 'controller', 'optimiser')}
    for path in files:
        for pattern, values in read_param_file(path, strict=True).items():
            for node in out:
                if matches(pattern, f'{namespace.rstrip("/")}/{node}'):
                    out[node].update(values)
    return out


#: Most simulator/controller pairs of one tuning: a pair holds some 250 MB, and each wants a CPU of its own.
MAX_WORKERS = 32


def planned_runs(files, out: Path, namespace: str = '/', backend: str = 'ros', pair: str | None = None,
                 runs: int | None = None) -> list:
    """The settings of every run the optimiser will tune (``runs`` seeds from its ``seed``; default:
    its ``runs``), after checking every node's block in ``files`` as the node would at start
    (ValueError naming the first problem); the simulator and controller are checked as they would
    run in the namespace ``pair`` (default: the optimiser's)."""
    from ..model import split_config
    from ..nodes import specs
    from ..tuning.settings import TuningSettings
    blocks = _node_blocks(files, namespace)
    if backend == 'ros':
        helpers = _node_blocks(files, pair or namespace)
        specs.check_block('simulator', helpers['simulator'], specs.SIMULATOR, specs.check_simulator)
        block = helpers['controller']
        family = split_config({k: v for k, v in block.items() if k in specs.MODEL}, source='controller parameters')
        specs.check_block('controller', block, specs.controller_table(family[1].controller, family[0]),
                          specs.check_controller)
    optimiser = blocks['optimiser']
    algorithm = optimiser.get('algorithm', specs.OPTIMISER['algorithm'].default)
    if not isinstance(algorithm, str):
        raise ValueError(f"optimiser: parameter 'algorithm' must be a string, got {algorithm!r}")
    if runs is not None:
        optimiser = {**optimiser, 'runs': runs}
    model = {k: v for k, v in optimiser.items() if k in specs.MODEL}
    params, scenario = split_config(model, source=' + '.join(map(str, files)))
    tuned = optimiser.get('tuned')
    tuned = tuned if isinstance(tuned, list) and all(isinstance(n, str) for n in tuned) else None   # else refused below
    table = specs.optimiser_table(algorithm, controller=scenario.controller, tuned=tuned, params=params)
    specs.check_block('optimiser', optimiser, table, specs.check_optimiser)
    scenarios = optimiser.get('scenarios', {})
    return TuningSettings.campaign({**optimiser, 'output_dir': str(out)}, params, scenario, scenarios=scenarios,
                                   namespace=namespace)


def check_namespace(namespace: str | None) -> str:
    """The absolute namespace for ``--namespace`` (``w0`` is ``/w0``), or ValueError saying why not."""
    if not namespace:
        return '/'
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace
    absolute = namespace if namespace.startswith('/') else '/' + namespace
    try:
        validate_namespace(absolute)
    except InvalidNamespaceException as err:
        why = ' '.join(str(err).split()).split(': ', 1)[-1]
        raise ValueError(f'--namespace {namespace!r} is not a ROS namespace: {why}') from None
    return absolute


def check_output(out: Path) -> None:
    """``--out`` must be a directory this process can write in (created if missing)."""
    if out.exists() and not out.is_dir():
        raise ValueError(f'--out {out} is not a directory')
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f'.dronetune-write-check-{os.getpid()}'
        probe.write_bytes(b'')
        probe.unlink()
    except OSError as err:
        raise ValueError(f'--out {out}: cannot write there ({err.strerror})') from None


def check_run_dir(run_dir: Path, resume: bool, overwrite: bool) -> None:
    """What the optimiser would refuse about the run directory, said before the nodes start."""
    from ..tuning.files import RunFiles, RunLock
    RunLock(run_dir, create=False).release()   # refused now if a run holds the directory
    files = RunFiles(run_dir)
    if resume and not files.checkpoint.exists():
        files.read_checkpoint()  # raises the message: no checkpoint yet
    if not resume and not overwrite and files.holds_run():
        raise ValueError(f'{run_dir} already holds a run; continue it with --resume or replace it with --overwrite')


def tune(experiment: str | Path, backend: str = 'ros', out: str | Path = 'results', resume: bool = False,
         namespace: str | None = None, cpu: int | None = None, progress=None, overwrite: bool = False,
         record: bool = False, workers: int = 1, runs: int | None = None, separate: bool = False,
         vehicle: str | None = None) -> TuneResult:
    """Run one tuning with the node processes; ``progress(values)`` gets each progress message.

    ``cpu`` is where the simulator and controller run (None: anywhere); ``workers`` > 1 starts that
    many pairs, in ``<namespace>/w0`` ..., each on a CPU of its own. Each pair is one ``pair`` process
    (the two nodes composed, the fast lockstep), or with ``separate`` a simulator and a controller
    process. ``vehicle`` (a preset or a vehicle file) is every node's ``vehicle`` key (a parameter file of
    its own, read last, kept in the logs); the experiment's physical keys still win over its figures. A
    Ctrl-C, SIGTERM or SIGHUP stops
    the nodes (the checkpoint stays) and gives an interrupted result instead of an exception. Bad
    input raises ValueError before any node starts.
    """
    from ..nodes.processes import staggered, start_node, stop_all, worker_cpus
    from ..nodes.specs import worker_namespaces

    from ..tuning.tuning import check_resume_overwrite
    check_resume_overwrite(resume, overwrite)
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise ValueError(f'--workers must be an integer >= 1 and <= {MAX_WORKERS}, got {workers!r}')

    experiment, out = Path(experiment), Path(out)
    namespace = check_namespace(namespace)
    files = list(dict.fromkeys([config_file('quadrotor.yaml').resolve(), experiment.resolve()]))
    logs = out / 'logs' / (namespace.strip('/').replace('/', '_') or 'root')
    if vehicle is not None:
        from ..model.params import vehicle_keys
        from ..tuning.files import atomic_write, parameter_file
        vehicle_keys({'vehicle': vehicle})   # a bad vehicle stops here, before any node
        logs.mkdir(parents=True, exist_ok=True)
        files.append(atomic_write(logs / 'vehicle.yaml', parameter_file({'/**': {'vehicle': vehicle}},
                                                                       f'--vehicle {vehicle}')))
    pairs = [f'{namespace.rstrip("/")}/{w}' if w else namespace for w in worker_namespaces(workers)]
    run_dirs = [s.run_dir for s in planned_runs(files, out, namespace, backend, pairs[0], runs)]
    check_output(out)
    for run_dir in run_dirs:
        check_run_dir(run_dir, resume, overwrite)
    ns = None if namespace == '/' else namespace
    procs, pairs_of, watcher, failure = [], [], None, ''
    start = time.monotonic()
    with Interrupts() as stop:
        try:
            if backend == 'ros':
                cpus = [cpu] if workers == 1 else worker_cpus(workers)
                for pair, where in staggered(zip(pairs, cpus)):
                    if stop.signal:
                        break
                    pair_logs = logs / pair[len(namespace):].strip('/') if pair != namespace else logs
                    pairs_of.append([start_node(name, pair_logs, files, None if pair == '/' else pair, cpu=where)
                                     for name in (('simulator', 'controller') if separate else ('pair',))])
                    procs += pairs_of[-1]
            if not stop.signal:
                optimiser = start_node('optimiser', logs, files, ns,
                                       {'output_dir': str(out), 'backend': backend, 'resume': resume,
                                        'overwrite': overwrite, 'launcher': 'dronetune tune', 'workers': workers,
                                        **({'record': True} if record else {}), **({'runs': runs} if runs else {})})
                procs.append(optimiser)
                watcher = ProgressWatcher(ns, progress or (lambda values: None))
            reported = set()
            while not stop.signal and optimiser.running:
                watcher.spin(0.2)
                broken = [pair for pair in pairs_of if any(not p.running for p in pair)]
                if broken and len(broken) == len(pairs_of):  # no pair left to run the episodes
                    failure = next(p for p in broken[0] if not p.running).ending()
                    break
                for p in (p for pair in broken for p in pair if not p.running and p not in reported):
                    reported.add(p)  # the optimiser gives the pair up and the others go on
                    print(f'dronetune: {p.ending()}; the other workers go on', file=sys.stderr)
        finally:
            if watcher is not None:
                watcher.close()
            stop_all(procs)
        interrupted = stop.signal is not None
    code = 130 if interrupted else (1 if failure else procs[-1].returncode)
    if code and not interrupted and not failure:
        failure = procs[-1].ending()
    return TuneResult(code, interrupted, run_dirs[0], logs, time.monotonic() - start, failure, run_dirs)


def run(args) -> int:
    from ..nodes.processes import lockstep_cpu

    experiment = Path(args.params_file) if args.params_file else config_file('paper.yaml')
    cpu = lockstep_cpu(args.lockstep_cpu) if args.separate or args.lockstep_cpu is not None else None
    bar = ProgressBar()
    try:
        result = tune(experiment, args.backend, args.out, args.resume, args.namespace, cpu, bar.update,
                      args.overwrite, args.record, args.workers, args.runs, args.separate, args.vehicle)
    finally:
        bar.close()
    if result.interrupted:
        kept = [d for d in result.run_dirs if (d / 'checkpoint.npz').exists()]
        if kept:
            print(f'dronetune: interrupted; the checkpoint in {", ".join(map(str, kept))} keeps the generations done '
                  '(continue with the same command and --resume)', file=sys.stderr)
        else:
            print(f'dronetune: interrupted before the first generation was done; no checkpoint in {result.run_dir}',
                  file=sys.stderr)
        return 130
    if result.returncode:
        print(f'dronetune: error: {result.failure} (logs in {result.log_dir})', file=sys.stderr)
        return result.returncode
    for where in result.run_dirs:
        summary = result.summary(where) or {}
        chosen = summary.get('selection', {})
        print(f'results: {where}')
        if chosen:
            stack = family(summary.get('controller', 'luukkonen'))
            reference = stack.REFERENCE if stack is not None else 'conventional'
            print(f'chosen by {chosen["rule"]}: cost {chosen["cost"]:.6g} ({reference} {summary["reference_cost"]:.6g}); '
                  f'gains in {where}/{summary.get("gains_file", "best_gains.yaml")}')
    return 0
