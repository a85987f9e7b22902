"""Run an algorithm on a problem to the end of its budget, or several side by side."""
from __future__ import annotations

import time

import numpy as np

from .algorithm import Algorithm
from .problem import Problem
from .registry import make_algorithm
from .result import OptimizeResult


def minimize(problem: Problem, algorithm, seed=None, initial=None, callback=None) -> OptimizeResult:
    """Optimise ``problem`` with ``algorithm`` (a name or an Algorithm instance).

    ``initial`` seeds the first population; ``callback(info)`` receives each generation's history
    entry (generation, evaluations, best/mean cost or front size/hypervolume, elapsed).
    """
    algo = make_algorithm(algorithm) if isinstance(algorithm, str) else algorithm
    if not isinstance(algo, Algorithm):
        raise ValueError(f'algorithm must be a name or an Algorithm, got {algorithm!r}')
    algo.setup(problem, seed=seed, initial=initial)
    while algo.has_next():
        info = algo.tell(problem.evaluate(algo.ask()))
        if callback is not None:
            callback(info)
    return algo.result()


def evaluate_together(problem: Problem, asks: list) -> tuple[list, float]:
    """The objectives of several generations' candidates (``asks``, one array each) in one evaluation:
    (their objectives, split as asked; the seconds it took). Each candidate's objectives do not
    depend on the others in the batch, so every generation gets what it would get alone."""
    start = time.perf_counter()
    F = problem.evaluate(np.vstack(asks))
    seconds = time.perf_counter() - start
    bounds = np.cumsum([0, *map(len, asks)])
    return [F[a:b] for a, b in zip(bounds[:-1], bounds[1:])], seconds


def minimize_together(problem: Problem, algorithms: list, on_done=None) -> list[OptimizeResult]:
    """Set-up algorithms run side by side to the end of their budgets, each generation of all of them
    in one evaluation (one lockstep episode per batch over ROS); ``on_done(i)`` when algorithm i ends.
    Every algorithm ends exactly as it would alone."""
    while active := [i for i, a in enumerate(algorithms) if a.has_next()]:
        parts, _ = evaluate_together(problem, [algorithms[i].ask() for i in active])
        for i, F in zip(active, parts):
            algorithms[i].tell(F)
            if on_done is not None and not algorithms[i].has_next():
                on_done(i)
    return [a.result() for a in algorithms]
