"""A tuning run, ROS-free: ask -> evaluate -> tell -> checkpoint per generation, then the results.

The optimiser node and the in-process backend both drive :class:`Tuning`; only the evaluator
differs (``RosEvaluator`` through the simulator and controller nodes, or the model in process).
After every generation a checkpoint records the evaluated points (data only: arrays and JSON).
Resuming replays them: a fresh algorithm with the run's seed asks again, each ask must equal the
recorded one bit for bit, and is told the recorded objectives, so the run continues to exactly the
result of an uninterrupted run without evaluating anything twice and without loading code.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..metrics import hypervolume, nondominated
from ..model import OBJECTIVE_NAMES
from ..optim import make_algorithm
from ..optim.drone import DroneTuningProblem
from ..paramfiles import qgc
from ..optim.selection import select
from ..stability import describe as describe_margins
from ..stability import gain_set_margins
from .files import RunFiles, RunLock, atomic_write, gains_block, history_csv, model_block, parameter_file, points_csv, ros_value
from .settings import TuningSettings

#: Rows of a checkpoint flown again at resume besides each generation's best (Tuning._verify).
VERIFIED_SAMPLE = 8


class RunDirectoryError(ValueError):
    """The run directory holds a run nobody asked to resume or overwrite, or has nothing to resume."""


@dataclass
class Outcome:
    """The end of a run: where its files are, the front, and the chosen gain set."""

    run_dir: Path
    X: np.ndarray
    F: np.ndarray
    index: int
    method: str
    gains: np.ndarray
    objectives: np.ndarray
    cost: float
    summary: dict


class Tuning:
    """One run of ``settings`` with ``evaluator`` (gains[N, 8] -> objectives[N, 4]; default: in process).

    ``resume`` continues from the run directory's checkpoint (an error if there is none, or if the
    settings differ); otherwise a directory that already holds a run is an error unless
    ``overwrite``. ``record`` is what ``parameters.yaml`` records for the optimiser (default: the settings).
    """

    def __init__(self, settings: TuningSettings, evaluator=None, resume: bool = False, overwrite: bool = False,
                 record: dict | None = None):
        check_resume_overwrite(resume, overwrite)
        self.settings = s = settings
        self.files = RunFiles(s.run_dir)
        self.lock = RunLock(self.files.dir)   # two runs never write one directory (issue 27)
        self.problem = DroneTuningProblem(s.params, s.scenario, evaluator, s.lower_bounds, s.upper_bounds,
                                          tune_integral=s.tune_integral, scenarios=s.scenario_set,
                                          evaluation=s.evaluation, plant=s.plant, plant_options=s.plant_options,
                                          tuned=s.tuned, margin_floors=s.margin_floors,
                                          margin_conditions=s.margin_conditions)
        self.evaluator = self.problem.evaluator
        self.weights = np.array(s.scenario.weights)
        self.seconds = {'run': 0.0, 'evaluation': 0.0}
        self.resumed = resume
        if resume:
            if not self.files.checkpoint.exists():
                try:
                    self.files.read_checkpoint()
                except ValueError as err:
                    raise RunDirectoryError(str(err)) from None
            meta, X, F, sizes = self.files.read_checkpoint()
            _same_settings(meta.get('fingerprint', {}), s.fingerprint(), self.files.checkpoint)
            self.algorithm = self._new_algorithm()
            self._replay(X, F, sizes, meta)
            self._verify(X, F, sizes)
        else:
            if self.files.holds_run() and not overwrite:
                raise RunDirectoryError(f'{self.files.dir} already holds a run; resume it or overwrite it')
            self.algorithm = self._new_algorithm()
        # A run being replaced stays whole until this one has a generation to show (see step).
        self._replacing = not resume and self.files.holds_run()
        self._record = s.parameters() if record is None else {k: ros_value(v) for k, v in record.items()}
        if not self._replacing:
            self._write_parameters()

    def _write_parameters(self) -> None:
        self.files.remove_temporaries()
        atomic_write(self.files.parameters, parameter_file(
            {'/**': {**model_block(self.settings.params, self.settings.scenario), **self.settings.scenario_set.describe()},
             '/**/optimiser': self._record},
            f'Effective parameters of run {self.settings.run_id}.'))

    def _new_algorithm(self):
        s = self.settings
        algorithm = make_algorithm(s.algorithm, **s.algorithm_options())
        initial = np.reshape(s.seeds, (-1, len(s.variables))) if s.seeds else None
        return algorithm.setup(self.problem, seed=s.seed, initial=initial)

    def _replay(self, X, F, sizes, meta) -> None:
        """Bring the fresh algorithm to the checkpoint's generation by telling it the recorded objectives."""
        history = meta.get('history', [])
        if len(history) != len(sizes):
            raise ValueError(f'cannot resume from {self.files.checkpoint}: {len(sizes)} generations of points '
                             f'but {len(history)} of history')
        start = 0
        for generation, size in enumerate(sizes):
            asked = self.algorithm.ask()
            recorded = X[start:start + size]
            if asked.shape != recorded.shape or not np.array_equal(asked, recorded):
                raise ValueError(f'cannot resume from {self.files.checkpoint}: generation {generation} does not '
                                 'replay (the file was changed, or written by another version)')
            self.algorithm.tell(F[start:start + size])
            start += size
        self.algorithm.history[:] = history  # the wall-clock figures of the original run
        self.algorithm._elapsed = history[-1]['elapsed'] if history else 0.0
        self.seconds = {key: float(meta.get('seconds', {}).get(key, 0.0)) for key in self.seconds}

    def _verify(self, X, F, sizes) -> None:
        """Fly again each generation's best row and a seeded sample of the others, and refuse the checkpoint
        unless each gives its recorded objectives bit for bit: the replay checks only the asks, which a
        rank-preserving change of the objectives leaves as they were (issue 27)."""
        where = f'cannot resume from {self.files.checkpoint}'
        if not (np.isfinite(F).all() and (F >= 0).all()):
            row = int(np.flatnonzero(~(np.isfinite(F) & (F >= 0)).all(axis=1))[0])
            raise ValueError(f'{where}: row {row} has objectives {F[row].tolist()}; objectives are finite and >= 0')
        bounds, cost = np.cumsum([0, *sizes]), F @ self.weights
        rows = {int(a + np.argmin(cost[a:b])) for a, b in zip(bounds[:-1], bounds[1:]) if b > a}
        rng = np.random.default_rng([self.settings.seed, len(F)])
        rows |= {int(r) for r in rng.choice(len(F), min(VERIFIED_SAMPLE, len(F)), replace=False)}
        rows = sorted(rows)
        again = np.asarray(self.problem.evaluate(X[rows]), dtype=float)
        for row, flown in zip(rows, again):
            if not np.array_equal(flown, F[row]):
                generation = int(np.searchsorted(bounds, row, side='right') - 1)
                raise ValueError(f'{where}: row {row} (generation {generation}) has objectives {F[row].tolist()} '
                                 f'in the file but {flown.tolist()} flown again: the file was changed')

    @property
    def generation(self) -> int:
        """Generations evaluated so far."""
        return self.algorithm.generation

    @property
    def done(self) -> bool:
        return not self.algorithm.has_next()

    def step(self) -> dict:
        """Evaluate one generation, tell the algorithm, write the checkpoint; returns the history entry."""
        X = self.ask()
        start = time.perf_counter()
        F = self.problem.evaluate(X)
        return self.tell(F, time.perf_counter() - start)

    def ask(self) -> np.ndarray:
        """The next generation's candidates (a campaign evaluates them with other runs')."""
        return self.algorithm.ask()

    def tell(self, F, evaluation_seconds: float) -> dict:
        """The objectives of the candidates asked, and the time their evaluation took: tell the
        algorithm, write the checkpoint and history; returns the history entry."""
        start = time.perf_counter()
        info = self.algorithm.tell(F)
        self.seconds['evaluation'] += evaluation_seconds
        self.seconds['run'] += evaluation_seconds + time.perf_counter() - start
        if self._replacing:  # the first generation of an overwriting run: now the old run goes
            for path in self.files.results:
                path.unlink(missing_ok=True)
            self._write_parameters()
            self._replacing = False
        result = self.algorithm.result()
        sizes = np.diff([0] + [h['evaluations'] for h in result.history])
        self.files.write_checkpoint({'fingerprint': self.settings.fingerprint(), 'history': result.history,
                                     'seconds': self.seconds}, result.X_evaluated, result.F_evaluated, sizes)
        atomic_write(self.files.history, history_csv(self.algorithm.history))
        return info

    def run(self, on_generation=None, should_stop=None) -> Outcome | None:
        """Step to the end of the budget and write the results; None if ``should_stop()`` said stop."""
        while not self.done:
            if should_stop is not None and should_stop():
                return None
            info = self.step()
            if on_generation is not None:
                on_generation(info)
        return self.finish()

    def front(self) -> tuple:
        """(gains [M, 8], objectives [M, 4]): the archive of a Pareto algorithm, else the
        non-dominated evaluations."""
        result, n = self.algorithm.result(), self.problem.n_var
        if result.is_front:
            return np.asarray(result.x).reshape(-1, n), np.asarray(result.f).reshape(-1, 4)
        if not len(result.F_evaluated):
            return np.empty((0, n)), np.empty((0, 4))
        mask = nondominated(result.F_evaluated)
        return result.X_evaluated[mask], result.F_evaluated[mask]

    def finish(self) -> Outcome:
        """Choose the gain set and write the front, evaluations, best_gains.yaml, summary, report, plots."""
        s, files, result = self.settings, self.files, self.algorithm.result()
        X, F = self.front()
        chosen = select(F, s.selection, self.weights)
        gains, objectives = X[chosen.index], F[chosen.index]
        cost = float(objectives @ self.weights)
        ref = self.problem.reference_point
        steps = np.diff([0] + [h['evaluations'] for h in result.history])
        generations = np.repeat(np.arange(len(steps)), steps)
        names = s.variables
        atomic_write(files.evaluations, points_csv(result.X_evaluated, result.F_evaluated, self.weights, generations,
                                                   names))
        atomic_write(files.front, points_csv(X, F, self.weights, names=names))
        over = '' if s.scenario_set.is_nominal else f' over {len(s.scenario_set)} scenarios ({s.aggregate})'
        head = (f'Gains of run {s.run_id} ({s.algorithm}, seed {s.seed}), chosen by {chosen.describe()}.\n'
                + f'{s.objective.upper() if s.objective in ("iae", "itae", "ise") else s.objective}{over}: '
                + ', '.join(f'F_{n} {v:.6g}' for n, v in zip(OBJECTIVE_NAMES, objectives)) + f', cost {cost:.6g}.\n')
        stack = s.family
        if stack is not None:
            margins = stack.margins.loop_margins(stack.tuning.TUNING.full(gains, names, s.params)[0], s.scenario_set,
                                                 s.margin_conditions)   # where the floors applied, if given
            lines = '\n'.join(stack.margins.describe(margins)) + '\n'
            atomic_write(files.dir / stack.GAINS_FILE, stack.gains_text(dict(zip(names, gains)), (
                head + f'Vehicle {s.params.vehicle}; the other parameters at its {stack.VERSION} defaults.\n'
                + lines + stack.LOAD).splitlines()))
            atomic_write(files.best_gains, parameter_file(   # the same values for the controller node
                {'/**/controller': {n: [qgc.float32(v)] for n, v in zip(names, gains)}},
                head + lines + f'Load with: controller --ros-args --params-file <the run\'s /** block, controller: '
                f'{s.controller}> --params-file best_gains.yaml'))
        else:
            margins = gain_set_margins(gains[:8], gains[8:] if s.tune_integral else None, s.scenario_set)
            atomic_write(files.best_gains, parameter_file(
                {'/**/controller': gains_block(gains, (s.integral_limit, s.integral_gate) if s.tune_integral else None)},
                head + '\n'.join(describe_margins(margins)) + '\n'
                'Load with: controller --ros-args --params-file best_gains.yaml'))
        stats = getattr(self.evaluator, 'stats', None)
        summary = {
            'complete': True, 'run_id': s.run_id, 'algorithm': s.algorithm, 'seed': s.seed, 'controller': s.controller,
            'gains_file': stack.GAINS_FILE if stack is not None else files.best_gains.name,
            'generations': result.n_gen, 'evaluations': result.n_evals,
            'seconds': dict(self.seconds),
            'evaluator': stats() if callable(stats) else {'backend': 'inprocess'},
            'reference_point': {n: float(v) for n, v in zip(OBJECTIVE_NAMES, ref)},
            'reference_cost': float(ref @ self.weights),
            'front_size': len(F), 'hypervolume': hypervolume(F, ref) if len(F) else 0.0,
            'best_cost': None if result.cost is None else float(result.cost),
            'selection': {'method': chosen.method, 'rule': chosen.describe(), 'index': chosen.index,
                          'gains': dict(zip(names, map(float, gains))),
                          'objectives': dict(zip(OBJECTIVE_NAMES, map(float, objectives))), 'cost': cost},
            'objective': s.objective, 'aggregate': s.aggregate, 'scenarios': len(s.scenario_set),
            'margins': margins,
        }
        atomic_write(files.report, _report(s, summary, self.problem.conventional_gains))
        self._plots(X, F, chosen.index, ref)
        files.write_json(files.summary, summary)  # last: "complete" only once every other file is there
        self.lock.release()
        return Outcome(files.dir, X, F, chosen.index, chosen.method, gains, objectives, cost, summary)

    def _plots(self, X, F, index, ref) -> None:
        from matplotlib.figure import Figure
        history = self.algorithm.history
        key = 'best_cost' if 'best_cost' in history[0] else 'hypervolume'
        fig = Figure(figsize=(6, 3.5))
        ax = fig.subplots()
        ax.plot([h['generation'] for h in history], [h[key] for h in history], marker='o', ms=3)
        ax.set(xlabel='generation', ylabel=key.replace('_', ' '), title=f'{self.settings.algorithm}, seed {self.settings.seed}')
        ax.grid(alpha=0.3)
        fig.tight_layout()
        self.files.write_figure(self.files.history_plot, fig)
        pairs = [(i, j) for i in range(4) for j in range(i + 1, 4)]
        fig = Figure(figsize=(10, 6))
        for ax, (i, j) in zip(fig.subplots(2, 3).ravel(), pairs):
            ax.scatter(F[:, i], F[:, j], s=12, label='front')
            ax.scatter(F[index, i], F[index, j], s=60, marker='*', color='C3', label='chosen')
            ax.scatter(ref[i], ref[j], s=40, marker='x', color='k', label=self.settings.reference_name)
            ax.set(xlabel=_objective_label(i), ylabel=_objective_label(j))
        fig.axes[0].legend(fontsize=7)
        fig.tight_layout()
        self.files.write_figure(self.files.front_plot, fig)


def _objective_label(i: int) -> str:
    """Axis label of objective i: a time-averaged |error| in rad (angles) or m (z)."""
    name = OBJECTIVE_NAMES[i]
    return f'F_{name} ({"m" if name == "z" else "rad"})'


def _same_settings(saved: dict, current: dict, path) -> None:
    for key in sorted(set(saved) | set(current), key=lambda k: (k != 'plant', k)):   # another plant first
        if saved.get(key) != current.get(key):
            raise ValueError(f'cannot resume from {path}: it was written with {key} = {saved.get(key)!r}, '
                             f'these settings have {current.get(key)!r} (use the same settings or another run_id)')


def _report(s: TuningSettings, summary: dict, conventional_gains) -> str:
    sel = summary['selection']
    rows = [f'| {n} | {sel["gains"][n]:.6g} | {c:.6g} |' for n, c in zip(s.variables, conventional_gains)]
    rows += [f'| F_{n} | {sel["objectives"][n]:.6g} | {summary["reference_point"][n]:.6g} |' for n in OBJECTIVE_NAMES]
    rows.append(f'| cost | {sel["cost"]:.6g} | {summary["reference_cost"]:.6g} |')
    seconds = summary['seconds']
    lines = [
        f'# Tuning run {s.run_id}', '',
        f'{s.algorithm}, seed {s.seed}: {summary["generations"]} generations, {summary["evaluations"]} evaluations '
        f'in {seconds["run"]:.1f} s ({seconds["evaluation"]:.1f} s evaluating, backend '
        f'{summary["evaluator"].get("backend", "inprocess")}).', '',
        f'Front: {summary["front_size"]} points, hypervolume {summary["hypervolume"]:.6g} below the objectives of '
        f'the {s.reference_name}{" gains" if s.family is None else ""}. Chosen by {sel["rule"]}:', '',
        f'| | chosen | {s.reference_name} |', '|---|---|---|', *rows, '',
        (f'Files: `{s.family.GAINS_FILE}` ({s.family.GAINS_KIND}), `best_gains.yaml` (the {s.controller} controller '
         'node\'s)' if s.family is not None else 'Files: `best_gains.yaml` (controller parameter file)') + ', `front.csv`, `evaluations.csv`, `history.csv`, '
        '`parameters.yaml`, `summary.json`, `checkpoint.npz`, `history.png`, `front.png`.', '']
    return '\n'.join(lines)


def check_resume_overwrite(resume: bool, overwrite: bool) -> None:
    """ValueError if a run is asked both to continue its checkpoint and to replace it."""
    if resume and overwrite:
        raise ValueError('resume and overwrite together: resume continues the run directory\'s checkpoint, '
                         'overwrite replaces the run; ask for one')


def load_finish_modules() -> None:
    """Load now what ``Tuning.finish`` would load at the end of a run (python-control; matplotlib's Agg
    canvas, PNG writer and fonts, by rendering a tiny figure). Loading an extension module holds the
    GIL for tens of ms, up to ~110 ms measured, which a node answering services from a spinner thread
    (the optimiser) must not pay while it runs; at start-up nothing waits for it yet."""
    import io

    import control  # noqa: F401
    from matplotlib.figure import Figure
    fig = Figure(figsize=(1, 1))
    fig.subplots().set_title('x')
    fig.savefig(io.BytesIO(), format='png')


def eta_seconds(elapsed: float, done: int, total: int) -> float:
    """Remaining time at the mean pace so far (NaN before the first generation)."""
    return elapsed / done * (total - done) if done else math.nan


__all__ = ['Tuning', 'Outcome', 'RunDirectoryError', 'eta_seconds', 'load_finish_modules']
