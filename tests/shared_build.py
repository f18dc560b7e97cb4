"""Build a test input once per run, whichever pytest-xdist worker asks for it first.

A session fixture is built anew in every xdist worker that runs one of its tests, and
``--dist worksteal`` spreads a module's tests over the workers: a whole ``tart demo`` was
made three times for the four tests that read it. :func:`build_once` makes a folder once
for the run (in the folder the workers' temporary folders share), under a file lock: the
first worker to ask builds it, the others wait for that build and read it.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

from filelock import FileLock

__all__ = ["build_once"]


def build_once(tmp_path_factory, name: str, build: Callable[[Path], None]) -> Path:
    """``build(folder)`` once for the test run; returns ``folder`` (``<run temp>/<name>``).

    A build that raises leaves no finished folder: the next test that asks tries again
    (and fails the same way, with its own traceback). Tests must only read the folder.
    """
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # shared by the run's workers
    folder, done = root / name, root / f"{name}.done"
    with FileLock(str(root / f"{name}.lock")):
        if not done.exists():
            shutil.rmtree(folder, ignore_errors=True)
            build(folder)
            done.touch()
    return folder
