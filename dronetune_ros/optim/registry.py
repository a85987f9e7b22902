"""Algorithms by name, their parameter defaults, and construction with validation."""
from __future__ import annotations

from .algorithm import Algorithm, ParetoAlgorithm
from .bbo import AggregateBBO
from .cma_es import CMAES
from .nsbbo import NSBBO
from .nspso import NSPSO
from .pso import AggregatePSO
from .pymoo_algorithms import MOEAD, NSGA2, NSGA3, SMSEMOA
from .random_search import RandomSearch
from .vebbo import VEBBO
from .vepso import VEPSO

#: name -> Algorithm class.
ALGORITHMS = {cls.name: cls for cls in (AggregateBBO, AggregatePSO, VEBBO, NSBBO, VEPSO, NSPSO, NSGA2, NSGA3, MOEAD,
                                        SMSEMOA, CMAES, RandomSearch)}
#: The multi-objective ones (their result is a front).
PARETO_ALGORITHMS = tuple(name for name, cls in ALGORITHMS.items() if issubclass(cls, ParetoAlgorithm))


def _class(name: str) -> type:
    try:
        return ALGORITHMS[name]
    except (KeyError, TypeError):
        raise ValueError(f'unknown algorithm {name!r}; known: {", ".join(ALGORITHMS)}') from None


def make_algorithm(name: str, **params) -> Algorithm:
    """A new, validated instance of the named algorithm."""
    return _class(name)(**params)


def algorithm_parameters(name: str) -> dict:
    """The named algorithm's parameters and their defaults (the paper's settings)."""
    return _class(name).defaults()
