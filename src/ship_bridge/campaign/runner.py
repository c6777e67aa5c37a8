"""Run cases on Dask (``dask.distributed``): a local cluster of processes, or any scheduler's workers.

- :func:`cluster_client` opens a ``Client`` on a ``LocalCluster(n_workers, threads_per_worker=1,
  processes=True)`` by default, or on a running scheduler (``tcp://host:8786``), and registers
  :class:`WorkerSetup` on every worker, present and future.
- :class:`WorkerSetup` pins each worker process to a ROS domain of its own (claimed with a lock
  file per domain on the host, so that two workers on one host never share one) and a scratch
  directory for its cases' files and graph logs.
- :func:`run_campaign` submits the cases not yet in the table (``retries=1``: a case that fails is
  run once more, then recorded as failed with its error, never dropped), writes each row as it
  arrives (:mod:`ship_bridge.campaign.store`) and shows done / failed / left on a tqdm bar.
- :func:`map_tasks` is the same machinery for other work (the reproductions' per-seed runs).

Rows are written by this process (the client), so workers need no shared filesystem: a worker on
another host sends its row back with the result.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import tempfile
import time
import traceback
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Optional, Sequence

from distributed import Client, LocalCluster, WorkerPlugin, as_completed, get_worker
from tqdm import tqdm

from ship_bridge.campaign.engines import ENGINES, metrics
from ship_bridge.campaign.grid import Case, Engine
from ship_bridge.campaign.store import FAILED, OK, done_hashes, write_row

#: Longest error text kept in a failed row [characters].
ERROR_CHARS = 4000


@dataclass(frozen=True)
class WorkerContext:
    """What one worker process runs its cases with: ROS domain, scratch directory, name."""

    domain: int
    scratch: Path
    name: str


#: Worker address -> its context (set by :class:`WorkerSetup` in the worker's process).
_CONTEXTS: dict[str, WorkerContext] = {}
_LOCKS: dict[str, Any] = {}


def _claim_domain(lock_dir: Path) -> tuple[int, Any]:
    """A safe ROS domain no other worker on this host holds, and the open lock file that holds it."""
    from ship_msgs.rosenv import SAFE_DOMAINS, private_domain

    start = private_domain(os.getpid())
    for i in range(SAFE_DOMAINS.stop - 1):
        domain = 1 + (start - 1 + i) % (SAFE_DOMAINS.stop - 1)
        f = open(lock_dir / f"ship-bridge-domain-{domain}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # held by another worker
            f.close()
            continue
        return domain, f
    raise RuntimeError(f"no free ROS domain among 1..{SAFE_DOMAINS.stop - 1} on this host")


class WorkerSetup(WorkerPlugin):
    """Pins a worker to its own ROS domain and scratch directory (module docstring).

    Parameters
    ----------
    scratch_root : str, optional
        Where the workers' scratch directories go (default: the system's temporary directory).
    """

    name = "ship-bridge-campaign"

    def __init__(self, scratch_root: Optional[str] = None):
        self.scratch_root = scratch_root

    def setup(self, worker) -> None:
        from ship_msgs import rosenv

        rosenv.configure()  # AMENT_PREFIX_PATH, ROS_LOG_DIR: what a graph's processes need
        root = Path(self.scratch_root or tempfile.gettempdir())
        root.mkdir(parents=True, exist_ok=True)
        domain, lock = _claim_domain(root)
        os.environ["ROS_DOMAIN_ID"] = str(domain)  # a graph started from this worker inherits it
        scratch = Path(tempfile.mkdtemp(prefix=f"campaign-d{domain}-", dir=root))
        _CONTEXTS[worker.address] = WorkerContext(domain, scratch, str(worker.name))
        _LOCKS[worker.address] = lock

    def teardown(self, worker) -> None:
        ctx = _CONTEXTS.pop(worker.address, None)
        if ctx is not None:
            shutil.rmtree(ctx.scratch, ignore_errors=True)
        lock = _LOCKS.pop(worker.address, None)
        if lock is not None:
            lock.close()


def worker_context() -> WorkerContext:
    """This worker's context (:class:`WorkerSetup`).

    Raises
    ------
    RuntimeError
        Outside a worker that has the plugin.
    """
    try:
        address = get_worker().address
    except ValueError:
        raise RuntimeError("not on a Dask worker: run cases through run_campaign / map_tasks") from None
    if address not in _CONTEXTS:
        raise RuntimeError(f"worker {address} has no {WorkerSetup.name} plugin")
    return _CONTEXTS[address]


def run_case(case: Case) -> dict[str, Any]:
    """Run one case on this worker with its engine; the row (inputs, metrics, wall time, worker)."""
    ctx = worker_context()
    start = time.perf_counter()
    series = ENGINES[Engine(case.engine)](case, ctx.scratch, ctx.domain)
    return {**case.inputs(), "case_hash": case.hash, **metrics(case, series), "status": OK, "error": None,
            "wall_s": time.perf_counter() - start, "worker": ctx.name}


def failure_row(case: Case, exc: BaseException) -> dict[str, Any]:
    """The row of a case that failed on both tries: its inputs, status ``failed`` and the error (its last lines)."""
    text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    return {**case.inputs(), "case_hash": case.hash, "status": FAILED, "error": text[-ERROR_CHARS:]}


@contextlib.contextmanager
def cluster_client(workers: int = 2, scheduler: Optional[str] = None, scratch_root: Optional[str] = None,
                   processes: bool = True) -> Iterator[Client]:
    """A client with :class:`WorkerSetup` on every worker.

    Parameters
    ----------
    workers : int
        Worker processes of the local cluster (ignored with ``scheduler``).
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``); its workers are used as they are.
    scratch_root : str, optional
        Root of the workers' scratch directories (on each worker's host).
    processes : bool
        Local cluster of processes (default) or threads of this process (tests of the runner itself).
    """
    if scheduler is not None:
        client = Client(scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes, dashboard_address=None)
        client = Client(cluster)
    try:
        client.register_plugin(WorkerSetup(scratch_root))
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


@dataclass(frozen=True)
class Progress:
    """Cases of a campaign: total, already in the table before this run, finished and failed in this run."""

    total: int
    skipped: int
    done: int
    failed: int

    @property
    def left(self) -> int:
        return self.total - self.skipped - self.done - self.failed


def run_campaign(cases: Sequence[Case], out: Path, client: Client, task: Callable[[Case], dict] = run_case, progress: bool = True,
                 on_row: Optional[Callable[[dict], None]] = None) -> Progress:
    """Run the cases of ``cases`` that have no row in ``out`` yet, writing each row as it finishes.

    Parameters
    ----------
    cases : sequence of Case
    out : Path
        The campaign's table directory (:mod:`ship_bridge.campaign.store`).
    client : Client
        From :func:`cluster_client`.
    task : callable
        ``Case -> row``, run on a worker (default :func:`run_case`).
    progress : bool
        Show the tqdm bar (done / failed / left).
    on_row : callable, optional
        Called with each row after it is written (in this process).
    """
    unique = list({c.hash: c for c in cases}.values())
    have = done_hashes(out)
    todo = [c for c in unique if c.hash not in have]
    skipped = len(unique) - len(todo)
    done = failed = 0
    bar = tqdm(total=len(unique), initial=skipped, unit="case", disable=not progress, dynamic_ncols=True)
    run = uuid.uuid4().hex[:8]  # keys of this run: a key cancelled by an interrupted run would stay cancelled for a while
    futures = {client.submit(task, c, key=f"case-{c.hash}-{run}", retries=1, pure=False): c for c in todo}
    try:
        for fut in as_completed(futures):
            case = futures.pop(fut)
            if fut.status == "error":
                row = failure_row(case, fut.exception())
                failed += 1
            else:
                row = fut.result()
                done += 1
            write_row(out, row)
            bar.update(1)
            bar.set_postfix(done=skipped + done, failed=failed, left=len(todo) - done - failed)
            if on_row is not None:
                on_row(row)
    finally:
        client.cancel(list(futures))  # interrupted: nothing left running for a row that will not be written
        bar.close()
    return Progress(total=len(unique), skipped=skipped, done=done, failed=failed)


def map_tasks(client: Client, fn: Callable, items: Sequence[Any], label: str = "task", progress: bool = True) -> list[Any]:
    """``[fn(item) for item in items]`` on the cluster's workers (retried once), in the order of ``items``.

    Raises the first error that persists after the retry (a reproduction needs every result).
    """
    futures = [client.submit(fn, item, retries=1, pure=False) for item in items]
    with tqdm(total=len(futures), unit=label, disable=not progress, dynamic_ncols=True) as bar:
        for _ in as_completed(futures):
            bar.update(1)
    return client.gather(futures)
