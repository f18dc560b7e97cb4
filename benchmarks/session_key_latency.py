"""Latency from a key press to its fsynced event in the session log.

Two measurements, printed as median / 95th percentile / max in milliseconds:

1. **runner**: ``SessionRunner.press`` from the call (the key's timestamp) to
   its return, when the event is fsynced to the log (and, for a confirmed
   trial, the records are rewritten). No display needed.
2. **window** (``--window``, needs PsychoPy and an X display): the real
   window in this process; a thread sends each key to the X server with
   XTest (libXtst via ctypes) and the time from the flushed key press to the
   moment the window's loop has its event fsynced is measured. This includes
   the wait for the loop's next poll (Xvfb has no vsync, so the loop polls
   every ~2 ms; on a 60 Hz display a flip waits up to 16.7 ms more).

Usage::

    PYTHONPATH=$PWD python benchmarks/session_key_latency.py [--n 300] [--dir DATA]
    xvfb-run -s "-screen 0 1280x800x24" env PYTHONPATH=$PWD \
        /work/venv-gui/bin/python benchmarks/session_key_latency.py --window
"""

from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import statistics
import tempfile
import threading
import time
from pathlib import Path

from protocols import DESIGN, DesignRow, write_table
from study.session import SessionRunner

# One trial's keys: start, touches, answer, choose, confirm - cycled.
TRIAL = ["space", "0", "1", "2", "3", "4", "1", "l", "2", "a", "2", "return"]


def _design(folder: Path, n_trials: int) -> Path:
    rows = [DesignRow("01", i, i, "F1", "F2", "F1", "F3", "F4", 2) for i in range(1, n_trials + 1)]
    return write_table(folder / "design.tsv", rows, DESIGN)


def _summary(name: str, values_ms: list[float]) -> str:
    values = sorted(values_ms)
    p95 = values[min(len(values) - 1, int(0.95 * len(values)))]
    return (f"{name:<34} n={len(values):>4}  median {statistics.median(values):7.3f} ms  "
            f"p95 {p95:7.3f} ms  max {values[-1]:7.3f} ms")


def bench_runner(folder: Path, n: int) -> None:
    n_trials = n // len(TRIAL) + 1
    runner = SessionRunner(folder / "data", "01", "01", _design(folder, n_trials),
                           screening_required=False)
    touch, confirm = [], []
    for i in range(n):
        key = TRIAL[i % len(TRIAL)]
        t0 = time.perf_counter()
        runner.press(key, t0)
        dt = (time.perf_counter() - t0) * 1000
        (confirm if key == "return" else touch).append(dt)
    runner.close()
    print(_summary("runner: key -> fsynced event", touch))
    print(_summary("runner: confirm (+ records rewrite)", confirm))


class _XTest:
    """Send key events straight to the X server (libXtst through ctypes), timing the send."""

    def __init__(self) -> None:
        x11 = ctypes.cdll.LoadLibrary(ctypes.util.find_library("X11") or "libX11.so.6")
        self.xtst = ctypes.cdll.LoadLibrary(ctypes.util.find_library("Xtst") or "libXtst.so.6")
        x11.XOpenDisplay.restype = ctypes.c_void_p
        x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
        x11.XStringToKeysym.restype = ctypes.c_ulong
        x11.XKeysymToKeycode.argtypes = [ctypes.c_void_p, ctypes.c_ulong]
        x11.XFlush.argtypes = [ctypes.c_void_p]
        self.xtst.XTestFakeKeyEvent.argtypes = [ctypes.c_void_p, ctypes.c_uint, ctypes.c_int,
                                                ctypes.c_ulong]
        self.x11 = x11
        self.dpy = x11.XOpenDisplay(None)
        if not self.dpy:
            raise RuntimeError("cannot open the X display")

    def key(self, name: str) -> float:
        """Press and release ``name``; return perf_counter() when the press was flushed."""
        code = self.x11.XKeysymToKeycode(self.dpy, self.x11.XStringToKeysym(name.encode()))
        self.xtst.XTestFakeKeyEvent(self.dpy, code, 1, 0)
        self.x11.XFlush(self.dpy)
        sent = time.perf_counter()
        self.xtst.XTestFakeKeyEvent(self.dpy, code, 0, 0)
        self.x11.XFlush(self.dpy)
        return sent


def bench_window(folder: Path, n: int) -> None:
    from study.session.window import SessionWindow

    runner = SessionRunner(folder / "win", "01", "01", _design(folder, n // len(TRIAL) + 2),
                           screening_required=False)
    window = SessionWindow(runner, size=(800, 500))
    xtest = _XTest()
    done = threading.Event()
    logged: list[tuple[float, bool]] = []
    plain: list[float] = []
    confirms: list[float] = []

    def on_event(key: str, t_down: float, events: list, now: float) -> None:
        logged.append((time.perf_counter(), any(e["event"] == "confirm" for e in events)))
        done.set()

    def send() -> None:
        time.sleep(2.0)  # the window is up
        for i in range(n):
            key = {"space": "space", "return": "Return"}.get(TRIAL[i % len(TRIAL)],
                                                             TRIAL[i % len(TRIAL)])
            done.clear()
            sent = xtest.key(key)
            if not done.wait(5):
                break
            at, confirmed = logged[-1]
            (confirms if confirmed else plain).append((at - sent) * 1000)
            time.sleep(0.03)
        for key in ("Escape", "y"):
            xtest.key(key)
            time.sleep(0.3)

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    window.run(on_event=on_event)
    thread.join(5)
    print(_summary("window: X key event -> fsynced", plain))
    print(_summary("window: confirm key (+ records)", confirms))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=300, help="key presses (default 300)")
    parser.add_argument("--dir", type=Path, help="folder for the log (default: a temp folder "
                                                 "in the current directory's filesystem)")
    parser.add_argument("--window", action="store_true", help="also measure the real window")
    args = parser.parse_args()
    base = args.dir or Path(tempfile.mkdtemp(prefix=".tart-bench-", dir="."))
    base.mkdir(parents=True, exist_ok=True)
    print(f"log folder: {base.resolve()}")
    bench_runner(base, args.n)
    if args.window:
        bench_window(base, min(args.n, 120))


if __name__ == "__main__":
    main()
