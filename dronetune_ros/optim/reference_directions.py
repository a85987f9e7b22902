"""Reference directions on the unit simplex for decomposition and niching.

Das & Dennis' lattice (``p`` divisions per objective, ``C(p + k - 1, k - 1)`` points) is the
classical set; ``size`` picks the lattice just above or just below a count. MOEA/D needs exactly
one direction per population member: the lattice when one of its sizes matches (always for two
objectives), else pymoo's Riesz s-energy directions (Blank et al. 2021), which pymoo recommends
for an arbitrary count; they start from a fixed seed, so they are a pure function of
``(n_obj, n)``, and are cached per process (1-3 s to compute).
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


def reference_directions(n_obj: int, n: int, size: str = 'exact') -> np.ndarray:
    """Directions [m, n_obj] (non-negative, rows summing to 1): exactly n, or the lattice just at least/most n."""
    if n < 1 or n_obj < 1 or size not in SIZES:
        raise ValueError(f'reference directions need n >= 1, n_obj >= 1 and size in {SIZES}, '
                         f'got n={n}, n_obj={n_obj}, size={size!r}')
    return _directions(int(n_obj), int(n), size).copy()


def clear_cache() -> None:
    """Forget the computed directions (a benchmark run then pays for its own, like a fresh process)."""
    _directions.cache_clear()
