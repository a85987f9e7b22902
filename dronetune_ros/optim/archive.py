"""Bounded non-dominated archive (the BBO family's front, and the PSOs' with ``repository: archive``)."""
from __future__ import annotations

import numpy as np

from ..metrics import nondominated
from ..schema import Range
from .algorithm import Param
from .survival import TRUNCATIONS, crowding_distance, truncate

ARCHIVE_SIZE = Param(50, 'capacity of the non-dominated archive, the front (the paper: ps = 50)', range=Range(1))
TRUNCATION = Param('crowding', 'how a full front is thinned: crowding distance (the paper\'s family), least '
                               'hypervolume contributor, reference-direction niching, or auto (hypervolume up to '
                               '3 objectives, reference directions above)', choices=TRUNCATIONS)


class ArchiveOwner:
    """Mixin of our multi-objective algorithms, whose front is an archive they thin themselves."""

    PARAMS = {'keep_improvements': Param(False, 'archive deletion spares, while it can, the members better than '
                                                "the problem's reference point in every objective (for the drone: "
                                                'better than the conventional gains in all four errors)')}

    def _protected(self):
        """The reference point the archive protects, or None."""
        return self.reference_point if self.params['keep_improvements'] else None


def improvements(F: np.ndarray, reference) -> np.ndarray:
    """Mask of the points strictly better than ``reference`` in every objective (none if it is None)."""
    return np.zeros(len(F), bool) if reference is None else np.all(F < reference, axis=1)


class Archive:
    """The non-dominated points seen so far (duplicates dropped), at most ``capacity`` of them.

    Over capacity, the front is thinned by ``truncation`` (:func:`.survival.truncate`; crowding:
    the most crowded member goes, one at a time, which keeps the extremes and an even spread, or
    the least hypervolume contributor, or reference-direction niching). With a ``protect`` reference
    point, members strictly better than it in every objective are removed only when nothing else
    is left to remove.
    """

    def __init__(self, capacity: int, n_var: int, n_obj: int, protect=None, truncation: str = 'crowding'):
        self.capacity, self.protect, self.truncation = int(capacity), protect, truncation
        self.X = np.empty((0, n_var))
        self.F = np.empty((0, n_obj))

    def update(self, X: np.ndarray, F: np.ndarray, rng: np.random.Generator | None = None) -> None:
        """Merge evaluated points [n, d] / [n, k] into the archive (deterministic: ``rng`` is unused)."""
        X_all, F_all = np.vstack([self.X, X]), np.vstack([self.F, F])
        keep = nondominated(F_all)
        X_all, F_all = X_all[keep], F_all[keep]
        excess = len(F_all) - self.capacity
        if excess > 0:
            safe = improvements(F_all, self.protect)
            free, kept = np.flatnonzero(~safe), np.flatnonzero(safe)
            if len(free) >= excess:
                kept = np.concatenate([kept, free[self._thin(F_all[free], len(free) - excess)]])
            else:
                kept = kept[self._thin(F_all[kept], self.capacity)]
            kept = np.sort(kept)
            X_all, F_all = X_all[kept], F_all[kept]
        self.X, self.F = X_all, F_all

    def _thin(self, F: np.ndarray, n: int) -> np.ndarray:
        return truncate(F, n, self.truncation, self.capacity)

    def leaders(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n leader positions [n, d], each the less crowded of two members drawn at random (SMPSO)."""
        crowd = crowding_distance(self.F)
        a, b = rng.integers(len(self.F), size=(2, n))
        return self.X[np.where(crowd[a] >= crowd[b], a, b)]
