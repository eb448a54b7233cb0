"""Compiled inner loops of the self-organizing map (numba).

Kept apart from :mod:`replica.learning.som` so the public module reads as plain Python. Every kernel
works on contiguous arrays of one floating type (float32 in SOM_PAK mode, float64 otherwise) and
returns nothing but what it writes into its output arguments.
"""

from __future__ import annotations

import numpy as np
from numba import njit

BUBBLE = 0
GAUSSIAN = 1


@njit(cache=True, nogil=True)
def _winner(codebook, x):
    """Index of the unit nearest to ``x`` (Eq. 3.1); ties go to the lowest index."""
    n_units, dim = codebook.shape
    best = 0
    best_d = np.inf
    for i in range(n_units):
        d = x[0] - x[0]  # zero of the codebook's own type
        for k in range(dim):
            diff = x[k] - codebook[i, k]
            d += diff * diff
            if d > best_d:
                break
        if d < best_d:
            best_d = d
            best = i
    return best, best_d


@njit(cache=True, nogil=True)
def train_phase(codebook, data, order, lattice_dist, alpha0, radius0, neighborhood):
    """One sequential training phase, SOM_PAK 3.1 rules (Eqs. 3.2-3.4), in place.

    For step ``t`` of ``T = len(order)``: ``alpha = alpha0 (T - t) / T`` and
    ``radius = 1 + (radius0 - 1) (T - t) / T``. Bubble moves the units with lattice distance
    ``<= radius`` by ``alpha (x - w)``; Gaussian moves every unit by
    ``alpha exp(-d^2 / (2 radius^2)) (x - w)``.
    """
    n_units, dim = codebook.shape
    T = order.shape[0]
    # The schedule is computed as SOM_PAK computes it: alpha in the codebook's type,
    # alpha0 * (T - t) / T; the radius in double precision, then rounded to that type.
    buf = np.empty(5, codebook.dtype)
    buf[0] = alpha0
    buf[1] = T
    for t in range(T):
        x = data[order[t]]
        buf[2] = T - t
        alpha = buf[0] * buf[2] / buf[1]
        buf[3] = 1.0 + (radius0 - 1.0) * (T - t) / T
        radius = buf[3]
        c, _ = _winner(codebook, x)
        if neighborhood == BUBBLE:
            for i in range(n_units):
                if lattice_dist[c, i] <= radius:
                    for k in range(dim):
                        codebook[i, k] += alpha * (x[k] - codebook[i, k])
        else:
            two_r2 = 2.0 * radius * radius
            for i in range(n_units):
                dd = lattice_dist[c, i]
                buf[4] = np.exp(-(dd * dd) / two_r2)
                h = alpha * buf[4]
                for k in range(dim):
                    codebook[i, k] += h * (x[k] - codebook[i, k])


@njit(cache=True, nogil=True)
def best_two(codebook, data, first, first_d, second):
    """First and second best-matching units of every row of ``data``.

    ``first_d`` receives the Euclidean distance to the first; ``second`` is -1 for one-unit maps.
    """
    n_units, dim = codebook.shape
    for j in range(data.shape[0]):
        b1 = -1
        b2 = -1
        d1 = np.inf
        d2 = np.inf
        for i in range(n_units):
            d = 0.0
            for k in range(dim):
                diff = data[j, k] - codebook[i, k]
                d += diff * diff
            if d < d1:
                b2 = b1
                d2 = d1
                b1 = i
                d1 = d
            elif d < d2:
                b2 = i
                d2 = d
        first[j] = b1
        first_d[j] = np.sqrt(d1)
        second[j] = b2
