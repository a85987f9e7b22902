"""The files of a tuning run (design §6), written atomically; ROS-free.

Every file is written to a temporary sibling and renamed over its name, so a reader (or a crash)
sees either the previous complete version or the new one, never half a file. Numbers in CSV and
YAML files are written with ``repr`` (17 significant digits), so they read back bit for bit.
"""
from __future__ import annotations

import array
import csv
import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..model import CONVENTIONAL_GAINS, GAIN_NAMES, KI_NAMES, OBJECTIVE_NAMES, read_param_file, rollout
from ..model.params import PHYSICAL_KEYS, SCENARIO_KEYS

OBJECTIVE_COLUMNS = tuple(f'F_{name}' for name in OBJECTIVE_NAMES)
#: The controller's anti-windup parameters in a gains file (4 values each, phi theta psi z).
WINDUP_KEYS = ('integral_limit', 'integral_gate')
_UMASK = os.umask(0)
os.umask(_UMASK)


def atomic_write(path: str | Path, data: str | bytes, mode: int = 0o666) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same directory and a rename.

    The file gets ``mode`` less the umask (mkstemp alone would make it 0600).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f'.{path.name}.', suffix='.tmp')
    try:
        os.chmod(tmp, mode & ~_UMASK)
        with os.fdopen(fd, 'wb') as stream:
            stream.write(data.encode() if isinstance(data, str) else data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _cell(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value)).lower()
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def csv_text(header, rows) -> str:
    """CSV with a header row; floats as ``repr`` so that they read back exactly."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator='\n')
    writer.writerow(header)
    writer.writerows([_cell(v) for v in row] for row in rows)
    return out.getvalue()


def read_csv(path: str | Path) -> dict:
    """Columns of a CSV written here: name -> float array (non-numeric columns stay strings)."""
    with open(path, newline='') as stream:
        rows = list(csv.reader(stream))
    header, body = rows[0], rows[1:]
    twice = next((name for j, name in enumerate(header) if name in header[:j]), None)
    if twice is not None:
        raise ValueError(f'{path}: column {twice!r} is given twice')
    columns = {}
    for j, name in enumerate(header):
        cells = [row[j] for row in body]
        try:
            columns[name] = np.array([float(c) for c in cells])
        except ValueError:
            columns[name] = np.array(cells)
    return columns


def history_csv(history: list) -> str:
    """One row per generation; the columns are every key the history entries carry, in order."""
    keys = []
    for entry in history:
        keys += [k for k in entry if k not in keys]
    return csv_text(keys, [[entry.get(k, '') for k in keys] for entry in history])


def points_csv(X, F, weights, generations=None, names=GAIN_NAMES) -> str:
    """Gains (columns ``names``), objectives and weighted cost per row (with the generation of each row if given)."""
    X, F = np.asarray(X, dtype=float).reshape(-1, len(names)), np.asarray(F, dtype=float)
    cost = F @ np.asarray(weights, dtype=float)
    header = [*names, *OBJECTIVE_COLUMNS, 'cost']
    rows = [[*x, *f, c] for x, f, c in zip(X, F, cost)]
    if generations is not None:
        header = ['generation', *header]
        rows = [[int(g), *row] for g, row in zip(generations, rows)]
    return csv_text(header, rows)


def parameter_file(blocks: dict, comment: str = '') -> str:
    """A ROS 2 parameter file: ``{node: {param: value}}`` under ``ros__parameters``."""
    body = {node: {'ros__parameters': params} for node, params in blocks.items()}
    head = ''.join(f'# {line}\n' for line in comment.splitlines())
    return head + yaml.safe_dump(body, sort_keys=False, default_flow_style=None, width=100)


def ros_value(value):
    """A parameter value as ROS types it: tuples and arrays of numbers as lists of floats (of strings or
    booleans as lists of them), numpy scalars as Python."""
    if isinstance(value, (tuple, list, np.ndarray, array.array)):
        if len(value) and all(isinstance(v, (str, bool, np.bool_)) for v in value):
            return [v if isinstance(v, str) else bool(v) for v in value]
        return [float(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def model_block(params, scenario) -> dict:
    """The shared ``/**`` block (physical and scenario keys) of ``params`` and ``scenario``; the paper's
    vehicle, its ``+`` layout and its controller stay implicit (rcl refuses an empty list, and a paper run's files and
    fingerprint stay what they were)."""
    block = {key: ros_value(getattr(params, key)) for key in PHYSICAL_KEYS
             if not (key == 'vehicle' and params.vehicle == 'paper') and not (key == 'rotors' and not params.rotors)}
    block.update({key: ros_value(getattr(scenario, key)) for key in SCENARIO_KEYS
                  if not (key == 'controller' and scenario.controller == 'luukkonen')})
    return block


def gains_block(gains, windup=None) -> dict:
    """Controller parameters of one gain set (8 PD gains, or 12 with the integral gains): every gain as a
    one-value array (all drones), and a PID set's anti-windup ``windup`` = (integral_limit, integral_gate)."""
    values = np.asarray(gains, dtype=float).ravel()
    block = {name: [float(v)] for name, v in zip(GAIN_NAMES + KI_NAMES, values)}
    if windup is not None:
        block['integral_limit'], block['integral_gate'] = ([float(v) for v in w] for w in windup)
    return block


@dataclass(frozen=True)
class GainSet:
    """A controller's gains: ``gains`` [8] (GAIN_NAMES), ``ki`` [4] (KI_NAMES) and the anti-windup."""

    label: str
    gains: np.ndarray
    ki: np.ndarray
    integral_limit: tuple | None = None
    integral_gate: tuple | None = None

    @classmethod
    def conventional(cls) -> 'GainSet':
        return cls('conventional', CONVENTIONAL_GAINS.copy(), np.zeros(4))

    @classmethod
    def default(cls) -> 'GainSet':
        """The chosen vehicle's default gains for Luukkonen's law: the conventional ones on every vehicle. The
        law commands accelerations (torque = I (Kp e - Kd rate), thrust = m (g + ...) / cos cos), so the same
        gains give every vehicle the paper drone's closed-loop poles about hover, s^2 + Kd s + Kp per axis
        (z: + A_z / m, its drag), which is the rule (docs/vehicles.md; test/test_vehicles.py)."""
        return cls('default', CONVENTIONAL_GAINS.copy(), np.zeros(4))

    def fly(self, scenarios, traces: bool = False):
        """Its episodes in ``scenarios`` (ScenarioArrays) on the model, with their trajectories if ``traces``."""
        return rollout(self.gains, ki=self.ki, traces=traces, scenarios=scenarios, integral_limit=self.integral_limit,
                       integral_gate=self.integral_gate)


def read_gains(path: str | Path) -> GainSet:
    """The gain set of a controller parameter file (a run's ``best_gains.yaml``, PD or PID).

    Reads the ``controller`` block (any namespace) or a plain mapping; a gain is a number or a
    one-value list; absent integral gains are zero. Errors name the file and the key.
    """
    blocks = read_param_file(path)
    names = [n for n in blocks if n.rsplit('/', 1)[-1] == 'controller'] or [n for n in blocks if n == '/**']
    if not names:
        raise ValueError(f'{path}: no controller block (expected /**/controller: ros__parameters: kp_phi: ...)')
    block = blocks[names[-1]]
    unknown = sorted(set(block) - set(GAIN_NAMES + KI_NAMES + WINDUP_KEYS + ('batch_size',)))
    if unknown:
        raise ValueError(f'{path}: unknown controller parameter {unknown[0]!r}')

    def value(name, default=None):
        v = block.get(name, default)
        if v is None:
            raise ValueError(f'{path}: {name} is missing')
        v = v[0] if isinstance(v, list) and len(v) == 1 else v
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
            raise ValueError(f'{path}: {name} must be a number >= 0 (or a one-value list), got {block.get(name)!r}')
        return float(v)

    windup = []
    for name in WINDUP_KEYS:
        four = block.get(name)
        if four is not None:
            if not isinstance(four, list) or len(four) != 4 or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and 0 < v < float('inf') for v in four):
                raise ValueError(f'{path}: {name} must be 4 numbers > 0, got {four!r}')
            four = tuple(float(v) for v in four)
        windup.append(four)
    return GainSet(str(path), np.array([value(n) for n in GAIN_NAMES]), np.array([value(n, 0.0) for n in KI_NAMES]),
                   *windup)


#: Most gain sets read from one front.csv or evaluations.csv.
MAX_GAIN_ROWS = 1000


def read_gain_rows(path: str | Path) -> list:
    """Every row of a run's ``front.csv`` (or ``evaluations.csv``) as a GainSet labelled ``path#row``.

    Rows carry GAIN_NAMES columns, and KI_NAMES ones for a PID tuning, whose anti-windup is that of the
    ``best_gains.yaml`` beside the file (the run's). Errors name the file and the column.
    """
    path = Path(path)
    try:
        columns = read_csv(path)
    except (OSError, IndexError, UnicodeDecodeError) as err:
        raise ValueError(f'{path}: cannot read gain sets ({err})') from None
    missing = [name for name in GAIN_NAMES if name not in columns]
    if missing:
        raise ValueError(f'{path}: no {missing[0]} column (expected a front.csv of a run: {", ".join(GAIN_NAMES)}, ...)')
    names = GAIN_NAMES + tuple(name for name in KI_NAMES if name in columns)
    for name in names:
        values = columns[name]
        if values.dtype.kind != 'f' or not np.all(np.isfinite(values)) or np.any(values < 0):
            raise ValueError(f'{path}: column {name} must hold numbers >= 0')
    if len(columns[GAIN_NAMES[0]]) > MAX_GAIN_ROWS:
        raise ValueError(f'{path}: {len(columns[GAIN_NAMES[0]]):,} gain sets; validate takes at most {MAX_GAIN_ROWS:,} '
                         'from one file (each costs its margins, about a second, and a pass over the set)')
    beside = path.with_name('best_gains.yaml')
    windup = read_gains(beside) if len(names) > len(GAIN_NAMES) and beside.exists() else None
    rows = []
    for r in range(len(columns[GAIN_NAMES[0]])):
        ki = np.array([columns[n][r] if n in columns else 0.0 for n in KI_NAMES])
        rows.append(GainSet(f'{path}#{r}', np.array([columns[n][r] for n in GAIN_NAMES]), ki,
                            *((windup.integral_limit, windup.integral_gate) if windup else ())))
    if not rows:
        raise ValueError(f'{path}: no gain sets')
    return rows


#: Version of the checkpoint layout (``checkpoint.npz``), refused when it differs.
CHECKPOINT_FORMAT = 1
#: The files whose presence makes a directory hold a run worth keeping.
_RUN_MARKERS = ('checkpoint.npz', 'summary.json', 'evaluations.csv', 'checkpoint.pkl')


class RunLock:
    """A run directory held by one process: an exclusive ``flock`` on ``<output_dir>/.<run_id>.lock``
    (which holds the holder's pid), released by :meth:`release` or when the process ends, a SIGKILL
    included. Runs of one process share its hold (a stopped run and its resume, in tests)."""

    _held: dict = {}   # lock path -> [fd, holders] of this process

    def __init__(self, run_dir: Path, create: bool = True):
        import fcntl
        self.path, self._holding = Path(run_dir).parent.resolve() / f'.{Path(run_dir).name}.lock', False
        if self.path in self._held:
            self._held[self.path][1] += 1
            self._holding = True
            return
        if not create and not self.path.exists():
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode(errors='replace').strip() or '?'
            os.close(fd)
            raise ValueError(f'{run_dir} is in use by another run (pid {holder}): wait for it to end, or give this '
                             'one another run_id or output directory') from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._held[self.path] = [fd, 1]
        self._holding = True

    def release(self) -> None:
        if self._holding:
            self._holding = False
            held = self._held[self.path]
            held[1] -= 1
            if not held[1]:
                os.close(self._held.pop(self.path)[0])

    def __del__(self):
        try:
            self.release()
        except Exception:  # noqa: BLE001 - at interpreter exit the lock goes with the process anyway
            pass


class RunFiles:
    """The paths of a run directory ``<output_dir>/<run_id>/`` and their writers."""

    def __init__(self, run_dir: str | Path):
        self.dir = Path(run_dir)
        self.parameters = self.dir / 'parameters.yaml'
        self.history = self.dir / 'history.csv'
        self.evaluations = self.dir / 'evaluations.csv'
        self.front = self.dir / 'front.csv'
        self.best_gains = self.dir / 'best_gains.yaml'
        self.best_params = self.dir / 'best_gains.params'   # a px4 run's, for QGroundControl
        self.best_parm = self.dir / 'best_gains.parm'       # an ardupilot run's, for Mission Planner
        self.checkpoint = self.dir / 'checkpoint.npz'
        self.summary = self.dir / 'summary.json'
        self.report = self.dir / 'report.md'
        self.history_plot = self.dir / 'history.png'
        self.front_plot = self.dir / 'front.png'

    @property
    def results(self) -> tuple:
        """Every file a run writes (parameters.yaml aside)."""
        return (self.checkpoint, self.history, self.evaluations, self.front, self.best_gains, self.best_params,
                self.best_parm, self.summary, self.report, self.history_plot, self.front_plot, self.dir / 'checkpoint.pkl')

    def holds_run(self) -> bool:
        """True if the directory holds a checkpoint or results of a run."""
        return any((self.dir / name).exists() for name in _RUN_MARKERS)

    def remove_temporaries(self) -> None:
        """Delete what an interrupted atomic write left behind (a SIGKILL between write and rename)."""
        for path in self.dir.glob('.*.tmp'):
            path.unlink(missing_ok=True)

    def write_checkpoint(self, meta: dict, X: np.ndarray, F: np.ndarray, sizes) -> None:
        """The evaluated points of every finished generation and a JSON description: data only.

        Never group- or world-writable, whatever the umask.
        """
        buffer = io.BytesIO()
        np.savez(buffer, X=np.asarray(X, dtype=float), F=np.asarray(F, dtype=float),
                 sizes=np.asarray(sizes, dtype=np.int64),
                 meta=np.frombuffer(json.dumps({'format': CHECKPOINT_FORMAT, **meta}, default=ros_value).encode(),
                                        dtype=np.uint8))
        atomic_write(self.checkpoint, buffer.getvalue(), mode=0o644)

    def read_checkpoint(self) -> tuple:
        """(meta, X, F, sizes) of the checkpoint, validated; ValueError saying what is wrong.

        Loaded without pickle, so the file cannot run code whatever it holds.
        """
        where = f'cannot resume from {self.checkpoint}'
        if not self.checkpoint.exists():
            old = self.dir / 'checkpoint.pkl'
            extra = (f' ({old.name} of an older version is not loaded: a pickle can run code)' if old.exists()
                     else '')
            raise ValueError(f'no checkpoint yet in {self.dir}{extra}: nothing to resume; start the run afresh')
        try:
            with np.load(self.checkpoint, allow_pickle=False) as data:
                if set(data.files) != {'X', 'F', 'sizes', 'meta'}:
                    raise ValueError(f'unexpected arrays {sorted(data.files)}')
                X, F, sizes, raw = data['X'], data['F'], data['sizes'], data['meta']
            meta = json.loads(raw.tobytes().decode())
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, UnicodeDecodeError) as err:
            raise ValueError(f'{where}: not a dronetune checkpoint ({" ".join(str(err).split())})') from None
        if not isinstance(meta, dict) or meta.get('format') != CHECKPOINT_FORMAT:
            raise ValueError(f'{where}: checkpoint format {meta.get("format") if isinstance(meta, dict) else meta!r}, '
                             f'this version reads format {CHECKPOINT_FORMAT}')
        if (X.dtype != np.float64 or F.dtype != np.float64 or sizes.dtype != np.int64 or X.ndim != 2
                or F.ndim != 2 or sizes.ndim != 1 or len(X) != len(F) or int(sizes.sum()) != len(X)
                or np.any(sizes <= 0) or not np.all(np.isfinite(F)) or not np.all(np.isfinite(X))):
            raise ValueError(f'{where}: inconsistent arrays (X {X.shape} {X.dtype}, F {F.shape} {F.dtype}, '
                             f'sizes {sizes.tolist()})')
        return meta, X, F, sizes

    def write_json(self, path: Path, data: dict) -> None:
        atomic_write(path, json.dumps(data, indent=2, default=ros_value) + '\n')

    def write_figure(self, path: Path, figure) -> None:
        buffer = io.BytesIO()
        figure.savefig(buffer, format='png', dpi=110)
        atomic_write(path, buffer.getvalue())
