"""Shared timing helper of the benchmarks."""

import time

import numpy as np


def best_time(fn, repeat):
    """Best wall time of `repeat` calls of fn (s) and the last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out
