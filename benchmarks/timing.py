"""Timing helpers shared by the benchmarks: per-call samples, percentiles, ratios."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Timing:
    """Per-call wall times of one benchmarked function, in microseconds."""

    name: str
    samples_us: np.ndarray

    def percentile(self, p: float) -> float:
        return float(np.percentile(self.samples_us, p))

    def row(self, baseline: Timing | None = None) -> str:
        med, p95, p99 = (self.percentile(p) for p in (50, 95, 99))
        ratio = "" if baseline is None else f"{med / baseline.percentile(50):8.2f}x"
        return f"{self.name:<36} {med:10.1f} {p95:10.1f} {p99:10.1f} {ratio}"


def measure(name: str, call: Callable[[int], object], count: int, warmup: int = 50) -> Timing:
    """Time ``call(i)`` for ``i`` in ``range(count)`` after ``warmup`` untimed calls."""
    for i in range(warmup):
        call(i)
    samples = np.empty(count)
    for i in range(count):
        start = time.perf_counter_ns()
        call(i)
        samples[i] = (time.perf_counter_ns() - start) / 1e3
    return Timing(name, samples)


def measure_interleaved(
    calls: dict[str, Callable[[int], object]], count: int, warmup: int = 20
) -> list[Timing]:
    """Time every call at every ``i`` in turn, so that a machine that slows down or speeds
    up during the run affects all of them alike (ratios stay fair)."""
    for i in range(warmup):
        for call in calls.values():
            call(i)
    samples = {name: np.empty(count) for name in calls}
    for i in range(count):
        for name, call in calls.items():
            start = time.perf_counter_ns()
            call(i)
            samples[name][i] = (time.perf_counter_ns() - start) / 1e3
    return [Timing(name, values) for name, values in samples.items()]


def report(title: str, timings: list[Timing], baseline: Timing) -> str:
    """A table of median, p95 and p99 (us), with the median ratio against ``baseline``."""
    header = f"{'':<36} {'median':>10} {'p95':>10} {'p99':>10} {'vs ' + baseline.name:>10}"
    lines = [title, header] + [t.row(baseline) for t in timings]
    return "\n".join(lines)
