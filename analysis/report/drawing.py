"""Drawing the report's figures: each into its PNG and PDF, by one or more processes.

Figures take most of a report's time (each is laid out once and rendered twice), and
they are independent of one another, so on a machine with idle CPUs forked workers
share them. A forked worker has the tables' frames already in memory: nothing is
computed again, and a figure's files are the same bytes whichever process draws it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from analysis.report.items import Plot

__all__ = ["draw_figures"]


def _save_plot(plot: Plot, folder: Path) -> int:
    """Draw one figure, write its PNG and PDF; return its width on the page (px)."""
    from analysis.figures import save_figure
    from analysis.report.pdf_fonts import lean_pdf_fonts

    lean_pdf_fonts()  # the PDF's fonts subset without their layout tables: same glyphs, faster
    fig = plot.draw()
    width = round(fig.get_size_inches()[0] * 110)
    save_figure(fig, folder / plot.name)
    return width


def _workers(n_plots: int) -> int:
    """Processes that draw figures side by side: one per idle CPU (this one counted), up to 4.

    A CPU that other work keeps busy gives nothing to a second process but its
    overhead (measured: on 2 cores at a load of 4, two processes took 30 % longer
    than one), so the count is the CPUs this process may use, plus one for itself,
    less the tasks running now (:func:`_running_tasks`).
    """
    import multiprocessing
    import os

    if "fork" not in multiprocessing.get_all_start_methods() or _jax_started():
        return 1
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    idle = round((cpus or 1) + 1 - _running_tasks())
    return max(1, min(4, cpus or 1, n_plots, idle))


def _jax_started() -> bool:
    """Whether JAX has started its runtime in this process (``tart demo`` renders touches
    before its report): XLA's thread pools do not survive a fork, and JAX warns on every
    fork after its start ("os.fork() ... will likely lead to a deadlock"), so the figures
    are then drawn here. OpenBLAS's threads, in every process that imports numpy, fork
    safely (they register their own fork handlers)."""
    import sys

    bridge = sys.modules.get("jax._src.xla_bridge")
    if bridge is None:  # JAX not imported: nothing of it runs
        return False
    # a private name: should a JAX release drop it, draw here (safe, slower), not fork
    return bool(getattr(bridge, "_backends", True))


def _running_tasks(reads: int = 5) -> float:
    """The tasks running or runnable now, this process included.

    Linux: the median of a few reads of ``/proc/loadavg``'s running count, 5 ms apart
    (one read can catch a task that runs for a moment). Elsewhere the 1-minute load
    average, which lags: after a demo's robot trials it stays near 2 for a minute on
    an idle machine, and read that way it cost the next analysis its second process
    (6.8 s where two processes took 5.0 s).
    """
    import os
    import statistics
    import time

    counts = []
    for i in range(reads):
        try:
            with open("/proc/loadavg", encoding="ascii") as handle:
                counts.append(int(handle.read().split()[3].split("/")[0]))
        except (OSError, ValueError, IndexError):
            return os.getloadavg()[0]
        if i < reads - 1:
            time.sleep(0.005)
    return statistics.median(counts)


def _answer(work, conn) -> None:  # in a figure worker: send back the widths or the failure
    import traceback

    try:
        conn.send(("ok", work()))
    except BaseException:  # reported to the parent, which raises
        conn.send(("error", traceback.format_exc()))
    finally:
        conn.close()


def draw_figures(plots: Sequence[Plot], folder: Path, workers: int | None = None,
                 meanwhile: Callable[[], None] | None = None) -> list[int]:
    """Draw and write every figure into ``folder``; return their page widths, in order.

    Figures take most of a report's time (each is laid out once and rendered twice, PNG
    and PDF), and they are independent, so ``workers`` forked processes (default: one
    per idle CPU, up to 4; 1 = this process alone) take them in turn from a shared
    counter, the heaviest (:attr:`Plot.weight`) first.
    Forked workers share the computed tables with this process: nothing is computed
    again. The files are the same whichever process draws them.

    Parameters
    ----------
    plots : sequence of Plot
        The figures, in report order.
    folder : pathlib.Path
        Where ``<name>.png`` and ``<name>.pdf`` are written.
    workers : int, optional
        Processes drawing figures (this one included).
    meanwhile : callable, optional
        Other work of this process (e.g. writing the tables), done while the workers
        draw, before this process takes its own share of the figures.

    Returns
    -------
    list of int
    """
    workers = _workers(len(plots)) if workers is None else max(1, min(workers, len(plots)))
    if workers <= 1:
        if meanwhile is not None:
            meanwhile()
        return [_save_plot(plot, folder) for plot in plots]
    import multiprocessing

    context = multiprocessing.get_context("fork")
    counter = context.Value("i", 0)
    heaviest = sorted(range(len(plots)), key=lambda i: -plots[i].weight)

    def work() -> dict[int, int]:
        done = {}
        while True:
            with counter.get_lock():
                turn = counter.value
                counter.value += 1
            if turn >= len(plots):
                return done
            index = heaviest[turn]
            done[index] = _save_plot(plots[index], folder)

    children = []
    try:
        for _ in range(workers - 1):
            receive, send = context.Pipe(duplex=False)
            child = context.Process(target=_answer, args=(work, send), daemon=True)
            child.start()
            send.close()
            children.append((child, receive))
        if meanwhile is not None:
            meanwhile()
        widths = work()
        for child, receive in children:
            try:
                status, answer = receive.recv()
            except EOFError:
                status, answer = "error", f"figure worker {child.pid} ended without an answer"
            child.join()
            if status != "ok":
                raise RuntimeError(f"drawing the figures failed in a worker:\n{answer}")
            widths.update(answer)
    finally:
        for child, _ in children:
            if child.is_alive():
                child.terminate()
                child.join()
    return [widths[i] for i in range(len(plots))]
