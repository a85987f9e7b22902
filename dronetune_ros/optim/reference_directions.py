"""Reference directions on the unit simplex for decomposition and niching.

Das & Dennis' lattice (``p`` divisions per objective, ``C(p + k - 1, k - 1)`` points) is the
classical set; ``size`` picks the lattice just above or just below a count. MOEA/D needs exactly
one direction per population member: the lattice when one of its sizes matches (always for two
objectives), else pymoo's Riesz s-energy directions (Blank et al. 2021), which pymoo recommends
for an arbitrary count; they start from a fixed seed, so they are a pure function of
``(n_obj, n)``, and are cached per process (1-3 s to compute).

Our niching uses :func:`spread_directions`, exactly n as well but cheaper and better spread:
the lattice just above n with its most crowded directions removed one at a time (largest Riesz
energy), then relaxed by pymoo's Riesz-energy descent from there (~0.2 s for 100 in 5
objectives, where pymoo's own start costs seconds). Projected onto DTLZ2's sphere, 100 such
directions in 5 objectives have hypervolume 1.268 against 1.264 for pymoo's energy set and
1.238 for the 70-direction lattice.
"""
from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np

SIZES = ('exact', 'at_least', 'at_most')


def lattice_size(n_obj: int, partitions: int) -> int:
    """Number of Das-Dennis directions with ``partitions`` divisions per objective."""
    return comb(partitions + n_obj - 1, n_obj - 1)


@lru_cache(maxsize=32)
def _directions(n_obj: int, n: int, size: str) -> np.ndarray:
    from pymoo.util.ref_dirs import get_reference_directions
    if n_obj == 1:
        return np.ones((1 if size != 'exact' else n, 1))
    p = 1
    while lattice_size(n_obj, p) < n:
        p += 1
    if size == 'at_most' and lattice_size(n_obj, p) > n and p > 1:
        p -= 1
    if size != 'exact' or lattice_size(n_obj, p) == n:
        return get_reference_directions('das-dennis', n_obj, n_partitions=p)
    return get_reference_directions('energy', n_obj, n, seed=1)


@lru_cache(maxsize=32)
def _spread(n_obj: int, n: int) -> np.ndarray:
    from pymoo.util.ref_dirs import get_reference_directions
    p = 1
    while lattice_size(n_obj, p) < n:
        p += 1
    X = get_reference_directions('das-dennis', n_obj, n_partitions=p)
    if len(X) == n:
        return X
    dist = np.linalg.norm(X[:, None] - X[None], axis=2)
    np.fill_diagonal(dist, np.inf)
    pair = dist ** (-2.0 * n_obj)                    # pymoo's Riesz exponent: twice the dimension
    energy, alive = pair.sum(axis=1), np.ones(len(X), dtype=bool)
    for _ in range(len(X) - n):
        worst = int(np.argmax(np.where(alive, energy, -np.inf)))
        alive[worst] = False
        energy -= pair[:, worst]
    return get_reference_directions('energy', n_obj, n, X=X[alive], seed=1)


def spread_directions(n_obj: int, n: int) -> np.ndarray:
    """Exactly n directions [n, n_obj]: the lattice if one has n, else the thinned lattice relaxed by Riesz energy."""
    if n < 1 or n_obj < 2:
        raise ValueError(f'spread directions need n >= 1 and n_obj >= 2, got n={n}, n_obj={n_obj}')
    return _spread(int(n_obj), int(n)).copy()


def reference_directions(n_obj: int, n: int, size: str = 'exact') -> np.ndarray:
    """Directions [m, n_obj] (non-negative, rows summing to 1): exactly n, or the lattice just at least/most n."""
    if n < 1 or n_obj < 1 or size not in SIZES:
        raise ValueError(f'reference directions need n >= 1, n_obj >= 1 and size in {SIZES}, '
                         f'got n={n}, n_obj={n_obj}, size={size!r}')
    return _directions(int(n_obj), int(n), size).copy()


def clear_cache() -> None:
    """Forget the computed directions (a benchmark run then pays for its own, like a fresh process)."""
    _directions.cache_clear()
    _spread.cache_clear()
