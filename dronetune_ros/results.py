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
from pathlib import Path

import numpy as np
import yaml

from .model import GAIN_NAMES, OBJECTIVE_NAMES
from .model.params import PHYSICAL_KEYS, SCENARIO_KEYS

OBJECTIVE_COLUMNS = tuple(f'F_{name}' for name in OBJECTIVE_NAMES)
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


def points_csv(X, F, weights, generations=None) -> str:
    """Gains, objectives and weighted cost per row (with the generation of each row if given)."""
    X, F = np.asarray(X, dtype=float).reshape(-1, len(GAIN_NAMES)), np.asarray(F, dtype=float)
    cost = F @ np.asarray(weights, dtype=float)
    header = [*GAIN_NAMES, *OBJECTIVE_COLUMNS, 'cost']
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
    """A parameter value as ROS types it: tuples and arrays as lists of floats, numpy scalars as Python."""
    if isinstance(value, (tuple, list, np.ndarray, array.array)):
        return [float(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def model_block(params, scenario) -> dict:
    """The shared ``/**`` block (physical and scenario keys) of ``params`` and ``scenario``."""
    block = {key: ros_value(getattr(params, key)) for key in PHYSICAL_KEYS}
    block.update({key: ros_value(getattr(scenario, key)) for key in SCENARIO_KEYS})
    return block


def gains_block(gains) -> dict:
    """Controller parameters of one gain set: every gain as a one-value array (all drones)."""
    return {name: [float(v)] for name, v in zip(GAIN_NAMES, np.asarray(gains, dtype=float).ravel())}


#: Version of the checkpoint layout (``checkpoint.npz``), refused when it differs.
CHECKPOINT_FORMAT = 1
#: The files whose presence makes a directory hold a run worth keeping.
_RUN_MARKERS = ('checkpoint.npz', 'summary.json', 'evaluations.csv', 'checkpoint.pkl')


class RunFiles:
    """The paths of a run directory ``<output_dir>/<run_id>/`` and their writers."""

    def __init__(self, run_dir: str | Path):
        self.dir = Path(run_dir)
        self.parameters = self.dir / 'parameters.yaml'
        self.history = self.dir / 'history.csv'
        self.evaluations = self.dir / 'evaluations.csv'
        self.front = self.dir / 'front.csv'
        self.best_gains = self.dir / 'best_gains.yaml'
        self.checkpoint = self.dir / 'checkpoint.npz'
        self.summary = self.dir / 'summary.json'
        self.report = self.dir / 'report.md'
        self.history_plot = self.dir / 'history.png'
        self.front_plot = self.dir / 'front.png'

    @property
    def results(self) -> tuple:
        """Every file a run writes (parameters.yaml aside)."""
        return (self.checkpoint, self.history, self.evaluations, self.front, self.best_gains, self.summary,
                self.report, self.history_plot, self.front_plot, self.dir / 'checkpoint.pkl')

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
