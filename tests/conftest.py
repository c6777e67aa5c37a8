"""Test set-up: the ROS environment, a private DDS domain per test session, shared fixtures."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from ship_msgs import rosenv  # noqa: E402

# A domain of our own, so tests never hear a user's graph (or a parallel test run) on this host; 1-101, the
# domains whose ports stay out of Linux's ephemeral range.
_WORKER = os.environ.get("PYTEST_XDIST_WORKER")  # "gw0", "gw1", ... under pytest-xdist (make test runs two)
if _WORKER:
    # Each worker draws its domains from its own residue class, so two workers never share one (they inherit the
    # controller's environment, ROS_DOMAIN_ID included: drawn alike, they collided, and a plant refused to start).
    _N = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    _W = int(_WORKER.removeprefix("gw"))
    _PER = (rosenv.SAFE_DOMAINS.stop - 1) // _N
    rosenv.private_domain = lambda salt: 1 + (salt % _PER) * _N + _W  # also for the reproductions' batches run here
    os.environ["ROS_DOMAIN_ID"] = str(rosenv.private_domain(os.getpid()))
else:
    os.environ.setdefault("ROS_DOMAIN_ID", str(rosenv.private_domain(os.getpid())))
rosenv.configure()


#: Fixtures that run the real graph through bringup: a test that uses one is a graph test.
GRAPH_FIXTURES = {"scenario_run", "lockstep_log", "bridge_run"}


def pytest_collection_modifyitems(items):
    """Mark graph tests (they start processes: seconds each) and in-process ROS tests, so ``-m "not graph"`` runs the rest."""
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if names & GRAPH_FIXTURES and not item.get_closest_marker("graph"):
            item.add_marker(pytest.mark.graph)
        elif "ros_context" in names and not item.get_closest_marker("graph"):
            item.add_marker(pytest.mark.ros)


@pytest.fixture(autouse=True)
def _a_process_makes_a_graph_test(request, monkeypatch):
    """A test that starts a Python process (bringup, a node, a Dask worker, an interpreter for an import check) must be
    marked ``graph``: it costs seconds, and ``-m "not graph"`` must leave it out. Unmarked, the start fails the test."""
    if request.node.get_closest_marker("graph"):
        return
    import multiprocessing.util
    import subprocess

    def refused(argv) -> None:
        program = argv if isinstance(argv, (str, bytes, os.PathLike)) else argv[0]
        if os.path.basename(os.fsdecode(program)).startswith("python") or os.fsdecode(program) == sys.executable:
            raise AssertionError(f"{request.node.nodeid} starts a Python process ({os.fsdecode(program)}): mark it pytest.mark.graph")

    execute_child, spawnv_passfds = subprocess.Popen._execute_child, multiprocessing.util.spawnv_passfds

    def checked_execute_child(self, args, *rest, **kwargs):
        refused(args)
        return execute_child(self, args, *rest, **kwargs)

    def checked_spawnv_passfds(path, args, passfds):
        refused(path)
        return spawnv_passfds(path, args, passfds)

    monkeypatch.setattr(subprocess.Popen, "_execute_child", checked_execute_child)
    monkeypatch.setattr(multiprocessing.util, "spawnv_passfds", checked_spawnv_passfds)


_MODULES = iter(range(1, 10_000))


@pytest.fixture(scope="module", autouse=True)
def module_domain():
    """Each test module on a domain of its own: a node a module killed by SIGKILL stays in its domain's graph
    until its lease runs out (Fast DDS: 20 s), and the next module's one-shot order must not match its ghost."""
    session = os.environ["ROS_DOMAIN_ID"]
    os.environ["ROS_DOMAIN_ID"] = str(rosenv.private_domain(int(session) + next(_MODULES)))
    try:
        yield int(os.environ["ROS_DOMAIN_ID"])
    finally:
        os.environ["ROS_DOMAIN_ID"] = session


@pytest.fixture
def ros_context():
    """A private rclpy Context, shut down after the test."""
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.fixture(scope="session")
def ore_carrier():
    from ship_sim.vessel import load_vessel

    return load_vessel("ore_carrier")


@pytest.fixture
def ros1_mcap(tmp_path) -> Path:
    """An empty MCAP file with the ros1 profile: readers of ROS 2 logs must refuse it."""
    from mcap.writer import Writer

    path = tmp_path / "ros1.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros1", library="test")
        w.finish()
    return path
