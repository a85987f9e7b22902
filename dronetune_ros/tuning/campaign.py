"""Independent tunings advanced together: one evaluation per generation for all their candidates.

A campaign (seeds x algorithms x settings on one model and scenario) asks every unfinished run for
its next generation, evaluates all the candidates in one call of the shared evaluator (over ROS:
one lockstep episode per batch of them, instead of one per run), and tells each run its share. Each
candidate's objectives do not depend on what else is in the batch, so every run ends exactly as it
would alone; each run keeps its own files, checkpoint and resume.
"""
from __future__ import annotations

from ..optim.minimize import evaluate_together
from .tuning import Outcome, Tuning


def _evaluation(s) -> tuple:
    """What the evaluation of a run's candidates depends on (the same for every run of a campaign)."""
    return (s.params, s.scenario, s.scenario_set.describe(), s.objective, s.aggregate, s.cvar_alpha, s.tune_integral,
            s.integral_limit, s.integral_gate, s.plant, s.plant_options)


class Campaign:
    """The runs ``tunings`` (sharing one model and scenario, and the same evaluator) side by side."""

    def __init__(self, tunings: list[Tuning]):
        if not tunings:
            raise ValueError('a campaign needs at least one run')
        first = _evaluation(tunings[0].settings)
        for tuning in tunings[1:]:
            if _evaluation(tuning.settings) != first:
                raise ValueError(f'run {tuning.settings.run_id} is evaluated otherwise than {tunings[0].settings.run_id} '
                                 '(model, scenarios, objective, aggregation, anti-windup or plant): a campaign evaluates all '
                                 'its runs in one batch')
        ids = [t.settings.run_id for t in tunings]
        if len(set(ids)) != len(ids):
            raise ValueError(f'two runs of the campaign share a run directory: {sorted(ids)}')
        self.tunings = tunings
        self.problem = tunings[0].problem

    @property
    def done(self) -> bool:
        return all(t.done for t in self.tunings)

    def step(self) -> list:
        """One generation of every unfinished run, evaluated together: (run, history entry) pairs."""
        active = [t for t in self.tunings if not t.done]
        parts, seconds = evaluate_together(self.problem, [t.ask() for t in active])
        total = sum(map(len, parts))
        # each run is charged its share of the evaluation time, by candidates
        return [(t, t.tell(F, seconds * len(F) / total)) for t, F in zip(active, parts)]

    def run(self, on_generation=None, should_stop=None) -> list[Outcome] | None:
        """Step every run to the end of its budget and write its results; None if ``should_stop()``."""
        while not self.done:
            if should_stop is not None and should_stop():
                return None
            entries = self.step()
            if on_generation is not None:
                on_generation(entries)
        return [t.finish() for t in self.tunings]


__all__ = ['Campaign']
