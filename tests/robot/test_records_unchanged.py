"""The records a tiny protocol writes are the same, digit for digit, as before the registries.

Digests of every records table (timing columns dropped) were stored in
``data/records_digests.json`` by this file's :func:`record_digests` *before*
the sensors, arms and strategies moved to registries (issue 22): every
strategy on the synthetic sensor, Variance on a replay data set. A change
of any choice, prediction, probability or touch changes a digest.

The synthetic sensor's renders are part of what is checked: a change of the
renderer changes the synthetic digests, not the replay ones.

The trials and touches tables (every choice, prediction and touch) are digested.
The rounds tables hold the learner's probabilities, variances and entropies at
full precision, whose last digits depend on the CPU's instruction set (an AVX-512
machine wrote other last digits than the AVX2 one that recorded the digests, with
every choice the same): they are stored as tables in ``data/records_rounds/``,
re-recorded on 2026-12-24, and compared to 1e-6 relative, every other cell exactly.
Regenerate (only when a change of results is intended, and say why in the commit)::

    python -m tests.robot.test_records_unchanged
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

DIGESTS = Path(__file__).parent / "data" / "records_digests.json"
ROUNDS_DIR = Path(__file__).parent / "data" / "records_rounds"
ROUNDS_RTOL = 1e-6
"""Relative tolerance of a rounds table's numbers: far above the instruction sets' last-bit
differences, far below any change of what the learner computes."""

TIMING = {"compute_s"}
"""Columns that measure the machine, not the experiment (rounds.tsv's decision latency)."""

TINY_SET = ["model.input_size=[48, 64]", "model.rotations=2", "model.reference_copies=2",
            "model.mc_samples=3", "model.epochs_initial=1", "model.epochs_per_round=1"]

SYNTHETIC = """kind: robot-run
name: digests-synthetic
seed: 3
layouts: {random: {trials: 2}}
strategies: [variance, entropy, random, yoto, toptwo]
budgets: [6]
"""

REPLAY = """kind: robot-run
name: digests-replay
seed: 5
layouts: {random: {trials: 2}}
strategies: [variance]
budgets: [6]
sensor: {kind: replay, path: ds}
"""


def write_replay_dataset(root: Path) -> Path:
    """Four fabrics, three images each: stripes of a fabric's own period and tilt."""
    from PIL import Image

    rows, cols = np.mgrid[0:240, 0:320]
    for f, fabric in enumerate(("P1", "Q2", "R3", "S4")):
        (root / fabric).mkdir(parents=True)
        for k in range(3):
            phase = (0.04 + 0.025 * f) * (cols + 0.2 * (f + 1) * rows) + 0.9 * k
            grey = (128 + 90 * np.sin(phase)).astype(np.uint8)
            Image.fromarray(np.stack([grey, grey, grey], axis=-1)).save(
                root / fabric / f"{k:04d}.png")
    return root


def table_digest(path: Path) -> str:
    """SHA-256 of a TSV with its timing columns removed (the rest of every line kept as is)."""
    text = table_without_timing(path).removesuffix("\n")
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _is_rounds(name: str) -> bool:
    return name.endswith("_rounds.tsv")


def rounds_file(name: str) -> Path:
    """Where the stored copy of the rounds table ``name`` (a records path) lives."""
    return ROUNDS_DIR / name.replace("/", "__")


def table_without_timing(path: Path) -> str:
    """The TSV's text without its timing columns."""
    lines = path.read_text(encoding="utf-8").splitlines()
    header = lines[0].split("\t")
    keep = [i for i, column in enumerate(header) if column not in TIMING]
    return "\n".join("\t".join(line.split("\t")[i] for i in keep) for line in lines) + "\n"


def rounds_differences(got: str, expected: str) -> list[str]:
    """Cells of two rounds tables that differ: numbers beyond ROUNDS_RTOL, others at all."""
    a = [line.split("\t") for line in got.splitlines()]
    b = [line.split("\t") for line in expected.splitlines()]
    if len(a) != len(b) or a[0] != b[0]:
        return [f"{len(a)} lines, header {a[0]} != {len(b)} lines, header {b[0]}"]
    out = []
    for row, (x, y) in enumerate(zip(a[1:], b[1:], strict=True), 2):
        for column, u, v in zip(a[0], x, y, strict=True):
            try:
                same = math.isclose(float(u), float(v), rel_tol=ROUNDS_RTOL, abs_tol=1e-12)
            except ValueError:
                same = u == v
            if not same or ("." in u) != ("." in v):
                out.append(f"line {row} {column}: {u} != {v}")
    return out


def record_tables(folder: Path) -> dict[str, Path]:
    """Run both protocols under ``folder``; every records table by relative path."""
    from robot.execution.driver import run_protocol  # what `tart robot run` calls

    folder.mkdir(parents=True, exist_ok=True)
    write_replay_dataset(folder / "ds")
    tables = {}
    for name, text in (("synthetic", SYNTHETIC), ("replay", REPLAY)):
        path = folder / f"{name}.yaml"
        path.write_text(text, encoding="utf-8")
        out = folder / f"out-{name}"
        run_protocol(path, out, overrides=TINY_SET, progress=False)
        for tsv in sorted(out.rglob("*.tsv")):
            tables[f"{name}/{tsv.relative_to(out).as_posix()}"] = tsv
    return tables


def record_digests(folder: Path) -> dict[str, str]:
    """Run both protocols under ``folder``; digest of every records table by relative path."""
    return {name: table_digest(path) for name, path in record_tables(folder).items()}


def test_records_are_unchanged(tmp_path, monkeypatch):
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    expected = json.loads(DIGESTS.read_text(encoding="utf-8"))
    tables = record_tables(tmp_path / "run")
    # every table of every run (5 synthetic strategies: YOTO runs at budget 5; 1 replay) x
    # trials, touches (digested), rounds (stored)
    assert len(tables) == (5 + 1) * 3
    assert sorted(expected) == sorted(n for n in tables if not _is_rounds(n))
    changed = [name for name in expected if table_digest(tables[name]) != expected[name]]
    assert changed == []
    rounds = sorted(n for n in tables if _is_rounds(n))
    assert sorted(p.name for p in ROUNDS_DIR.iterdir()) == sorted(
        rounds_file(n).name for n in rounds)
    for name in rounds:
        got = table_without_timing(tables[name])
        assert rounds_differences(got, rounds_file(name).read_text(encoding="utf-8")) == [], name


def test_a_rounds_table_that_moved_past_the_tolerance_is_reported():
    stored = "agent\tround\tp_1\ttouched\nv1\t0\t0.30055476559345035\tn/a\n"
    assert rounds_differences(stored.replace("0.30055476559345035", "0.3005547655934510"),
                              stored) == []  # the last digits of another instruction set
    assert rounds_differences(stored.replace("0.30055476559345035", "0.3005551"), stored) == [
        "line 2 p_1: 0.3005551 != 0.30055476559345035"]
    assert rounds_differences(stored.replace("n/a", "3"), stored) == ["line 2 touched: 3 != n/a"]
    assert rounds_differences(stored + "v1\t1\t0.5\t2\n", stored)[0].startswith("3 lines")


if __name__ == "__main__":  # regenerate the stored digests (see the module docstring)
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        os.environ["TART_CACHE_DIR"] = str(Path(scratch) / "cache")
        tables = record_tables(Path(scratch) / "run")
        digests = {n: table_digest(p) for n, p in tables.items() if not _is_rounds(n)}
        ROUNDS_DIR.mkdir(parents=True, exist_ok=True)
        for old in ROUNDS_DIR.iterdir():
            old.unlink()
        for name in (n for n in tables if _is_rounds(n)):
            rounds_file(name).write_text(table_without_timing(tables[name]), encoding="utf-8")
    DIGESTS.parent.mkdir(exist_ok=True)
    DIGESTS.write_text(json.dumps(digests, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(f"{len(digests)} digests -> {DIGESTS}, rounds tables -> {ROUNDS_DIR}")
