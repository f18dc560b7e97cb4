"""The README's figures, written by code: one function per README section this script owns.

Run from the repository root::

    PYTHONPATH=. python benchmarks/readme_figures.py               # measure and rewrite all
    PYTHONPATH=. python benchmarks/readme_figures.py --only power  # one section
    PYTHONPATH=. python benchmarks/readme_figures.py --render-only # rewrite from the results

A section is one function registered with :func:`section`: ``fn(measure)`` runs
what the README quotes when ``measure`` is true and writes its results to
``benchmarks/results/readme-<name>.tsv`` (the committed record of the
measurement), then renders the Markdown block from that file alone and returns
it. The README holds the block between ``<!-- readme_figures:<name>:start -->``
and ``<!-- readme_figures:<name>:end -->``; :func:`rewrite_readme` replaces what
lies between them, nothing else. ``tests/test_readme_figures.py`` checks that
every block equals what its function renders from the committed results file
(without measuring), so a README figure cannot drift from its results.

To add a section (the demo's Table II, timings): write one function here with
``@section("<name>")``, put its two markers in the README, run it once with
``--only <name>``, and commit the results file with the README.

Sections:

- ``demo``: ``tart demo`` at its defaults, from an empty touch cache and again with
  it warm (wall and CPU time, the load average), and the Table II it writes.
- ``latency``: a replayed budget-9 trial and its round 0 at the default model
  (``benchmarks/bench_replay_trial.py``).
- ``suite``: the main test suite's wall time (its two pytest runs, :data:`SUITE_PHASES`).
- ``power``: ``tart power --participants 4,5,6,8,10,12,15,20,30 --sims 4000``
  at the defaults (the paper's participants, 66.88 % ± 16.93 % over 32 trials,
  against Variance's 90.00 %: every test's power and type I error) and the same
  against YOTO's 80.63 % (``--robot 0.806``); the table, the prose that quotes the
  runs, ``docs/img/power.png`` (the Variance run's figure), and the mixed model's
  table from ``benchmarks/results/power-alpha.tsv`` (``benchmarks/bench_power_alpha.py``,
  not re-run here: it fits every simulated study).
- ``analyze``: ``tart analyze`` at 20 to 500 participants, with and without figures,
  and the fitted exponent (``benchmarks/bench_analyze_scaling.py``, which writes
  ``benchmarks/results/analyze-scaling.tsv``; the limits in ``docs/analysis.md`` are
  rendered from the same file).
"""

from __future__ import annotations

import argparse
import re
import shlex
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from analysis.power_settings import PowerSettings  # noqa: E402
from benchmarks._tsv import read_rows, write_rows  # noqa: E402
from protocols import atomic_write_text  # noqa: E402

README = ROOT / "README.md"
RESULTS = ROOT / "benchmarks" / "results"

SECTIONS: dict[str, Callable[[bool], str]] = {}
"""Section name → its function (measure: bool) -> the Markdown block."""


def section(name: str) -> Callable[[Callable[[bool], str]], Callable[[bool], str]]:
    """Register a README section's function under ``name`` (its markers' name)."""
    def register(fn: Callable[[bool], str]) -> Callable[[bool], str]:
        SECTIONS[name] = fn
        return fn
    return register


def markers(name: str) -> tuple[str, str]:
    """The start and end markers of a section's block in the README."""
    return (f"<!-- readme_figures:{name}:start -->", f"<!-- readme_figures:{name}:end -->")


def _span(text: str, name: str) -> tuple[int, int]:
    start, end = markers(name)
    if text.count(start) != 1 or text.count(end) != 1:
        raise SystemExit(f"README.md: section {name!r} needs its two markers once each "
                         f"({start} ... {end})")
    a = text.index(start) + len(start)
    b = text.index(end)
    if b < a:
        raise SystemExit(f"README.md: section {name!r}: the end marker comes before the start")
    return a, b


def readme_block(name: str, text: str | None = None) -> str:
    """What the README holds between a section's markers (without the blank lines round it)."""
    text = README.read_text(encoding="utf-8") if text is None else text
    a, b = _span(text, name)
    return text[a:b].strip("\n")


def rewrite_readme(name: str, block: str) -> bool:
    """Put ``block`` between the section's markers; True when the README changed."""
    text = README.read_text(encoding="utf-8")
    a, b = _span(text, name)
    new = text[:a] + "\n" + block.strip("\n") + "\n" + text[b:]
    if new == text:
        return False
    atomic_write_text(README, new)
    return True


write_tsv = write_rows
"""Write a results file whole (atomically: the old one or the new one, never half)."""


def read_tsv(path: Path) -> list[dict[str, str]]:
    """The rows of a results file (the script's own format)."""
    if not path.exists():
        raise SystemExit(f"{path.relative_to(ROOT)}: no results yet; run "
                         f"benchmarks/readme_figures.py --only {path.stem.removeprefix('readme-')}")
    return read_rows(path)


# --- power ------------------------------------------------------------------------------

POWER_SIZES = "4,5,6,8,10,12,15,20,30"
POWER_SIMS = 4000
POWER_RUNS = {"variance": [], "yoto": ["--robot", "0.806"]}
"""The runs the power section quotes: the defaults (Variance 90.00 %) and YOTO's 80.63 %; each
gives every test's power and its type I error (the robot as accurate as the participants)."""
POWER_FIELDS = ["run", "command", "humans", "humans_sd", "robot", "robot_sd", "trials",
                "alpha", "js_difference", "js_sd", "n_participants", "comparison", "test",
                "power", "mc_se", "type_i", "type_i_se", "n_sim"]
_TESTS = {("accuracy", "ttest"): "paired t", ("accuracy", "wilcoxon"): "Wilcoxon",
          ("accuracy", "mcnemar"): "McNemar (clustered)", ("accuracy", "mixed"): "mixed model"}
ALPHA_RESULTS = RESULTS / "power-alpha.tsv"
"""The mixed model's (and every test's) type I error and power at 6, 10 and 20
participants: ``benchmarks/bench_power_alpha.py`` (it fits every simulated study)."""


def _measure_power(results: Path, figure: Path) -> None:
    """Run the README's ``tart power`` commands; write their rows and the Variance figure."""
    import pandas as pd

    from tart.cli import main

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for run, extra in POWER_RUNS.items():
            argv = ["power", "--participants", POWER_SIZES, "--sims", str(POWER_SIMS), *extra]
            out = Path(tmp) / run
            if main([*argv, "--out", str(out)]) != 0:
                raise SystemExit(f"tart {' '.join(argv)} failed")
            given = {flag.removeprefix("--").replace("-", "_"): value
                     for flag, value in zip(argv[1::2], argv[2::2], strict=True)}
            settings = PowerSettings.from_options(given)  # what the command ran with
            table = pd.read_csv(out / "power.csv")
            for r in table.itertuples(index=False):
                rows.append({"run": run, "command": "tart " + " ".join(argv),
                             "humans": settings.humans, "humans_sd": settings.humans_sd,
                             "robot": settings.robot, "robot_sd": settings.robot_sd,
                             "trials": settings.trials, "alpha": settings.alpha,
                             "js_difference": settings.js_difference, "js_sd": settings.js_sd,
                             "n_participants": int(r.n_participants),
                             "comparison": r.comparison, "test": r.test,
                             "power": repr(float(r.power)), "mc_se": repr(float(r.mc_se)),
                             "type_i": repr(float(r.type_i)),
                             "type_i_se": repr(float(r.type_i_se)), "n_sim": int(r.n_sim)})
            if run == "variance":
                shutil.copyfile(out / "power.png", figure)
    rows += _measure_pooled(PowerSettings.from_options(
        {"participants": POWER_SIZES, "sims": str(POWER_SIMS)}))
    write_tsv(results, POWER_FIELDS, rows)


def _measure_pooled(settings: PowerSettings) -> list[dict]:
    """The pooled exact McNemar's rejection rate at the null, on the studies the α columns
    use (power_study's null draws: seed + 1): why it is not offered."""
    import math

    import numpy as np

    from analysis.power import pooled_mcnemar_p, simulated_studies

    s = settings
    rows = []
    for n in s.participants:
        h, r = simulated_studies(n, s.humans, s.humans, s.humans_sd, s.robot_sd, s.trials,
                                 s.sims, s.seed + 1)
        rate = float(np.mean(pooled_mcnemar_p(h, r) < s.alpha))
        se = math.sqrt(rate * (1 - rate) / s.sims)
        rows.append({"run": "pooled", "command": "analysis.power.pooled_mcnemar_p on the "
                     "null studies", "humans": s.humans, "humans_sd": s.humans_sd,
                     "robot": s.humans, "robot_sd": s.robot_sd, "trials": s.trials,
                     "alpha": s.alpha, "js_difference": s.js_difference, "js_sd": s.js_sd,
                     "n_participants": n, "comparison": "accuracy", "test": "mcnemar-pooled",
                     "power": repr(rate), "mc_se": repr(se), "type_i": repr(rate),
                     "type_i_se": repr(se), "n_sim": s.sims})
    return rows


def _first_reaching(powers: dict[int, float], target: float) -> int | None:
    """The smallest study size from which the power stays at ``target`` or above."""
    sizes = sorted(powers)
    for i, n in enumerate(sizes):
        if all(powers[m] >= target for m in sizes[i:]):
            return n
    return None


def _percent(x: float) -> str:
    return f"{100 * x:.1f} %"


def _cell(value: float, se: float) -> str:
    return f"{value:.3f} ± {se:.3f}"


def _render_power(rows: list[dict[str, str]], alpha_rows: list[dict[str, str]] | None = None
                  ) -> str:
    """The power section's block: the parameters, the tables and the prose quoting them."""
    runs: dict[str, dict[tuple[str, str], dict[int, tuple[float, float, float, float]]]] = {}
    for r in rows:
        cells = runs.setdefault(r["run"], {}).setdefault((r["comparison"], r["test"]), {})
        cells[int(r["n_participants"])] = (float(r["power"]), float(r["mc_se"]),
                                           float(r["type_i"]), float(r["type_i_se"]))
    first = next(r for r in rows if r["run"] == "variance")
    yoto_row = next(r for r in rows if r["run"] == "yoto")
    humans, sd, robot = float(first["humans"]), float(first["humans_sd"]), float(first["robot"])
    trials, alpha = int(first["trials"]), float(first["alpha"])
    js_d, js_sd = float(first["js_difference"]), float(first["js_sd"])
    paper = (" (the paper's 66.88 % ± 16.93 %, its table of final accuracies)"
             if (humans, sd, trials) == (0.669, 0.1693, 32) else "")
    variance = runs["variance"]
    tests = [("accuracy", "ttest"), ("accuracy", "wilcoxon"), ("accuracy", "mcnemar")]
    sizes = sorted(variance[tests[0]])
    names = []
    for c in tests:
        names += [_TESTS[c], "α"]
    names += [f"JS {js_d:g} (SD {js_sd:g}): t", "α", "JS: Wilcoxon", "α"]
    lines = [
        _wrap(f"For the paper's design ({trials} trials per participant; participants "
              f"{_percent(humans)} ± {_percent(sd)}{paper} vs Variance {_percent(robot)}; "
              f"α = {alpha:g}, {int(first['n_sim'])} simulated studies per size; "
              f"`{first['command']}`), each test's power and, in its α column, its type I "
              f"error (the share of studies it rejects when the robot is exactly as accurate "
              f"as the participants):"),
        "",
        "| participants | " + " | ".join(names) + " |",
        "| --- |" + " --- |" * len(names),
    ]
    for n in sizes:
        cells = []
        for c in [*tests, ("js", "ttest"), ("js", "wilcoxon")]:
            v = variance[c][n]
            cells += [_cell(v[0], v[1]), _cell(v[2], v[3])]
        lines.append(f"| {n} | " + " | ".join(cells) + " |")

    def at(run: str, test: str, n: int) -> str:
        return f"{runs[run][('accuracy', test)][n][0]:.3f}"

    def power_of(run: str, test: str) -> dict[int, float]:
        return {n: v[0] for n, v in runs[run][("accuracy", test)].items()}

    def reach(run: str, test: str) -> str:
        """'8 participants (0.753 at 6, 0.917 at 8)': where a test reaches a power of 0.8."""
        n = _first_reaching(power_of(run, test), 0.8)
        if n is None:
            return f"more than {sizes[-1]} participants ({at(run, test, sizes[-1])} at " \
                   f"{sizes[-1]})"
        if n == sizes[0]:
            return f"{n} participants ({at(run, test, n)})"
        before = sizes[sizes.index(n) - 1]
        return f"{n} participants ({at(run, test, before)} at {before}, " \
               f"{at(run, test, n)} at {n})"

    def span(test: str) -> str:
        values = sorted(v[2] for v in variance[("accuracy", test)].values())
        return f"{100 * values[0]:.1f}–{100 * values[-1]:.1f} %"

    floor = (humans * (1 - humans) / trials) ** 0.5
    spread = max(sd ** 2 - floor ** 2, 0.0) ** 0.5
    small = [n for n in sizes if n < 6]
    exact_note = (f": its power is {' and '.join(at('variance', 'wilcoxon', n) for n in small)} "
                  f"at {' and '.join(str(n) for n in small)}" if small else "")
    yoto = float(yoto_row["robot"])
    pooled_rates = sorted(float(r["type_i"]) for r in rows if r["run"] == "pooled")
    pooled = (f"{100 * pooled_rates[0]:.1f}–{100 * pooled_rates[-1]:.1f} %" if pooled_rates
              else "far more than α")
    prose = (
        f"With participants as different from one another as the paper's (an SD of "
        f"{_percent(sd)} over {trials} trials: the binomial spread of {trials} trials alone "
        f"gives {100 * floor:.1f} points, so about {100 * spread:.1f} are real differences "
        f"between people, SDs adding in squares), every test here counts a participant "
        f"once and keeps its α: with no difference the paired t-test rejects in "
        f"{span('ttest')} of the studies, Wilcoxon in {span('wilcoxon')} and McNemar for "
        f"clustered pairs in {span('mcnemar')}. Against Variance the paired t-test reaches "
        f"a power of 0.8 at {reach('variance', 'ttest')}, Wilcoxon at "
        f"{reach('variance', 'wilcoxon')} and clustered McNemar at "
        f"{reach('variance', 'mcnemar')} (conservative with few participants: its "
        f"statistic cannot exceed their number). The exact Wilcoxon test cannot reach "
        f"p < 0.05 below 6 participants (its smallest two-sided p with 4 or 5 pairs is "
        f"0.125 and 0.0625){exact_note}. The exact McNemar test on all pooled pairs is not "
        f"offered: it counts {trials} trials of one person as {trials} independent pairs, "
        f"and on the same null studies it rejected in {pooled} of them."
    )
    prose_yoto = (
        f"YOTO's smaller gap ({_percent(yoto)}, `--robot {yoto:g}`) needs "
        f"{reach('yoto', 'ttest')} with the paired t-test and {reach('yoto', 'wilcoxon')} "
        f"with Wilcoxon."
    )
    block = "\n".join(lines) + "\n\n" + _wrap(prose) + "\n\n" + _wrap(prose_yoto)
    if alpha_rows:
        block += "\n\n" + _render_alpha(alpha_rows)
    return block


def _render_alpha(rows: list[dict[str, str]]) -> str:
    """The mixed model's table: type I error (layouts alike, layouts differing) and power."""
    cell = {(r["condition"], r["test"], int(r["n_participants"])):
            (float(r["rejected"]), float(r["mc_se"])) for r in rows}
    sims = sorted({int(r["n_sim"]) for r in rows})
    sizes = sorted({int(r["n_participants"]) for r in rows})
    tests = [t for t in ("mixed", "ttest", "wilcoxon", "mcnemar")
             if any(k[1] == t for k in cell)]
    conditions = [("null", "α, layouts alike"), ("null-layouts", "α, layouts differ"),
                  ("power", "power vs 90 %")]
    header = "| participants | test | " + " | ".join(t for _, t in conditions) + " |"
    lines = [header, "| --- | --- |" + " --- |" * len(conditions)]
    for n in sizes:
        for test in tests:
            values = [_cell(*cell[(c, test, n)]) if (c, test, n) in cell else "–"
                      for c, _ in conditions]
            lines.append(f"| {n} | {_TESTS[('accuracy', test)]} | " + " | ".join(values) + " |")
    null_mixed = [cell[k][0] for k in cell if k[1] == "mixed" and k[0].startswith("null")]
    worst = max(v[0] for k, v in cell.items() if k[0].startswith("null"))
    cpu = max(int(r["cpu_s"]) for r in rows if r["condition"] == "null")
    loads = sorted(float(r[f]) for r in rows for f in ("load_before", "load_after"))
    intro = _wrap(
        f"The report's primary test, the mixed model (`stats_mixed`: trials clustered in "
        f"participants, crossed with layouts; t on participants − 1 df), fits every "
        f"simulated study, so `tart power` runs it only when asked (`--tests "
        f"mixed,ttest,wilcoxon,mcnemar`, `--workers`); `benchmarks/bench_power_alpha.py` "
        f"ran it at the issue's sizes ({', '.join(str(s) for s in sims)} studies each; "
        f"seed 34), with layouts alike and with layouts as different as the simulator's "
        f"with a similarity matrix (`--layout-sd 0.8`: the same layouts hard for "
        f"participants and robot):")
    outro = _wrap(
        f"With no difference the mixed model rejects in "
        f"{100 * min(null_mixed):.1f}–{100 * max(null_mixed):.1f} % of the studies"
        f" and no test above {100 * worst:.1f} % (the bound the suite holds them to: 6.5 %). "
        f"The null conditions took {cpu} s of CPU (load average "
        f"{loads[0]:g}–{loads[-1]:g} on 2 cores: re-run on a quiet machine for timings)."
        if null_mixed else "")
    return intro + "\n\n" + "\n".join(lines) + ("\n\n" + outro if outro else "")


def _wrap(text: str, width: int = 80) -> str:
    """Wrap prose at ``width`` without breaking inside backticks or before a ``%``."""
    words = re.findall(r"`[^`]*`\S*|\S+ %\S*|\S+", text)
    out, line = [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            out.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    out.append(line)
    return "\n".join(out)


@section("power")
def power(measure: bool = True) -> str:
    """README ``tart power`` section: the paper's design, Variance and YOTO.

    Parameters
    ----------
    measure : bool
        Run the commands (about half a minute) and write
        ``benchmarks/results/readme-power.tsv`` and ``docs/img/power.png`` first;
        otherwise render from the committed results file alone.

    Returns
    -------
    str
        The Markdown block between the README's power markers.
    """
    results = RESULTS / "readme-power.tsv"
    if measure:
        _measure_power(results, ROOT / "docs" / "img" / "power.png")
    alpha = read_tsv(ALPHA_RESULTS) if ALPHA_RESULTS.exists() else None
    return _render_power(read_tsv(results), alpha)


def _load() -> str:
    """The 1-minute load average now (the machine's other work during a measurement)."""
    import os

    return f"{os.getloadavg()[0]:.1f}"


DEMO_STEPS = {
    "design_s": r"^\[1/5\] design: .*\(([0-9.]+) s\)$",
    "similarity_s": r"^\[2/5\] fabric similarity.*\(([0-9.]+) s\)$",
    "participants_s": r"^\[3/5\] .*\(([0-9.]+) s\)$",
    "exploration_s": r"^ +their way of exploring fitted.*\(([0-9.]+) s\)$",
    "robot_s": r"^ +[0-9]+ trial\(s\) run, .*\(([0-9.]+) s\)$",
    "analysis_s": r"^ +report: .*\(([0-9.]+) s\)$",
}
"""Each step's line of ``tart demo``'s output, its seconds the group: found by what the line
says, not by its place (a step added to the demo no longer shifts the others' figures)."""


def _timed_demo(out: Path, cache: Path) -> dict[str, str]:
    """Run ``tart demo --out OUT`` in a child process; its wall and CPU seconds, and the load."""
    import os
    import resource
    import subprocess
    import time

    env = dict(os.environ, TART_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load_before = _load()
    started = time.perf_counter()
    printed = subprocess.run(
        [sys.executable, "-m", "tart", "demo", "--out", str(out), "--no-progress"],
        check=True, env=env, cwd=ROOT, stdout=subprocess.PIPE, text=True).stdout
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    steps = {name: found.group(1) for name, pattern in DEMO_STEPS.items()
             if (found := re.search(pattern, printed, flags=re.MULTILINE))}
    return {"wall_s": f"{wall:.1f}", "cpu_s": f"{cpu:.1f}",
            "load_before": load_before, "load_after": _load(), **steps}


def _timed_analyze(data: Path, out: Path, *options: str) -> str:
    """Wall seconds of ``tart analyze DATA --out OUT [options]`` in a child process."""
    import os
    import subprocess
    import time

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "tart", "analyze", str(data), "--out", str(out),
                    *options], check=True, env=env, cwd=ROOT, stdout=subprocess.DEVNULL)
    return f"{time.perf_counter() - started:.1f}"


def _measure_demo(results: Path) -> None:
    """``tart demo`` at its defaults from an empty touch cache, then again with the cache warm
    (into a fresh output folder, so every robot trial runs again); its Table II."""
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "cache"
        cold = _timed_demo(Path(tmp) / "cold", cache)
        warm = _timed_demo(Path(tmp) / "warm", cache)
        table = (Path(tmp) / "warm" / "report" / "tables" / "table2_accuracy.md").read_text(
            encoding="utf-8")
        cold_table = (Path(tmp) / "cold" / "report" / "tables" / "table2_accuracy.md").read_text(
            encoding="utf-8")
        data = Path(tmp) / "warm" / "data"
        analyze = {"analyze_s": _timed_analyze(data, Path(tmp) / "a1"),
                   "analyze_no_figures_s": _timed_analyze(data, Path(tmp) / "a2", "--no-figures"),
                   "analyze_load": _load()}
    if table != cold_table:  # the cache must never change a number
        raise SystemExit("tart demo: Table II differs between the cold and the warm run")
    rows = [dict(run="cold", **cold), dict(run="warm", **warm, **analyze)]
    lines = [line for line in table.splitlines() if line.startswith("|")]
    fields = ["run", "wall_s", "cpu_s", "load_before", "load_after", "design_s", "similarity_s",
              "participants_s", "exploration_s", "robot_s", "analysis_s", "analyze_s",
              "analyze_no_figures_s", "analyze_load", "table2"]
    for row in rows:
        row["table2"] = " // ".join(lines)
        for name in fields:
            row.setdefault(name, "")
    write_tsv(results, fields, rows)


def _render_demo(rows: list[dict[str, str]]) -> str:
    runs = {r["run"]: r for r in rows}
    cold, warm = runs["cold"], runs["warm"]
    table = cold["table2"].split(" // ")
    prose = (f"Measured by `benchmarks/readme_figures.py --only demo` on this 2-core machine: "
             f"from an empty output folder and an empty touch cache, "
             f"**{float(cold['wall_s']) / 60:.1f} minutes** wall ({cold['wall_s']} s; "
             f"{cold['cpu_s']} s of CPU; load average "
             f"{cold['load_before']} before, {cold['load_after']} after); again into a new "
             f"folder with the touch cache warm, {float(warm['wall_s']) / 60:.1f} minutes "
             f"({warm['wall_s']} s; {warm['cpu_s']} s of CPU). Its steps, cold / warm: the "
             f"fabrics' similarity {cold['similarity_s']} / {warm['similarity_s']} s, the "
             f"participants' exploration fitted {cold['exploration_s']} / "
             f"{warm['exploration_s']} s, the "
             f"robot trials {cold['robot_s']} / {warm['robot_s']} s, the analysis "
             f"{cold['analysis_s']} / {warm['analysis_s']} s. The robot trials run in 2 worker "
             f"processes (`--workers`, default: up to 2; the records are the same with 1). "
             f"`tart analyze` of the demo's records in a new process: {warm['analyze_s']} s "
             f"with figures, {warm['analyze_no_figures_s']} s with `--no-figures` (load "
             f"{warm['analyze_load']}). The demo's Table II (the same in both runs):")
    return _wrap(prose) + "\n\n" + "\n".join(table)


@section("demo")
def demo(measure: bool = True) -> str:
    """README ``tart demo`` section: its wall and CPU time, cold and warm, and its Table II.

    Parameters
    ----------
    measure : bool
        Run ``tart demo`` twice (minutes) and write ``benchmarks/results/readme-demo.tsv``
        first; otherwise render from the committed results file alone.

    Returns
    -------
    str
        The Markdown block between the README's demo markers.
    """
    results = RESULTS / "readme-demo.tsv"
    if measure:
        _measure_demo(results)
    return _render_demo(read_tsv(results))


# --- latency ----------------------------------------------------------------------------

def _measure_latency(results: Path) -> None:
    """``benchmarks/bench_replay_trial.py`` in a child process: its printed figures parsed."""
    import os
    import subprocess

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    printed = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_replay_trial.py"),
                              "--trials", "12"], check=True, env=env, cwd=ROOT,
                             stdout=subprocess.PIPE, text=True).stdout
    numbers = {
        "trial_s": r"trial wall time: median ([0-9.]+) s",
        "first_trial_s": r"the process's first trial ([0-9.]+) s",
        "round0_s": r"round 0: median ([0-9.]+) s",
        "later_s": r"rounds 1-4: median ([0-9.]+) s",
        "load": r"load average ([0-9.]+)",
        "trials": r"([0-9]+) timed trials"}
    row = {}
    for name, pattern in numbers.items():
        found = re.search(pattern, printed)
        if found is None:
            raise SystemExit(f"bench_replay_trial.py printed no {name}:\n{printed}")
        row[name] = found.group(1)
    write_tsv(results, list(numbers), [row])


@section("latency")
def latency(measure: bool = True) -> str:
    """README latency block: a replayed budget-9 trial and its rounds at the default model.

    Parameters
    ----------
    measure : bool
        Run ``benchmarks/bench_replay_trial.py`` (about half a minute) and write
        ``benchmarks/results/readme-latency.tsv`` first; otherwise render from that file.

    Returns
    -------
    str
        The Markdown block between the README's latency markers.
    """
    results = RESULTS / "readme-latency.tsv"
    if measure:
        _measure_latency(results)
    row = read_tsv(results)[0]
    return _wrap(
        f"Measured by `benchmarks/readme_figures.py --only latency` "
        f"(`benchmarks/bench_replay_trial.py`, on one torch thread as every trial runs, load "
        f"average {row['load']}): a replayed Variance trial of 9 touches at the default model "
        f"takes **{row['trial_s']} s** (median of {row['trials']} layouts; the process's first "
        f"trial {row['first_trial_s']} s), of which round 0 — the initial update and "
        f"prediction after the five initial touches — **{row['round0_s']} s** and each later "
        f"round {row['later_s']} s.")


# --- analyze ----------------------------------------------------------------------------

@section("analyze")
def analyze_scaling(measure: bool = True) -> str:
    """README ``tart analyze`` block: time, memory and report size from 20 to 500 participants.

    Parameters
    ----------
    measure : bool
        Run ``benchmarks/bench_analyze_scaling.py`` (tens of minutes: it writes the
        record sets first) and rewrite its results and docs/analysis.md's limits; otherwise
        render from ``benchmarks/results/analyze-scaling.tsv`` alone.

    Returns
    -------
    str
        The Markdown block between the README's analyze markers.
    """
    from benchmarks import bench_analyze_scaling as scaling

    if measure:
        scaling.main(["--write-docs"])
    return scaling.render_readme(read_tsv(scaling.RESULTS))


# --- suite ------------------------------------------------------------------------------

SUITE_PHASES = (("-n", "auto", "--dist", "worksteal", "-m", "not ray"), ("-m", "ray"))
"""The README's test command's two pytest runs: everything but Ray's tests on every core,
then Ray's tests alone (.ci/run says why)."""


def _measure_suite(results: Path) -> None:
    """The README's test command's pytest part (:data:`SUITE_PHASES`), each run timed."""
    import os
    import subprocess
    import time

    load_before = _load()
    # the check of this very block compares files this run rewrites: left out of the run
    own_check = ("tests/test_readme_figures.py::"
                 "test_each_readme_block_is_what_the_script_renders_from_its_results[suite]")
    walls, passed, skips = [], 0, {}
    # with Python's bytecode cache, as .ci/run and a user's machine run it
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    for phase in SUITE_PHASES:
        started = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "pytest", "-q", *phase, "-p",
                               "no:cacheprovider", "--deselect", own_check], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              env=environment)
        walls.append(time.perf_counter() - started)
        summary = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""
        if done.returncode != 0:
            failed = [line for line in done.stdout.splitlines() if line.startswith("FAILED ")]
            raise SystemExit("\n".join([*failed, f"the suite failed, so its time is not "
                                                   f"written: {summary}"]))
        found = re.search(r"([0-9]+) passed", summary)
        passed += int(found.group(1)) if found else 0
        # "-ra" lists skips as "SKIPPED [n] path:line: reason"; a module skipped at import
        # (no PsychoPy) is skipped by both runs: counted once
        for line in done.stdout.splitlines():
            skip = re.match(r"SKIPPED \[([0-9]+)\] (.*)", line)
            if skip:
                skips[skip.group(2)] = int(skip.group(1))
    from conftest import pytest_xdist_auto_num_workers

    write_tsv(results, ["wall_s", "wall_parallel_s", "wall_ray_s", "passed", "skipped",
                        "cpus", "workers", "load_before", "load_after"],
              [{"wall_s": f"{sum(walls):.0f}", "wall_parallel_s": f"{walls[0]:.0f}",
                "wall_ray_s": f"{walls[1]:.0f}", "passed": str(passed),
                "skipped": str(sum(skips.values())), "cpus": str(os.cpu_count()),
                "workers": str(pytest_xdist_auto_num_workers(None)),
                "load_before": load_before, "load_after": _load()}])


@section("suite")
def suite(measure: bool = True) -> str:
    """README suite block: the main test suite's wall time on this machine.

    Parameters
    ----------
    measure : bool
        Run the suite (minutes) and write ``benchmarks/results/readme-suite.tsv`` first
        (nothing is written when a test fails); otherwise render from that file.

    Returns
    -------
    str
        The Markdown block between the README's suite markers.
    """
    results = RESULTS / "readme-suite.tsv"
    if measure:
        _measure_suite(results)
    row = read_tsv(results)[0]
    parallel, ray = (shlex.join(["python", "-m", "pytest", "-q", *p]) for p in SUITE_PHASES)
    return _wrap(
        f"Measured by `benchmarks/readme_figures.py --only suite` on this machine "
        f"({row['cpus']} CPUs: {row['workers']} xdist workers, one of them for the tests "
        f"that wait on the simulated Franka's clock; load average "
        f"{row['load_before']} before, {row['load_after']} after): the main suite "
        f"took **{int(row['wall_s']) / 60:.1f} minutes** ({row['wall_s']} s: "
        f"{row['wall_parallel_s']} s for `{parallel}`, then "
        f"{row['wall_ray_s']} s for `{ray}`), {row['passed']} passed, "
        f"{row['skipped']} skipped.")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", choices=sorted(SECTIONS),
                        help="this section only (repeatable; default: every section)")
    parser.add_argument("--render-only", action="store_true",
                        help="rewrite the README from the committed results, measure nothing")
    args = parser.parse_args(argv)
    for name in args.only or list(SECTIONS):
        block = SECTIONS[name](not args.render_only)
        changed = rewrite_readme(name, block)
        print(f"{name}: README {'rewritten' if changed else 'unchanged'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
