"""Non-dominated survival: Pareto ordering and the truncations that thin one front to n points.

``crowding`` (NSGA-II's distance, the paper's family default) keeps extremes and an even spread but
loses its meaning beyond three objectives, where nearly every point is a boundary point in some
objective. ``hypervolume`` removes the least exclusive contributor one at a time (SMS-EMOA's rule,
exact via moocore) in the set's own normalised space, reference 1.1: the survivors maximise
greedily the indicator we are judged by, at a cost that grows steeply with the objectives.
``reference_directions`` is NSGA-III's niching: each point joins its nearest direction (exactly
n of them, :func:`.reference_directions.spread_directions`) in the normalised space and the niches
are filled evenly, closest first; cheap at any number of objectives. ``auto`` is hypervolume up to
three objectives, reference directions above.
"""
from __future__ import annotations

import moocore
import numpy as np

from ..metrics import nondominated_sort
from .reference_directions import spread_directions

TRUNCATIONS = ('crowding', 'hypervolume', 'reference_directions', 'auto')


def crowding_distance(F: np.ndarray) -> np.ndarray:
    """Deb's crowding distance of each point of one front (boundary points get inf)."""
    m, k = F.shape
    if m <= 2:
        return np.full(m, np.inf)
    order = np.argsort(F, axis=0, kind='stable')
    Fs = np.take_along_axis(F, order, axis=0)
    span = Fs[-1] - Fs[0]
    gaps = (Fs[2:] - Fs[:-2]) / np.where(span > 0, span, 1.0)
    dist = np.zeros(m)
    np.add.at(dist, order[1:-1], gaps)
    dist[order[0]] = dist[order[-1]] = np.inf
    return dist


def _normalised(F: np.ndarray) -> np.ndarray:
    ideal, nadir = F.min(axis=0), F.max(axis=0)
    return (F - ideal) / np.where(nadir > ideal, nadir - ideal, 1.0)


def crowding_truncate(F: np.ndarray, n: int) -> np.ndarray:
    """Indices of n points kept from one front by removing the most crowded point one at a time.

    Recomputing the distances after every removal spreads the survivors better than one cut.
    """
    keep = np.arange(len(F))
    while len(keep) > n:
        keep = np.delete(keep, int(np.argmin(crowding_distance(F[keep]))))
    return keep


def hypervolume_truncate(F: np.ndarray, n: int) -> np.ndarray:
    """Indices of n points kept from one front by removing the least hypervolume contributor in turn."""
    G, keep = _normalised(F), np.arange(len(F))
    ref = np.full(F.shape[1], 1.1)
    while len(keep) > n:
        keep = np.delete(keep, int(np.argmin(moocore.hv_contributions(G[keep], ref=ref))))
    return keep


def niche_truncate(F: np.ndarray, n: int, n_directions: int | None = None) -> np.ndarray:
    """Indices of n points kept from one front by NSGA-III niching.

    The directions are ``n_directions`` (default n) spread directions: one niche per survivor,
    where a lattice of more directions than survivors leaves arbitrary niches empty. Every point
    joins the direction nearest to it (perpendicular distance in the normalised space); a point's
    rank is its place in its niche by that distance, and the n points of lowest (rank, distance)
    survive: empty niches are filled first, closest points first.
    """
    if len(F) <= n:
        return np.arange(len(F))
    G = _normalised(F)
    U = spread_directions(F.shape[1], n_directions or n)
    U = U / np.linalg.norm(U, axis=1, keepdims=True)
    along = G @ U.T
    dist = np.sqrt(np.maximum((G * G).sum(axis=1)[:, None] - along * along, 0.0))
    niche = np.argmin(dist, axis=1)
    d = dist[np.arange(len(F)), niche]
    order = np.lexsort((d, niche))
    rank = np.empty(len(F), dtype=int)
    start = np.searchsorted(niche[order], niche[order], side='left')
    rank[order] = np.arange(len(F)) - start
    return np.sort(np.lexsort((d, rank))[:n])


def truncate(F: np.ndarray, n: int, method: str = 'crowding', n_directions: int | None = None) -> np.ndarray:
    """Indices of n points of one front [m, k] kept by ``method`` (one of :data:`TRUNCATIONS`).

    ``n_directions`` fixes the number of reference directions (default n), so that a caller
    whose n varies reuses one set.
    """
    if method == 'auto':
        method = 'hypervolume' if F.shape[1] <= 3 else 'reference_directions'
    if method == 'hypervolume' and F.shape[1] > 1:
        return hypervolume_truncate(F, n)
    if method == 'reference_directions' and F.shape[1] > 1:
        return niche_truncate(F, n, n_directions)
    return crowding_truncate(F, n)


def select(F: np.ndarray, n: int, method: str = 'crowding') -> np.ndarray:
    """Indices of the n best points by front rank, the last front thinned by :func:`truncate`."""
    ranks = nondominated_sort(F)
    chosen = []
    for r in range(ranks.max() + 1):
        front = np.flatnonzero(ranks == r)
        room = n - sum(map(len, chosen))
        if len(front) >= room:
            chosen.append(front[truncate(F[front], room, method, n)])
            break
        chosen.append(front)
    return np.concatenate(chosen)


def pareto_order(F: np.ndarray) -> np.ndarray:
    """Permutation of the points from best to worst: front rank, then crowding distance (larger first)."""
    ranks = nondominated_sort(F)
    crowd = np.empty(len(F))
    for r in np.unique(ranks):
        front = ranks == r
        crowd[front] = crowding_distance(F[front])
    return np.lexsort((-crowd, ranks))
