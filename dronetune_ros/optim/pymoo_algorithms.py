"""pymoo's NSGA-II, NSGA-III, MOEA/D and SMS-EMOA behind this package's ask/tell interface.

Thin wrappers with pymoo's own operator defaults and our budget convention: generation 0 is our
initial population (seed vectors first, the rest uniform from our generator, handed to pymoo as
its sampling, repeated seed vectors kept), every later generation is pymoo's ``ask()`` of
``population_size`` offspring, and ``tell(F)`` gives pymoo the objectives of exactly the points asked. pymoo (0.6.2 and later) draws
every random number from the ``numpy.random.Generator`` seeded in ``setup``, whose seed we draw
from our generator, so a run is a pure function of our seed, the seed vectors and the told
objectives: its checkpoint replays bit for bit (pymoo's objects themselves need not pickle). The
front is pymoo's: the non-dominated members of its population (``algorithm.opt``, repeated points once).

NSGA-III gets the largest Das-Dennis lattice of at most ``population_size`` directions (Deb &
Jain's set-up, pymoo's default for 3 objectives: 91 directions for 100 points), MOEA/D exactly
``population_size`` directions (:mod:`.reference_directions`); MOEA/D is pymoo's ``ParallelMOEAD``,
which mates one offspring per subproblem and evaluates them as one batch (pymoo's loop-wise ``MOEAD`` evaluates one point at a
time, which a batch evaluator cannot serve), with pymoo's default decomposition (Tchebycheff for
two objectives, PBI above).
"""
from __future__ import annotations

import numpy as np

from ..metrics import nondominated
from .algorithm import Algorithm, ParetoAlgorithm
from .reference_directions import reference_directions


class Front:
    """The current front of a wrapped algorithm: points X [M, d] and objectives F [M, k]."""

    def __init__(self, X: np.ndarray, F: np.ndarray):
        self.X, self.F = X, F


class PymooAlgorithm(ParetoAlgorithm):
    """A pymoo multi-objective algorithm driven by ask/tell; subclasses build it in ``_build``."""

    family = 'pymoo'

    def _build(self, sampling: np.ndarray):
        """The pymoo algorithm, starting from the population ``sampling`` [n, d]."""
        raise NotImplementedError

    def _setup(self) -> None:
        from pymoo.core.problem import Problem as PymooProblem
        seed = int(self.rng.integers(2 ** 63))
        self._problem = PymooProblem(n_var=self.n_var, n_obj=self.n_obj, xl=self.xl, xu=self.xu)
        from pymoo.core.duplicate import NoDuplicateElimination
        self._pymoo = self._build(Algorithm._initial_population(self))
        if hasattr(self._pymoo, 'initialization'):           # generation 0 whole, repeated seed vectors too
            self._pymoo.initialization.eliminate_duplicates = NoDuplicateElimination()
        self._pymoo.setup(self._problem, termination=('n_gen', self.params['iterations']), seed=seed)
        self._infills = None
        self.archive = Front(np.empty((0, self.n_var)), np.empty((0, self.n_obj)))

    def _initial_population(self) -> np.ndarray:
        return self._ask()

    def _ask(self) -> np.ndarray:
        self._infills = self._pymoo.ask()
        return self._infills.get('X')

    def _tell(self, X, F) -> None:
        from pymoo.core.evaluator import Evaluator
        from pymoo.problems.static import StaticProblem
        self._infills.set('X', X)
        Evaluator().eval(StaticProblem(self._problem, F=F), self._infills)
        self._pymoo.tell(infills=self._infills)
        X, F = self._pymoo.opt.get('X'), self._pymoo.opt.get('F')
        keep = nondominated(F)                               # MOEA/D's population repeats points
        self.archive = Front(X[keep], F[keep])


class NSGA2(PymooAlgorithm):
    """Deb et al. 2002: SBX (eta 15, p 0.9), polynomial mutation (eta 20), rank and crowding survival."""

    name = 'nsga2'

    def _build(self, sampling):
        from pymoo.algorithms.moo.nsga2 import NSGA2 as Impl
        return Impl(pop_size=self.params['population_size'], sampling=sampling)


class NSGA3(PymooAlgorithm):
    """Deb & Jain 2014: NSGA-II's loop with reference-direction niching in the last front."""

    name = 'nsga3'

    def _build(self, sampling):
        from pymoo.algorithms.moo.nsga3 import NSGA3 as Impl
        n = self.params['population_size']
        return Impl(reference_directions(self.n_obj, n, 'at_most'), pop_size=n, sampling=sampling)


class MOEAD(PymooAlgorithm):
    """Zhang & Li 2007: one subproblem per reference direction, neighbourhood mating and replacement."""

    name = 'moead'

    def _build(self, sampling):
        from pymoo.algorithms.moo.moead import ParallelMOEAD
        return ParallelMOEAD(reference_directions(self.n_obj, self.params['population_size']), sampling=sampling)


class SMSEMOA(PymooAlgorithm):
    """Beume et al. 2007: the least hypervolume contributor of the last front goes, one at a time.

    pymoo's variant is generational (``population_size`` offspring per generation). The exact
    contributions cost grows steeply with the objectives (a 200-point 5-objective set: ~0.2 s each).
    """

    name = 'smsemoa'

    def _build(self, sampling):
        from pymoo.algorithms.moo.sms import SMSEMOA as Impl
        return Impl(pop_size=self.params['population_size'], sampling=sampling)
