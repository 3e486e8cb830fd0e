"""Shared helpers of the benchmarks: timing, rows of the comparison table, the machine.

A benchmark measures; it asserts nothing. Each comparison is reported as a ratio of two
times measured side by side in one run (these machines are noisy: absolute times are
context only)."""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass
class Row:
    """One line of the table: ``comparison | ratio | detail`` (a NaN ratio: the
    comparison could not be made, the detail says why)."""

    comparison: str
    ratio: float
    detail: str = ""
    goal: str = ""

    def markdown(self) -> str:
        # two decimals below 10: a goal of >= 1.0x is then not decided by the rounding
        digits = 2 if abs(self.ratio) < 10 else 1
        ratio = "n/a" if self.ratio != self.ratio else f"{self.ratio:.{digits}f}x"
        return f"| {self.comparison} | {ratio} | {self.goal} | {self.detail} |"


def best_time(fn: Callable[[], object], repeat: int = 3, number: int = 1) -> float:
    """Smallest wall time of ``repeat`` runs of ``number`` calls, per call [s]."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return min(times)


def alternated_best(calls: list[Callable[[], object]], repeat: int = 5, budget: float = 0.5,
                    most: int = 100) -> list[float]:
    """Least time of each call, the calls timed in turn (``a, b, c, a, b, c, …``),
    ``repeat`` rounds or as many as fit in ``budget`` seconds (at most ``most``): ratios of
    the times are then not shifted by the machine's speed drifting between them (on a
    shared two-core machine the same run's best of 3 varied by up to 1.8x between
    minutes)."""
    times: list[list[float]] = [[] for _ in calls]
    while len(times[0]) < repeat or (sum(map(sum, times)) < budget and len(times[0]) < most):
        for fn, kept in zip(calls, times):
            t0 = time.perf_counter()
            fn()
            kept.append(time.perf_counter() - t0)
    return [min(kept) for kept in times]


def median_and_p99(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
    return statistics.median(ordered), p99


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}")


def table(rows: list[Row]) -> str:
    lines = ["| comparison | ratio | goal | detail |", "|---|---|---|---|"]
    lines += [r.markdown() for r in rows]
    return "\n".join(lines)
