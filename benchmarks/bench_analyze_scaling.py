"""How ``tart analyze`` scales with the number of participants: time, memory, report size.

For each size (default 20, 50, 100, 200 and 500 participants) a synthetic record set
(:mod:`analysis.synthetic`: each participant the 32 trials of the 8-fabric design with
touches; Variance, Entropy, Random and YOTO each matched to every participant trial,
with touches and rounds; one 20-round sweep run per strategy) is analysed by fresh
``python -m tart analyze`` processes, with and without figures, as a user runs it.
Each run records its wall and CPU seconds (the process and its figure workers), its
peak memory, the report's size and the load average before and after. The exponent
``b`` of ``time ≈ a · participants^b`` is fitted by least squares on the logarithms,
over all sizes, and between each two neighbouring sizes (the last is the cost's
growth where the fixed costs — imports, the interpreter — weigh least).

``--baseline DIR`` times another checkout (e.g. ``git archive <commit> | tar -x -C
DIR``) on the same records in the same run, interleaved with this one, at
``--baseline-sizes`` (an old checkout may take minutes at 200), so a before/after
ratio is measured under the same load. ``--profile N`` prints where the time goes at
N participants, in one process of each checkout: reading the records, each section's
tables, each table's files and each figure (CPU seconds).

The results are written to ``benchmarks/results/analyze-scaling.tsv`` (and the
profile to ``analyze-profile.tsv``); the README's block
(``benchmarks/readme_figures.py --only analyze``) and the limits in
``docs/analysis.md`` are rendered from them (``--write-docs``), and tests keep both
equal to what the results file renders. Run from the repository root::

    PYTHONPATH=$PWD python benchmarks/bench_analyze_scaling.py [--sizes 20,50,100,200,500]
        [--repeat 1] [--baseline DIR] [--baseline-sizes 20,50,100] [--profile 200]
        [--work DIR] [--append] [--write-docs]

Targets (issue 39): 200 participants with figures in at most 15 s on a 2-core
machine, the report at most 5 MB, the fitted exponent at most 1.2.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks._doc_block import read_block, write_block  # noqa: E402
from benchmarks._tsv import append_rows, read_rows, write_rows  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "analyze-scaling.tsv"
PROFILE = ROOT / "benchmarks" / "results" / "analyze-profile.tsv"
DOC = ROOT / "docs" / "analysis.md"
SIZES = (20, 50, 100, 200, 500)
FIELDS = ["checkout", "participants", "trials", "touches", "rounds", "files", "figures",
          "run", "wall_s", "cpu_s", "max_rss_mb", "report_bytes", "figure_bytes",
          "table_bytes", "load_before", "load_after", "cpus", "python"]
PROFILE_FIELDS = ["checkout", "participants", "kind", "name", "cpu_s", "load_before",
                  "load_after"]
TARGET_S, TARGET_BYTES, TARGET_EXPONENT = 15.0, 5_000_000, 1.2


def load() -> str:
    return f"{os.getloadavg()[0]:.1f}"


def record_set(work: Path, participants: int) -> Path:
    """The synthetic record set of ``participants`` under ``work`` (written once, reused)."""
    from analysis.synthetic import write_synthetic_records

    data = work / f"data-{participants}"
    done = data / ".complete"
    if not done.exists():
        start = time.perf_counter()
        write_synthetic_records(data, participants=participants, rounds=20, seeds=1)
        done.write_text("written by bench_analyze_scaling.py\n", encoding="utf-8")
        print(f"  {participants} participants: record set written in "
              f"{time.perf_counter() - start:.0f} s", flush=True)
    return data


def counts(data: Path) -> dict[str, int]:
    from analysis.load import load_records

    records = load_records(data)
    return {"trials": len(records.trials), "touches": len(records.touches),
            "rounds": len(records.rounds),
            "files": sum(len(v) for v in records.files.values())}


def folder_bytes(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def timed(code: Path, data: Path, out: Path, figures: bool) -> dict[str, float]:
    """One ``tart analyze`` process: wall, CPU (its figure workers included), peak memory."""
    cmd = [sys.executable, "-m", "tart", "analyze", str(data), "--out", str(out)]
    if not figures:
        cmd.append("--no-figures")
    env = {**os.environ, "PYTHONPATH": str(code)}
    before = load()
    start = time.perf_counter()
    child = subprocess.Popen(cmd, env=env, cwd=code, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed (exit {child.returncode})")
    return {"wall_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime,
            "max_rss_mb": usage.ru_maxrss / 1024, "report_bytes": folder_bytes(out),
            "figure_bytes": folder_bytes(out / "figures") if figures else 0,
            "table_bytes": folder_bytes(out / "tables"), "load_before": before,
            "load_after": load()}


def measure(sizes, repeat: int, codes: dict[str, Path], baseline_sizes, work: Path,
            progress: Path) -> list[dict]:
    rows = []
    for n in sizes:
        data = record_set(work, n)
        size = counts(data)
        for run in range(repeat):
            for figures in (False, True):
                for name, code in codes.items():
                    if name != "this" and n not in baseline_sizes:
                        continue
                    with tempfile.TemporaryDirectory(dir=work) as tmp:
                        got = timed(code, data, Path(tmp) / "report", figures)
                    row = {"checkout": name, "participants": n, **size,
                           "figures": int(figures), "run": run,
                           **{k: (f"{v:.3f}" if isinstance(v, float) else v)
                              for k, v in got.items()},
                           "cpus": os.cpu_count(), "python": sys.version.split()[0]}
                    append_rows(progress, FIELDS, [row])
                    rows.append(row)
                    print(f"  {name:8s} {n:4d} participants, "
                          f"{'figures   ' if figures else 'no figures'}: "
                          f"{float(row['wall_s']):6.1f} s wall, {float(row['cpu_s']):6.1f} s "
                          f"CPU, {int(row['report_bytes']) / 1e6:5.2f} MB, "
                          f"{float(row['max_rss_mb']):6.0f} MB peak (load "
                          f"{row['load_before']} -> {row['load_after']})", flush=True)
    return rows


# --- from the results: medians, exponents, the rendered blocks -----------------------

def medians(rows: list[dict], checkout: str = "this") -> dict[tuple[int, int], dict]:
    """(participants, figures) → median wall and CPU s, the report's bytes, loads, counts."""
    cells: dict[tuple[int, int], list[dict]] = {}
    for r in rows:
        if r["checkout"] == checkout:
            cells.setdefault((int(r["participants"]), int(r["figures"])), []).append(r)
    out = {}
    for key, runs in sorted(cells.items()):
        out[key] = {
            "wall_s": statistics.median(float(r["wall_s"]) for r in runs),
            "cpu_s": statistics.median(float(r["cpu_s"]) for r in runs),
            "max_rss_mb": max(float(r["max_rss_mb"]) for r in runs),
            "report_bytes": int(runs[0]["report_bytes"]),
            "loads": [float(r["load_before"]) for r in runs]
            + [float(r["load_after"]) for r in runs],
            "trials": int(runs[0]["trials"]), "touches": int(runs[0]["touches"]),
            "runs": len(runs)}
    return out


def exponent(points: list[tuple[float, float]]) -> float:
    """Least-squares slope of log(y) on log(x).

    Examples
    --------
    >>> round(exponent([(10, 3.0), (20, 12.0), (40, 48.0)]), 6)
    2.0
    """
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(y) for _, y in points]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    return (sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True))
            / sum((x - mx) ** 2 for x in xs))


def exponents(cells: dict, figures: int, what: str = "wall_s") -> dict[str, float]:
    """The fitted exponent over all sizes and between neighbouring sizes."""
    points = sorted((n, c[what]) for (n, f), c in cells.items() if f == figures)
    out = {"all": exponent(points)} if len(points) > 1 else {}
    for a, b in itertools.pairwise(points):
        out[f"{a[0]}-{b[0]}"] = exponent([a, b])
    return out


def _mb(n: int) -> str:
    return f"{n / 1e6:.1f} MB"


def render_readme(rows: list[dict]) -> str:
    """The README's block: the table of sizes and the fitted exponents."""
    cells = medians(rows)
    sizes = sorted({n for n, _ in cells})
    loads = [x for c in cells.values() for x in c["loads"]]
    first = next(r for r in rows if r["checkout"] == "this")
    lines = [
        f"Measured by `benchmarks/bench_analyze_scaling.py` ({first['cpus']} CPUs shared with "
        f"other work, load average {min(loads):.1f}–{max(loads):.1f}; Python "
        f"{first['python']}): a fresh `tart analyze` process on synthetic records — each "
        "participant the 32 trials of the 8-fabric design with touches, Variance, Entropy, "
        "Random and YOTO matched to every participant trial, one 20-round sweep run per "
        "strategy. Wall time follows the machine's load (the load column); CPU time (the "
        "process and its figure workers) much less.", "",
        "| participants | trials | touches | tables only: wall / CPU | with figures: wall / "
        "CPU | peak memory | report | load |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for n in sizes:
        plain, full = cells.get((n, 0)), cells.get((n, 1))
        if plain is None or full is None:
            continue
        both = plain["loads"] + full["loads"]
        lines.append(f"| {n} | {full['trials']:,} | {full['touches']:,} | "
                     f"{plain['wall_s']:.1f} / {plain['cpu_s']:.1f} s | "
                     f"{full['wall_s']:.1f} / {full['cpu_s']:.1f} s | "
                     f"{full['max_rss_mb']:.0f} MB | {_mb(full['report_bytes'])} | "
                     f"{min(both):.1f}–{max(both):.1f} |")
    cpu, plain_cpu = exponents(cells, 1, "cpu_s"), exponents(cells, 0, "cpu_s")
    wall = exponents(cells, 1)
    last = f"{sizes[-2]}-{sizes[-1]}" if len(sizes) > 1 else ""
    nan = float("nan")
    lines += ["", (
        f"Fitted exponent of the time in the participants (time ≈ a · n^b, least squares "
        f"over {sizes[0]}–{sizes[-1]}): **b = {cpu.get('all', nan):.2f}** in CPU time with "
        f"figures, {plain_cpu.get('all', nan):.2f} tables only ({wall.get('all', nan):.2f} "
        f"in wall time, under the load above); between {sizes[-2]} and {sizes[-1]} "
        f"participants, where the fixed costs weigh least, {cpu.get(last, nan):.2f} and "
        f"{plain_cpu.get(last, nan):.2f}. What grows faster than the records is the "
        "inter-participant distance matrix (its CSV keeps every pair); its figure beyond "
        "30 participants is the clustered matrix without numbers and the distribution of "
        "the distances.")]
    return "\n".join(lines)


def render_limits(rows: list[dict]) -> str:
    """docs/analysis.md's limits: size and time at the largest size measured."""
    cells = medians(rows)
    n = max(n for n, _ in cells)
    plain, full = cells[(n, 0)], cells[(n, 1)]
    loads = full["loads"] + plain["loads"]
    first = next(r for r in rows if r["checkout"] == "this")
    return (
        f"At {n} participants ({full['trials']:,} trials, {full['touches']:,} touches, "
        f"robot strategies matched to every participant trial), measured by "
        f"`benchmarks/bench_analyze_scaling.py` on {first['cpus']} shared CPUs (load "
        f"average {min(loads):.1f}–{max(loads):.1f}): `tart analyze` takes "
        f"**{full['wall_s']:.1f} s** with figures ({full['cpu_s']:.1f} s of CPU) and "
        f"{plain['wall_s']:.1f} s with `--no-figures`, at most {full['max_rss_mb']:.0f} MB "
        f"of memory, and writes a report of **{_mb(full['report_bytes'])}** "
        f"({_mb(plain['report_bytes'])} without figures), most of it the "
        f"inter-participant distances' CSV, which grows with the square of the "
        f"participants (every ordered pair: {n * (n - 1):,} rows).")


DOC_MARKERS = ("<!-- bench_analyze_scaling:limits:start -->",
               "<!-- bench_analyze_scaling:limits:end -->")


def doc_block(text: str | None = None) -> str:
    """What docs/analysis.md holds between the limits markers."""
    return read_block(DOC, DOC_MARKERS, text)


def write_doc(block: str) -> bool:
    return write_block(DOC, DOC_MARKERS, block)


# --- where the time goes --------------------------------------------------------------

_PROFILE_CODE = r'''
import sys, time
from pathlib import Path
import analysis.report.page as page
from analysis.report.items import Section, Table
from analysis.report.drawing import _save_plot
from analysis.report.sections import load_sections
import pingouin, analysis.figures  # imports apart
cpu = time.process_time
specs, data, out = load_sections(), sys.argv[1], Path(sys.argv[2])
a = cpu(); from analysis.load import load_records; load_records(data)
print(f"read\tload_records\t{cpu() - a:.3f}", flush=True)
def run(sections, ctx):
    built = []
    for spec in sections:
        a = cpu(); items = list(spec.build(ctx))
        print(f"section\t{spec.title}\t{cpu() - a:.3f}", flush=True)
        built.append(Section(spec.title, items))
    return [s for s in built if s.items]
page._run = run
report = page.build_report(data)
(out / "tables").mkdir(parents=True); (out / "figures").mkdir()
for section in report.sections:
    for item in section.items:
        a = cpu()
        if isinstance(item, Table):
            page._write_table(out / "tables", item); kind = "table"
        else:
            _save_plot(item, out / "figures"); kind = "figure"
        print(f"{kind}\t{item.name}\t{cpu() - a:.3f}", flush=True)
'''


def profile(codes: dict[str, Path], data: Path, n: int, work: Path) -> list[dict]:
    """Each checkout's CPU seconds per step at ``n`` participants, in one process each."""
    rows = []
    for name, code in codes.items():
        with tempfile.TemporaryDirectory(dir=work) as tmp:
            before = load()
            printed = subprocess.run(
                [sys.executable, "-c", _PROFILE_CODE, str(data), str(Path(tmp) / "r")],
                env={**os.environ, "PYTHONPATH": str(code)}, cwd=code, check=True,
                stdout=subprocess.PIPE, text=True).stdout
            after = load()
        for line in printed.splitlines():
            kind, item, seconds = line.split("\t")
            rows.append({"checkout": name, "participants": n, "kind": kind, "name": item,
                         "cpu_s": seconds, "load_before": before, "load_after": after})
    return rows


def print_profile(rows: list[dict]) -> None:
    names = list(dict.fromkeys(r["checkout"] for r in rows))
    cell = {(r["checkout"], r["kind"], r["name"]): float(r["cpu_s"]) for r in rows}
    steps = list(dict.fromkeys((r["kind"], r["name"]) for r in rows))
    steps.sort(key=lambda k: -max(cell.get((c, *k), 0.0) for c in names))
    print("  CPU s per step: " + " | ".join(names))
    for kind, item in steps[:25]:
        print(f"  {kind:7s} {item[:44]:44s} " + " ".join(
            f"{cell.get((c, kind, item), float('nan')):8.2f}" for c in names))
    for c in names:
        total = {k: sum(v for (cc, kk, _), v in cell.items() if cc == c and kk == k)
                 for k in ("read", "section", "table", "figure")}
        print(f"  {c}: " + ", ".join(f"{k} {v:.1f} s" for k, v in total.items()))


def _sizes(text: str) -> list[int]:
    if not re.fullmatch(r"[0-9]+(,[0-9]+)*", text):
        raise argparse.ArgumentTypeError(f"{text!r}: sizes are numbers separated by commas")
    return [int(v) for v in text.split(",")]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=_sizes, default=list(SIZES))
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--baseline", type=Path, default=None,
                        help="another checkout timed on the same records, interleaved")
    parser.add_argument("--baseline-sizes", type=_sizes, default=[20, 50, 100])
    parser.add_argument("--profile", type=int, default=None, metavar="N",
                        help="also profile both checkouts at N participants")
    parser.add_argument("--work", type=Path, default=None,
                        help="folder for the record sets (kept, reused) and the progress")
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--append", action="store_true",
                        help="add the runs to those of the results file (the medians take "
                             "them all) instead of replacing it")
    parser.add_argument("--write-docs", action="store_true",
                        help="rewrite docs/analysis.md's limits from the results")
    parser.add_argument("--render-only", action="store_true",
                        help="print the rendered blocks from the results, measure nothing")
    args = parser.parse_args(argv)
    if args.render_only:
        rows = read_rows(args.results)
        print(render_readme(rows), "\n", render_limits(rows), sep="\n")
        if args.write_docs:
            changed = write_doc(render_limits(rows))
            print(f"docs/analysis.md {'rewritten' if changed else 'unchanged'}")
        return 0
    work = args.work or Path(tempfile.mkdtemp(prefix="bench-analyze-"))
    work.mkdir(parents=True, exist_ok=True)
    codes = {"this": ROOT}
    if args.baseline is not None:
        codes["baseline"] = args.baseline.resolve()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPU(s), load average "
          f"{', '.join(f'{x:.1f}' for x in os.getloadavg())}; work folder {work}", flush=True)
    progress = work / f"progress-{time.strftime('%Y%m%d-%H%M%S')}.tsv"
    rows = measure(args.sizes, args.repeat, codes, set(args.baseline_sizes), work, progress)
    if args.append and args.results.exists():
        rows = [*read_rows(args.results), *rows]
    write_rows(args.results, FIELDS, rows)
    for name in codes:
        cells = medians(rows, name)
        for figures in (0, 1):
            fitted = exponents(cells, figures)
            print(f"{name}, {'with figures' if figures else 'tables only '}: exponent "
                  + ", ".join(f"{k} {v:.2f}" for k, v in fitted.items()))
    if "baseline" in codes:
        this, base = medians(rows, "this"), medians(rows, "baseline")
        for key in sorted(set(this) & set(base)):
            print(f"baseline / this at {key[0]} participants "
                  f"{'with figures' if key[1] else 'tables only'}: wall "
                  f"{base[key]['wall_s'] / this[key]['wall_s']:.2f}x, CPU "
                  f"{base[key]['cpu_s'] / this[key]['cpu_s']:.2f}x, report "
                  f"{base[key]['report_bytes'] / this[key]['report_bytes']:.1f}x")
    cells = medians(rows)
    if (200, 1) in cells:
        c = cells[(200, 1)]
        print(f"targets at 200 with figures: {c['wall_s']:.1f} s wall (target "
              f"<= {TARGET_S:g} s on a quiet machine), {c['cpu_s']:.1f} s CPU, report "
              f"{c['report_bytes'] / 1e6:.2f} MB (<= {TARGET_BYTES / 1e6:g} MB); exponent "
              f"{exponents(cells, 1).get('all', float('nan')):.2f} (<= {TARGET_EXPONENT})")
    if args.profile is not None:
        data = record_set(work, args.profile)
        found = profile(codes, data, args.profile, work)
        write_rows(PROFILE, PROFILE_FIELDS, found)
        print_profile(found)
    print(f"load average {', '.join(f'{x:.1f}' for x in os.getloadavg())} after")
    if args.write_docs:
        changed = write_doc(render_limits(rows))
        print(f"docs/analysis.md {'rewritten' if changed else 'unchanged'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
