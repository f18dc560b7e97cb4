"""Time ``tart analyze`` on a study-sized synthetic record set, with and without figures.

The set (``analysis.synthetic``): 10 participants × 32 trials with touches; the
four strategies (Variance, Entropy, Random, YOTO) each matched to every human
trial (same layout, the participant's touch budget) with touches and rounds;
and a sweep of ``--seeds`` runs per strategy of the 32 design trials with 20
rounds each. Each timing is a fresh ``python -m tart analyze`` process, so it
includes the interpreter start and the imports, as a user sees it. The goal:
all tables (``--no-figures``) in under 3 s.

Run from the repository root::

    PYTHONPATH=$PWD python benchmarks/bench_analyze.py [--repeat 3] [--seeds 1]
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
sys.path.insert(0, str(ROOT))

from analysis.synthetic import write_synthetic_records  # noqa: E402


def run(data: Path, out: Path, figures: bool) -> tuple[float, float]:
    """Wall seconds and CPU seconds (user + system) of one ``tart analyze`` process."""
    cmd = [sys.executable, "-m", "tart", "analyze", str(data), "--out", str(out)]
    if not figures:
        cmd.append("--no-figures")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, cwd=ROOT, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def in_process(data: Path) -> dict[str, float]:
    """Where the time of the tables goes: imports, reading, each section."""
    t0 = time.perf_counter()
    from analysis import report as sections
    from analysis.load import comparison_set, load_records

    t1 = time.perf_counter()
    import pingouin  # noqa: F401  (imported lazily by the statistics)

    t2 = time.perf_counter()
    records = load_records(data)
    t3 = time.perf_counter()
    comp, conf = comparison_set(records.trials)
    notes: list[str] = []
    sections._accuracy_section(records, comp, conf, notes)
    sections._touches_section(records, comp, notes)
    sections._dwell_section(records, comp, ("yoto",), notes)
    sections._most_touched_section(records, comp, "fractional")
    sections._confusion_section(comp)
    sections._learning_section(records, notes)
    t4 = time.perf_counter()
    sections._stats_section(comp, notes)
    t5 = time.perf_counter()
    return {"import analysis (pandas, scipy)": t1 - t0, "import pingouin": t2 - t1,
            "read + check records": t3 - t2, "tables except statistics": t4 - t3,
            "statistics": t5 - t4}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=1,
                        help="sweep runs per strategy (default: %(default)s)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "data"
        start = time.perf_counter()
        paths = write_synthetic_records(data, participants=10, rounds=20, seeds=args.seeds)
        made = time.perf_counter() - start
        from protocols import read_table

        rows = {s: sum(len(read_table(p)) for p in paths if p.name.endswith(f"_{s}.tsv"))
                for s in ("beh", "events", "rounds")}
        print(f"record set: {len(paths)} files, {rows['beh']} trials, {rows['events']} "
              f"touches, {rows['rounds']} rounds (written in {made:.1f} s)")
        print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPU(s), load average "
              f"{os.getloadavg()[0]:.1f} (other work on the machine inflates wall times)")
        for figures in (False, True):
            runs = [run(data, Path(tmp) / f"r{i}", figures) for i in range(args.repeat)]
            walls = [w for w, _ in runs]
            cpus = [c for _, c in runs]
            label = "with figures" if figures else "tables only "
            print(f"tart analyze, {label}: wall median {statistics.median(walls):.2f} s "
                  f"(min {min(walls):.2f}, max {max(walls):.2f}); CPU median "
                  f"{statistics.median(cpus):.2f} s; {args.repeat} runs")
        print("tables, in one process (first run):")
        for name, seconds in in_process(data).items():
            print(f"  {name:32s} {seconds:6.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
