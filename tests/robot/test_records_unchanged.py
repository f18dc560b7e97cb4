"""The records a tiny protocol writes are the same, digit for digit, as before the registries.

Digests of every records table (timing columns dropped) were stored in
``data/records_digests.json`` by this file's :func:`record_digests` *before*
the sensors, arms and strategies moved to registries (issue 22): every
strategy on the synthetic sensor, Variance on a replay data set. A change
of any choice, prediction, probability or touch changes a digest.

The synthetic sensor's renders are part of what is checked: a change of the
renderer changes the synthetic digests, not the replay ones. Regenerate (only
when a change of results is intended, and say why in the commit)::

    python -m tests.robot.test_records_unchanged
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

DIGESTS = Path(__file__).parent / "data" / "records_digests.json"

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
    lines = path.read_text(encoding="utf-8").splitlines()
    header = lines[0].split("\t")
    keep = [i for i, name in enumerate(header) if name not in TIMING]
    text = "\n".join("\t".join(line.split("\t")[i] for i in keep) for line in lines)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def record_digests(folder: Path) -> dict[str, str]:
    """Run both protocols under ``folder``; digest of every records table by relative path."""
    from robot.execution.driver import run_protocol  # what `tart robot run` calls

    folder.mkdir(parents=True, exist_ok=True)
    write_replay_dataset(folder / "ds")
    digests = {}
    for name, text in (("synthetic", SYNTHETIC), ("replay", REPLAY)):
        path = folder / f"{name}.yaml"
        path.write_text(text, encoding="utf-8")
        out = folder / f"out-{name}"
        run_protocol(path, out, overrides=TINY_SET, progress=False)
        for tsv in sorted(out.rglob("*.tsv")):
            digests[f"{name}/{tsv.relative_to(out).as_posix()}"] = table_digest(tsv)
    return digests


def test_records_are_unchanged(tmp_path, monkeypatch):
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path / "cache"))
    expected = json.loads(DIGESTS.read_text(encoding="utf-8"))
    got = record_digests(tmp_path / "run")
    # every table of every run (5 synthetic strategies: YOTO runs at budget 5; 1 replay) x
    # trials, touches, rounds
    assert len(expected) == (5 + 1) * 3
    assert sorted(got) == sorted(expected)
    changed = [name for name in expected if got[name] != expected[name]]
    assert changed == []


if __name__ == "__main__":  # regenerate the stored digests (see the module docstring)
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        os.environ["TART_CACHE_DIR"] = str(Path(scratch) / "cache")
        digests = record_digests(Path(scratch) / "run")
    DIGESTS.parent.mkdir(exist_ok=True)
    DIGESTS.write_text(json.dumps(digests, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    print(f"{len(digests)} digests -> {DIGESTS}")
