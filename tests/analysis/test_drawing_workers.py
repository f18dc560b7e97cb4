"""How many processes draw a report's figures: one per CPU that is idle now."""

from __future__ import annotations

import builtins
import io
import os
import sys
import types

import pytest

from analysis.report import drawing


def _loadavg(monkeypatch, *lines: str) -> None:
    """Serve ``lines`` as successive reads of /proc/loadavg (the last one repeats)."""
    reads = list(lines)
    real_open = builtins.open

    def fake_open(path, *args, **kwargs):
        if path == "/proc/loadavg":
            return io.StringIO(reads.pop(0) if len(reads) > 1 else reads[0])
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", fake_open)
    monkeypatch.setattr("time.sleep", lambda _: None)


def _jax(monkeypatch, backends: dict) -> None:
    """This process's JAX runtime as ``backends`` (empty: imported, not started)."""
    monkeypatch.setitem(sys.modules, "jax._src.xla_bridge",
                        types.SimpleNamespace(_backends=backends))


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity"), reason="Linux CPU affinity")
def test_figures_share_the_idle_cpus_and_not_the_busy_ones(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda _: {0, 1})
    _jax(monkeypatch, {})
    # a lagging 1-minute load average of 2.0 on a machine idle now: both CPUs draw
    monkeypatch.setattr(os, "getloadavg", lambda: (2.0, 1.5, 1.0))
    _loadavg(monkeypatch, "2.00 1.50 1.00 1/130 999")
    assert drawing._running_tasks() == 1
    assert drawing._workers(10) == 2
    assert drawing._workers(1) == 1  # never more processes than figures
    # one other task running beside this one: one CPU left, one process
    _loadavg(monkeypatch, "0.10 0.10 0.10 2/130 999")
    assert drawing._workers(10) == 1
    # a task that ran for one read of five is not counted
    _loadavg(monkeypatch, "0.1 0.1 0.1 3/130 9", "0.1 0.1 0.1 1/130 9", "0.1 0.1 0.1 1/130 9")
    assert drawing._running_tasks() == 1 and drawing._workers(10) == 2


def test_without_proc_loadavg_the_load_average_decides(monkeypatch):
    real_open = builtins.open

    def no_proc(path, *args, **kwargs):
        if path == "/proc/loadavg":
            raise FileNotFoundError(path)
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", no_proc)
    monkeypatch.setattr(os, "getloadavg", lambda: (3.0, 2.0, 1.0))
    assert drawing._running_tasks() == 3.0


@pytest.mark.skipif(not hasattr(os, "sched_getaffinity"), reason="Linux CPU affinity")
def test_after_jax_has_started_the_figures_are_drawn_in_this_process(monkeypatch):
    # tart demo renders its touches with JAX, then draws its report: a fork then is what
    # JAX warns of ("os.fork() ... will likely lead to a deadlock"), so no worker is forked
    monkeypatch.setattr(os, "sched_getaffinity", lambda _: {0, 1})
    _loadavg(monkeypatch, "0.10 0.10 0.10 1/130 999")
    _jax(monkeypatch, {})
    assert drawing._workers(10) == 2  # imported only: no runtime threads yet
    _jax(monkeypatch, {"cpu": object()})
    assert drawing._workers(10) == 1
    # a JAX whose internals read otherwise than this one's: treated as started
    monkeypatch.setitem(sys.modules, "jax._src.xla_bridge", types.SimpleNamespace())
    assert drawing._workers(10) == 1
