"""Timing shared by the benchmarks: the best of a few runs, in seconds."""

import time


def best_of(fn, repeat=3):
    """Least wall time of ``repeat`` calls of ``fn()`` (the least disturbed run)."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)
