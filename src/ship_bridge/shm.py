"""Fast DDS shared memory left behind by node processes that were killed: found, and removed at bringup's start."""

from __future__ import annotations

import os
import re
import time
from pathlib import Path

SHM_DIR = Path("/dev/shm")


def stale_shm_segments(names: set[str] | None = None, min_age_s: float = 0.0) -> set[str]:
    """Fast DDS shared-memory segments (``/dev/shm/fastrtps_<id>``) that no living process maps.

    A process killed by SIGKILL leaves its segments behind (measured: 5 of 8 ``kill -9`` runs).
    ``names`` limits the search; ``min_age_s`` spares segments younger than that (one a starting
    process has created but not mapped yet). The ports (``fastrtps_port*``), shared by every
    process, are never stale.
    """
    try:
        present = set(os.listdir(SHM_DIR)) if names is None else set(names)
    except OSError:
        return set()
    segments = {n for n in present if re.fullmatch(r"fastrtps_[0-9a-f]{16}", n)}
    if not segments:
        return set()
    mapped: set[str] = set()
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/maps") as f:
                mapped.update(line.rsplit("/dev/shm/", 1)[1].strip() for line in f if "/dev/shm/" in line)
        except OSError:
            continue
    now = time.time()
    out = set()
    for n in segments - mapped:
        try:
            if now - (SHM_DIR / n).stat().st_mtime >= min_age_s:
                out.add(n)
        except OSError:
            continue
    return out


def clean_stale_shm(names: set[str] | None = None, min_age_s: float = 10.0) -> list[str]:
    """Remove :func:`stale_shm_segments` (and their ``_el`` lock files); returns what was removed."""
    removed = []
    for n in sorted(stale_shm_segments(names, min_age_s)):
        for name in (n, f"{n}_el"):
            try:
                (SHM_DIR / name).unlink()
                removed.append(name)
            except OSError:
                pass
    return removed
