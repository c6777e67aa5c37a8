"""The CPU time a node process spends on its messages (``scripts/bench_graph.py`` prints it per process)."""

from __future__ import annotations

import resource
import time
from typing import Any


class CpuMeter:
    """CPU time a node spends between its first and its last handled messages (the run, not the imports).

    ``tick()`` on every handled message; :meth:`summary` gives the count and the CPU microseconds
    per message, which ``scripts/bench_graph.py`` prints per process. The process clock is read on
    the first tick and every ``every`` ticks after it: reading it is a system call that costs more
    than the work being measured.
    """

    def __init__(self, every: int = 256) -> None:
        self._clock = time.process_time
        self.every = every
        self.count = 0
        self.first: float | None = None
        self.last = 0.0
        self.counted = 0  # messages between the first and the last clock reading

    def tick(self) -> None:
        self.count += 1
        if self.count % self.every == 1 or self.every == 1:
            now = self._clock()
            if self.first is None:
                self.first = now
            self.last = now
            self.counted = self.count - 1

    def summary(self) -> dict[str, Any]:
        cpu = (self.last - self.first) if self.first is not None else 0.0
        usage = resource.getrusage(resource.RUSAGE_SELF)
        return {"messages": self.count, "cpu_run_s": cpu, "cpu_us_per_message": cpu / self.counted * 1e6 if self.counted else None,
                "cpu_total_s": usage.ru_utime + usage.ru_stime, "max_rss_kib": usage.ru_maxrss}
