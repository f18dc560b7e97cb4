"""How far the learner's floats move between CPU kernel paths, and how far a real change moves them.

The records contract (``tests/records_contract.py``) lets the learner's floating-point
outputs (the rounds tables' probabilities, variances and entropies) differ between
machines by a bound, and every choice and touch not at all. This benchmark measures
what the bound must cover and what it must still catch. It runs the tiny protocols of
``tests/robot/test_records_unchanged.py`` in a fresh process under each kernel path it
can force on this CPU (torch's ATen capability, oneDNN's ISA, MKL's instructions,
numpy's dispatch targets, XLA's ISA, and all at their lowest at once), checks in each
child that the setting took effect, and compares every rounds table with the stored
ones: the largest absolute difference of any float cell, and whether every choice,
prediction and touch is equal. Then it runs the same protocols with deliberate changes
of the learner (one more epoch, another dropout rate, another seed) and reports the
largest difference each makes, which the bound must stay far below.

Run from the repository root (about 12 s a path on this 2-core machine)::

    PYTHONPATH=. python benchmarks/bench_kernel_paths.py            # measure, write results
    PYTHONPATH=. python benchmarks/bench_kernel_paths.py --only native,baseline

It writes ``benchmarks/results/kernel-paths.tsv``, one row per path or change, with
the CPU it ran on.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks._tsv import read_rows, write_rows  # noqa: E402
from protocols import atomic_write_text  # noqa: E402
from tests.records_contract import (  # noqa: E402
    ROUNDS_ATOL,
    baseline_kernels,
    float_differences,
    is_rounds,
    renders_digest,
)

RESULTS = ROOT / "benchmarks" / "results" / "kernel-paths.tsv"
FIELDS = ["case", "kind", "environment", "took_effect", "choices_equal", "cells_compared",
          "cells_differing", "max_abs_difference", "max_abs_replay", "over_bound", "cpu", "isa"]


def numpy_dispatch_targets() -> str:
    """numpy's runtime-dispatched CPU targets (what NPY_DISABLE_CPU_FEATURES may turn off)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__

    return " ".join(__cpu_dispatch__)


def kernel_paths() -> dict[str, dict[str, str]]:
    """Each kernel path this CPU can be forced onto, as the environment that forces it."""
    lowest = {"ATEN_CPU_CAPABILITY": "default", "DNNL_MAX_CPU_ISA": "SSE41",
              "MKL_ENABLE_INSTRUCTIONS": "SSE4_2", "MKL_CBWR": "COMPATIBLE",
              "NPY_DISABLE_CPU_FEATURES": numpy_dispatch_targets(),
              "XLA_FLAGS": "--xla_cpu_max_isa=SSE4_2"}
    return {
        "native": {},
        "torch-avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
        "torch-default": {"ATEN_CPU_CAPABILITY": "default"},
        "onednn-avx2": {"DNNL_MAX_CPU_ISA": "AVX2"},
        "onednn-sse41": {"DNNL_MAX_CPU_ISA": "SSE41"},
        "mkl-avx2": {"MKL_ENABLE_INSTRUCTIONS": "AVX2"},
        "mkl-compatible": {"MKL_CBWR": "COMPATIBLE"},
        "numpy-baseline": {"NPY_DISABLE_CPU_FEATURES": numpy_dispatch_targets()},
        "xla-avx2": {"XLA_FLAGS": "--xla_cpu_max_isa=AVX2"},
        "avx2-everywhere": {"ATEN_CPU_CAPABILITY": "avx2", "DNNL_MAX_CPU_ISA": "AVX2",
                            "MKL_ENABLE_INSTRUCTIONS": "AVX2",
                            "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
                            "XLA_FLAGS": "--xla_cpu_max_isa=AVX2"},
        "baseline": lowest,
        "ci-second-path": baseline_kernels(),
    }


LEARNER_CHANGES = {
    "one more epoch a round": ["model.epochs_per_round=2"],
    "dropout 0.3 instead of 0.25": ["model.dropout=0.3"],
    "another run seed": ["seed=4"],
    "head learning rate 1 % higher": ["model.head_lr=0.0101"],
}
"""Real changes of what the learner computes: the bound must stay far below what they move."""


def _evidence() -> dict[str, str]:
    """What this process's kernels are, read back from each library."""
    import torch
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    isa = "?"
    probe = subprocess.run(
        [sys.executable, "-c", "import torch; torch.nn.functional.conv2d("
         "torch.zeros(2, 3, 48, 64), torch.zeros(8, 3, 3, 3))"],
        env={**os.environ, "ONEDNN_VERBOSE": "1"}, capture_output=True, text=True, check=True)
    for line in (probe.stdout + probe.stderr).splitlines():
        if ",info,cpu,isa:" in line:
            isa = line.split("isa:", 1)[1]
    off = [name for name in __cpu_dispatch__ if not __cpu_features__.get(name)]
    return {"torch": torch.backends.cpu.get_cpu_capability(), "onednn": isa,
            "numpy_off": " ".join(off) or "none"}


def child(out: Path, overrides: list[str]) -> None:
    """Run the two tiny protocols here; write their tables and this process's evidence."""
    from tests.robot.test_records_unchanged import record_tables, table_without_timing

    os.environ["TART_CACHE_DIR"] = str(out / "cache")  # every path renders its own touches
    tables = record_tables(out / "run", extra_overrides=overrides)
    texts = {name: table_without_timing(path) for name, path in tables.items()}
    (out / "tables.json").write_text(json.dumps(texts), encoding="utf-8")
    evidence = {**_evidence(), "renders": renders_digest(out / "cache")}
    (out / "evidence.json").write_text(json.dumps(evidence), encoding="utf-8")


def run_case(environment: dict[str, str], overrides: list[str]) -> tuple[dict, dict]:
    """The tables and evidence of one child process run under ``environment``."""
    with tempfile.TemporaryDirectory() as scratch:
        env = {**os.environ, **environment, "PYTHONPATH": str(ROOT)}
        subprocess.run([sys.executable, __file__, "--child", scratch, *overrides],
                       env=env, check=True, cwd=ROOT)
        folder = Path(scratch)
        return (json.loads((folder / "tables.json").read_text(encoding="utf-8")),
                json.loads((folder / "evidence.json").read_text(encoding="utf-8")))


def took_effect(environment: dict[str, str], evidence: dict[str, str], native: dict) -> str:
    """Which of the settings changed what the libraries report (or could not be read)."""
    said = []
    if "ATEN_CPU_CAPABILITY" in environment:
        said.append(f"torch {evidence['torch']}")
    if "DNNL_MAX_CPU_ISA" in environment:
        said.append(f"oneDNN {evidence['onednn']}")
    if "NPY_DISABLE_CPU_FEATURES" in environment:
        said.append(f"numpy off: {evidence['numpy_off']}")
    if "MKL_ENABLE_INSTRUCTIONS" in environment or "MKL_CBWR" in environment:
        said.append("MKL: not readable (judged by its results)")
    if "XLA_FLAGS" in environment:
        said.append("XLA: not readable (judged by the renders)")
    said.append("renders " + ("equal" if evidence["renders"] == native["renders"] else "differ"))
    return "; ".join(said) or f"native: torch {native['torch']}, oneDNN {native['onednn']}"


def compare(got: dict[str, str], digests: dict[str, str], rounds: dict[str, str]) -> dict:
    """Choices equal? How many float cells differ from the stored tables, by how much at most?"""
    from tests.robot.test_records_unchanged import rounds_file, text_digest

    exact = sorted(n for n in got if not is_rounds(n)) == sorted(digests) and all(
        text_digest(got[name]) == digests[name] for name in digests)
    compared = differing = 0
    largest = {"synthetic": 0.0, "replay": 0.0}
    # another run seed renames the agents: tables are paired in the order of their names
    stored_names = sorted(rounds)
    for index, name in enumerate(sorted(n for n in got if is_rounds(n))):
        report = float_differences(got[name], rounds.get(rounds_file(name).name)
                                   or rounds[stored_names[index]])
        exact &= report.structure_equal
        compared += report.cells
        differing += report.differing
        sensor = name.split("/", 1)[0]
        largest[sensor] = max(largest[sensor], report.max_abs)
    worst = max(largest.values())
    return {"choices_equal": exact, "cells_compared": compared, "cells_differing": differing,
            "max_abs_difference": f"{worst:.3g}",
            "max_abs_replay": f"{largest['replay']:.3g}", "over_bound": worst > ROUNDS_ATOL}


DOC = ROOT / "docs" / "architecture.md"
START, END = "<!-- kernel_paths:start -->", "<!-- kernel_paths:end -->"


def render_table(rows: list[dict[str, str]]) -> str:
    """The docs' table of the results: one line per kernel path or learner change."""
    lines = ["| case | environment | took effect | choices and touches equal | float cells "
             "differing | largest difference (replay only) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        environment = row["environment"].replace("|", "\\|")
        lines.append(f"| {row['case']} | `{environment}` | {row['took_effect']} | "
                     f"{'yes' if str(row['choices_equal']) == 'True' else 'no'} | "
                     f"{row['cells_differing']} of {row['cells_compared']} | "
                     f"{row['max_abs_difference']} ({row['max_abs_replay']}) |")
    cpus = sorted({f"{row['cpu']} ({row['isa']})" for row in rows})
    return "\n".join(lines) + f"\n\nMeasured on {', '.join(cpus)}; bound {ROUNDS_ATOL:g}.\n"


def rewrite_doc(rows: list[dict[str, str]], doc: Path = DOC) -> None:
    """Put the rendered table between the doc's markers (nothing else changes)."""
    text = doc.read_text(encoding="utf-8")
    head, rest = text.split(START, 1)
    _, tail = rest.split(END, 1)
    atomic_write_text(doc, f"{head}{START}\n{render_table(rows)}{END}{tail}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--only", help="comma-separated cases (paths or changes) to run")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--render-only", action="store_true",
                        help="rewrite the docs' table from the results file, measure nothing")
    args, rest = parser.parse_known_args(argv)
    if args.child:
        child(args.child, rest)
        return 0
    if args.render_only:
        rewrite_doc(read_rows(args.out))
        return 0
    from tests.robot.test_records_unchanged import stored_tables

    digests, rounds = stored_tables()
    cases = [(name, "kernel path", env, []) for name, env in kernel_paths().items()]
    cases += [(name, "learner change", {}, sets) for name, sets in LEARNER_CHANGES.items()]
    if args.only:  # the native path always runs first: the others' renders are compared to it
        wanted = set(args.only.split(",")) | {"native"}
        cases = [case for case in cases if case[0] in wanted]
    cpu = platform.processor() or platform.machine()
    with open("/proc/cpuinfo", encoding="utf-8") as handle:
        for line in handle:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    rows = []
    native_evidence = None
    for name, kind, environment, overrides in cases:
        tables, evidence = run_case(environment, overrides)
        native_evidence = native_evidence or evidence
        row = {"case": name, "kind": kind,
               "environment": " ".join(f"{k}={v}" for k, v in environment.items())
               or " ".join(overrides) or "(none)",
               "took_effect": took_effect(environment, evidence, native_evidence),
               **compare(tables, digests, rounds), "cpu": cpu, "isa": native_evidence["torch"]}
        rows.append(row)
        print(f"{name:32s} choices equal {row['choices_equal']!s:5s} "
              f"{row['cells_differing']:>4}/{row['cells_compared']} cells differ, "
              f"max |d| {row['max_abs_difference']:>9s} (replay {row['max_abs_replay']:>9s})  "
              f"[{row['took_effect']}]", flush=True)
    write_rows(args.out, FIELDS, rows)
    if args.out == RESULTS and not args.only:
        rewrite_doc(rows)
    print(f"-> {args.out} (bound {ROUNDS_ATOL:g}; load average {os.getloadavg()[0]:.1f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
