"""Pickling by replay, for the wrappers whose library objects do not pickle (or not exactly).

The pickled state is our own data (parameters, generator, every told generation); on loading, the
library's object is rebuilt by a fresh ``setup`` from the generator's setup-time state and a
replay of the told generations, each ask checked against the recorded X, so a loaded copy
continues bit for bit (the checkpoint contract's replay, applied to ``pickle``).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np


class ReplayPickling:
    """Mixin of an Algorithm: ``_foreign`` attributes are dropped from the pickle and rebuilt by replay."""

    _foreign: tuple = ()

    def _remember_origin(self) -> None:
        """Call first in the setup hook, before any random draw."""
        self._origin = self.rng.bit_generator.state

    def __getstate__(self):
        state = super().__getstate__()
        for key in self._foreign:
            state.pop(key, None)
        return state

    def __setstate__(self, state):
        super().__setstate__(state)
        if getattr(self, '_origin', None) is None:                  # pickled before setup: nothing to rebuild
            return
        rng = np.random.Generator(type(self.rng.bit_generator)())
        rng.bit_generator.state = self._origin
        bounds = SimpleNamespace(n_var=self.n_var, n_obj=self.n_obj, xl=self.xl, xu=self.xu,
                                 reference_point=self.reference_point, name=self.problem_name)
        fresh = type(self)(**self.params).setup(bounds, seed=rng, initial=self.initial)
        for X, F in self._evaluated:
            if not np.array_equal(fresh.ask(), X):
                raise RuntimeError(f'{self.name}: replaying the told generations did not reproduce them')
            fresh.tell(F)
        if self._pending is not None:
            fresh.ask()
        for key in self._foreign:
            setattr(self, key, getattr(fresh, key))
        self.rng = fresh.rng
