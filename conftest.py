"""Settings every test process shares, applied before any test module imports torch."""

from __future__ import annotations

import os

# Under pytest-xdist each worker gets its share of the cores. Left alone, torch and
# OpenMP start one thread per core in every worker, and the oversubscribed
# convolutions ran five times slower (measured on 2 cores: the Inception-S 'all'
# learner test took 206 s under `-n 2`, 41 s alone on one thread).
_WORKERS = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
if _WORKERS > 1:
    _share = str(max(1, (os.cpu_count() or 1) // _WORKERS))
    for _name in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(_name, _share)


def pytest_collection_modifyitems(config, items):
    """The tests marked ``slow`` first, the rest in their order.

    pytest-xdist hands tests out in collection order, so a long test collected late
    runs on one worker while the others, done with theirs, wait for it; started
    first, it overlaps the many short ones. The same order in every worker (a
    stable sort), as xdist requires.
    """
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
