"""Time ``tart analyze`` with and without figures, optionally against another checkout.

Each timing is a fresh ``python -m tart analyze`` process, so it includes the
interpreter start and the imports, as a user sees it. The record set is either a
folder given with ``--data`` (e.g. ``demo-output/data``: the demo's 80
simulated-participant and 240 robot trials) or, by default, a study-sized
synthetic set (:mod:`analysis.synthetic`: 10 participants × 32 trials with touches;
Variance, Entropy, Random and YOTO each matched to every participant trial, with
touches and rounds; a sweep of ``--seeds`` runs per strategy of the 32 design
trials with 20 rounds each).

``--baseline DIR`` times a second checkout (e.g. ``git worktree add /tmp/base
<commit>``) on the same records in the same run, its runs interleaved with this
checkout's, so that other work on the machine weighs on both alike; the load
average is printed before and after. The goal (issue 23): the demo's records in at
most 5 s with figures on a 2-core machine.

Run from the repository root::

    PYTHONPATH=$PWD python benchmarks/bench_analyze.py [--data DIR] [--baseline DIR]
        [--repeat 3] [--seeds 1]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(code: Path, data: Path, out: Path, figures: bool) -> tuple[float, float]:
    """Wall seconds and CPU seconds (user + system, workers included) of one analysis."""
    cmd = [sys.executable, "-m", "tart", "analyze", str(data), "--out", str(out)]
    if not figures:
        cmd.append("--no-figures")
    env = {**os.environ, "PYTHONPATH": str(code)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, cwd=code, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def in_process(data: Path, out: Path) -> dict[str, float]:
    """Where the time of this checkout goes, in one process: imports, tables, files."""
    t0 = time.perf_counter()
    from analysis.report.page import build_report, write_report
    from analysis.report.sections import load_sections

    load_sections()
    import pingouin  # noqa: F401  (imported by the statistics section)

    import analysis.figures  # noqa: F401  (matplotlib)

    t1 = time.perf_counter()
    from analysis.load import load_records

    load_records(data)
    t2 = time.perf_counter()
    report = build_report(data)
    t3 = time.perf_counter()
    write_report(report, out / "tables-only", figures=False)
    t4 = time.perf_counter()
    write_report(report, out / "one-worker", figures=True, workers=1)
    t5 = time.perf_counter()
    write_report(report, out / "workers", figures=True)
    t6 = time.perf_counter()
    return {"imports (pandas, scipy, pingouin, matplotlib)": t1 - t0,
            "read + check records": t2 - t1, "every table (records read again)": t3 - t2,
            "write tables and report.html": t4 - t3, "... with figures, 1 process": t5 - t4,
            "... with figures, forked workers": t6 - t5}


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f}, {five:.2f}, {fifteen:.2f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=None,
                        help="record folder to analyse (default: a synthetic set)")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout to time on the same records, interleaved")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=1,
                        help="synthetic set: sweep runs per strategy (default: %(default)s)")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        data = args.data
        if data is None:
            from analysis.synthetic import write_synthetic_records

            data = tmp / "data"
            start = time.perf_counter()
            write_synthetic_records(data, participants=10, rounds=20, seeds=args.seeds)
            print(f"synthetic record set written in {time.perf_counter() - start:.1f} s")
        from analysis.load import load_records

        records = load_records(data)
        print(f"records {data}: {len(records.trials)} trials, {len(records.touches)} touches, "
              f"{len(records.rounds)} rounds, "
              f"{sum(len(v) for v in records.files.values())} files")
        print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPU(s); load average "
              f"{load()} before (other work on the machine inflates wall times)")
        codes = {"this checkout": ROOT}
        if args.baseline is not None:
            codes = {"baseline": args.baseline.resolve(), **codes}
        times: dict[tuple[str, bool], list[tuple[float, float]]] = {}
        for i in range(args.repeat):
            for figures in (False, True):
                for name, code in codes.items():
                    out = tmp / f"{name.replace(' ', '-')}-{figures}-{i}"
                    times.setdefault((name, figures), []).append(run(code, data, out,
                                                                     figures))
        for (name, figures), runs in times.items():
            walls = [w for w, _ in runs]
            label = "with figures" if figures else "tables only "
            print(f"{name:13s} {label}: wall median {statistics.median(walls):5.2f} s (min "
                  f"{min(walls):5.2f}, max {max(walls):5.2f}); CPU median "
                  f"{statistics.median(c for _, c in runs):5.2f} s; {len(runs)} runs")
        print(f"load average {load()} after")
        print("this checkout, in one process (first run):")
        for name, seconds in in_process(data, tmp / "in-process").items():
            print(f"  {name:48s} {seconds:6.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
