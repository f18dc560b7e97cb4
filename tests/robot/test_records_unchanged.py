"""The records a tiny protocol writes are the same as before the registries, on every CPU.

Every strategy on the synthetic sensor and Variance on a replay data set, compared with
what was stored by this file's ``__main__`` under the records contract
(``tests/records_contract.py``; docs/architecture.md, "Same seed, same records"):

- the trials and touches tables (every choice, response, prediction and touch): their
  SHA-256 digests (timing columns dropped) in ``data/records_digests.json``, exact;
- the synthetic touches' images: one digest in ``data/records_renders.json``, exact
  (a renderer change changes it; checked first, so a changed image is named as such
  rather than as the learner's probabilities it moves);
- the rounds tables: stored whole in ``data/records_rounds/``; their non-float cells
  exact, the learner's floats (probabilities, variances, entropies) within
  ``ROUNDS_ATOL`` absolute, a bound measured over the CPU kernel paths by
  ``benchmarks/bench_kernel_paths.py``: CPUs of other vector instructions sum float32
  in another order, and training carries the last bit through the trial.

``.ci/run`` runs this test again with the kernels forced to another path (torch's
default ATen kernels, numpy without its dispatched targets, MKL's compatible mode), so
a table recorded on one CPU cannot be too tight for another without a failing run.
Regenerate (only when a change of results is intended, and say why in the commit)::

    python -m tests.robot.test_records_unchanged
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from tests.records_contract import float_differences, is_rounds, renders_digest

DIGESTS = Path(__file__).parent / "data" / "records_digests.json"
ROUNDS_DIR = Path(__file__).parent / "data" / "records_rounds"
RENDERS = Path(__file__).parent / "data" / "records_renders.json"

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


def text_digest(text: str) -> str:
    """SHA-256 of a table's text without its timing columns (its last newline dropped)."""
    return hashlib.sha256(text.removesuffix("\n").encode("utf-8")).hexdigest()


def table_digest(path: Path) -> str:
    """SHA-256 of a TSV with its timing columns removed (the rest of every line kept as is)."""
    return text_digest(table_without_timing(path))


def rounds_file(name: str) -> Path:
    """Where the stored copy of the rounds table ``name`` (a records path) lives."""
    return ROUNDS_DIR / name.replace("/", "__")


def table_without_timing(path: Path) -> str:
    """The TSV's text without its timing columns."""
    lines = path.read_text(encoding="utf-8").splitlines()
    header = lines[0].split("\t")
    keep = [i for i, column in enumerate(header) if column not in TIMING]
    return "\n".join("\t".join(line.split("\t")[i] for i in keep) for line in lines) + "\n"


def stored_tables() -> tuple[dict[str, str], dict[str, str]]:
    """The stored records: digests of the exact tables, texts of the rounds tables."""
    digests = json.loads(DIGESTS.read_text(encoding="utf-8"))
    rounds = {path.name: path.read_text(encoding="utf-8") for path in ROUNDS_DIR.iterdir()}
    return digests, rounds


def record_tables(folder: Path, extra_overrides: list[str] | tuple[str, ...] = ()
                  ) -> dict[str, Path]:
    """Run both protocols under ``folder``; every records table by relative path.

    ``extra_overrides`` (``--set`` strings after the tiny model's) change the learner on
    purpose, as ``benchmarks/bench_kernel_paths.py`` does to show the contract catches it."""
    from robot.execution.driver import run_protocol  # what `tart robot run` calls

    folder.mkdir(parents=True, exist_ok=True)
    write_replay_dataset(folder / "ds")
    tables = {}
    for name, text in (("synthetic", SYNTHETIC), ("replay", REPLAY)):
        path = folder / f"{name}.yaml"
        path.write_text(text, encoding="utf-8")
        out = folder / f"out-{name}"
        run_protocol(path, out, overrides=[*TINY_SET, *extra_overrides], progress=False)
        for tsv in sorted(out.rglob("*.tsv")):
            tables[f"{name}/{tsv.relative_to(out).as_posix()}"] = tsv
    return tables


def record_digests(folder: Path) -> dict[str, str]:
    """Run both protocols under ``folder``; digest of every records table by relative path."""
    return {name: table_digest(path) for name, path in record_tables(folder).items()}


@pytest.mark.recorded
def test_records_are_unchanged(tmp_path, monkeypatch):
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    expected, stored_rounds = stored_tables()
    tables = record_tables(tmp_path / "run")
    renders = json.loads(RENDERS.read_text(encoding="utf-8"))["synthetic"]
    assert renders_digest(tmp_path / "cache") == renders, (
        "the synthetic touches' images differ from the recorded ones: the renderer changed, "
        "or this CPU's XLA/oneDNN compiles it to other code (docs/architecture.md, "
        "'Same seed, same records')")
    # every table of every run (5 synthetic strategies: YOTO runs at budget 5; 1 replay) x
    # trials, touches (digested), rounds (stored)
    assert len(tables) == (5 + 1) * 3
    assert sorted(expected) == sorted(n for n in tables if not is_rounds(n))
    changed = [name for name in expected if table_digest(tables[name]) != expected[name]]
    assert changed == []
    rounds = sorted(n for n in tables if is_rounds(n))
    assert sorted(stored_rounds) == sorted(rounds_file(n).name for n in rounds)
    for name in rounds:
        got = table_without_timing(tables[name])
        assert float_differences(got, stored_rounds[rounds_file(name).name]).faults == [], name


if __name__ == "__main__":  # regenerate the stored digests (see the module docstring)
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        os.environ["TART_CACHE_DIR"] = str(Path(scratch) / "cache")
        tables = record_tables(Path(scratch) / "run")
        digests = {n: table_digest(p) for n, p in tables.items() if not is_rounds(n)}
        ROUNDS_DIR.mkdir(parents=True, exist_ok=True)
        for old in ROUNDS_DIR.iterdir():
            old.unlink()
        for name in (n for n in tables if is_rounds(n)):
            rounds_file(name).write_text(table_without_timing(tables[name]), encoding="utf-8")
        RENDERS.write_text(json.dumps({"synthetic": renders_digest(Path(scratch) / "cache")})
                           + "\n", encoding="utf-8")
    DIGESTS.parent.mkdir(exist_ok=True)
    DIGESTS.write_text(json.dumps(digests, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(f"{len(digests)} digests -> {DIGESTS}, rounds tables -> {ROUNDS_DIR}")
