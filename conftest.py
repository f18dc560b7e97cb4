"""Settings every test process shares, applied before any test module imports torch."""

from __future__ import annotations

import os

import pytest

# Under pytest-xdist each worker gets its share of the cores. Left alone, torch and
# OpenMP start one thread per core in every worker, and the oversubscribed
# convolutions ran five times slower (measured on 2 cores: the Inception-S 'all'
# learner test took 206 s under `-n 2`, 41 s alone on one thread).
_WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
WALL_BOUND = "franka"
"""The marker of tests that wait on a real-time simulator (franky-sim runs at 1 kHz of
wall clock): twenty presses took 62 s of wall and used 40 % of one core."""
if _WORKERS > 1:
    _share = str(max(1, (os.cpu_count() or 1) // _WORKERS))
    for _name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(_name, _share)


@pytest.fixture(scope="session")
def _session_touch_cache(tmp_path_factory):
    """One touch cache for the whole run, shared by its xdist workers: a touch is one image
    whoever renders it (tests/robot/test_same_seed.py) and the cache writes atomically, so
    sharing it changes no record, only saves renders. Tests that need an empty cache name
    their own folder."""
    base = tmp_path_factory.getbasetemp()
    folder = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "touch-cache"
    folder.mkdir(exist_ok=True)
    return str(folder)


@pytest.fixture(autouse=True)
def _private_cache(_session_touch_cache, monkeypatch, tmp_path_factory):
    """Never read or write the user's touch cache from a test, nor litter the system's
    temporary folder: stable-baselines3's ``learn`` makes a folder ``SB3-<date>`` there
    for its logger unless ``SB3_LOGDIR`` names one (eleven a run of the policy tests)."""
    monkeypatch.setenv("TART_CACHE_DIR", _session_touch_cache)
    monkeypatch.setenv("SB3_LOGDIR", str(tmp_path_factory.getbasetemp() / "sb3-logs"))


@pytest.hookimpl(optionalhook=True)  # xdist's hook: the GUI venv runs without xdist
def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker per core, and one more for the tests that wait on the clock.

    The simulated-Franka tests spend most of their time asleep while the simulator keeps
    real time (153 s of wall, 68 s of CPU for all ten); on a worker of their own they
    no longer hold one of the cores' workers idle.
    """
    return (os.cpu_count() or 1) + 1


def pytest_collection_modifyitems(config, items):
    items[:] = lane_order(items, max(1, _WORKERS))


def lane_order(items: list, workers: int) -> list:
    """Each xdist worker's queue starts with its share of the tests marked ``slow``.

    ``--dist worksteal`` hands worker k the k-th contiguous part of this order and
    lets an idle worker take the tail of a busy one's queue. With the slow tests
    simply moved to the front, they all fell into worker 0's part: it ran them one
    after another (330 s) while the other did the rest, and the run lasted as long
    as they did. Here
    part k is every n-th slow test (n workers), then its slice of the others, so the
    slow ones run side by side from the start and the short ones fill in. The same
    order in every worker, as xdist requires.

    With three workers or more, the last one's part starts with every test marked
    ``franka`` instead (the extra worker :func:`pytest_xdist_auto_num_workers` adds), so
    those waits overlap the other workers' computing.
    """
    lanes = workers - 1 if workers >= 3 else workers
    waiting = [item for item in items if workers >= 3 and item.get_closest_marker(WALL_BOUND)]
    waits = set(map(id, waiting))
    slow = [item for item in items if item.get_closest_marker("slow") is not None
            and id(item) not in waits]
    rest = [item for item in items if item.get_closest_marker("slow") is None
            and id(item) not in waits]
    order = []
    for k in range(workers):
        part = slice(k * len(rest) // workers, (k + 1) * len(rest) // workers)
        order += (slow[k::lanes] if k < lanes else waiting) + rest[part]
    return order


SUMMARY = "ci_summary"
"""The name under which a test leaves a line for the run's summary:
``record_property("ci_summary", "30 LaTeX tables compiled")``."""


def pytest_terminal_summary(terminalreporter):
    """Print what passing checks measured (their :data:`SUMMARY` lines), so that CI's log
    shows it; xdist brings the workers' lines back with their reports."""
    lines = [value for report in terminalreporter.stats.get("passed", [])
             for name, value in getattr(report, "user_properties", ()) if name == SUMMARY]
    if lines:
        terminalreporter.section("measured by passing tests")
        for line in sorted(lines):
            terminalreporter.write_line(line)
