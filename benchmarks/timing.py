"""Timing shared by the benchmarks: the best of a few runs, in seconds."""

import time


def best_times(fn, repeat=3):
    """(least wall time, least process CPU time) of ``repeat`` calls of ``fn()``: the least
    disturbed run, and what it cost this process whatever the machine's load."""
    wall, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return min(wall), min(cpu)


def best_of(fn, repeat=3):
    """Least wall time of ``repeat`` calls of ``fn()`` (the least disturbed run)."""
    return best_times(fn, repeat)[0]
