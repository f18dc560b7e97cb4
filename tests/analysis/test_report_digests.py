"""``tart analyze`` writes the same tables as before the reorganisation (issue 22), byte for byte.

``data/report_digests.json`` holds the SHA-256 of every table file (CSV, Markdown,
LaTeX under the report's ``tables/``) that ``tart analyze --no-figures`` wrote, for
a few record sets and options, recorded with the code as it was *before*
``analysis/`` was split into a report package, a groups module and records-driven
orders (commit 5f5a6ec). Figures are left out (their pixels depend on the
matplotlib build, and their colours now follow the records' order) and so is
``report.html`` (it names the data folder, and its notes changed on purpose: the
``--simulated`` note is no longer lost). No table has a timing column.

The record sets:

``demo``
    ``data/demo-small``: the records ``tart demo --participants 2 --trials 4``
    wrote (2 simulated participants, Variance, Random and YOTO matched to them).
``synthetic``
    :func:`analysis.synthetic.write_synthetic_records` (3 participants, 4
    strategies, a 2-configuration sweep) plus ``data/classify`` (a supervised
    experiment record with a model no list names). The synthetic TSVs themselves
    are digested too, so the generator is checked as well.
``mixed``
    both in one folder: humans and simulated participants side by side.

Recompute after a deliberate change of a table with::

    python tests/analysis/test_report_digests.py --write
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.recorded  # compared with numbers stored on one machine

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
DIGESTS = DATA / "report_digests.json"

CASES: dict[str, tuple[str, list[str]]] = {
    "demo": ("demo", []),
    "synthetic": ("synthetic", []),
    "mixed": ("mixed", []),
    "mixed-simulated-exclude": ("mixed", ["--simulated", "exclude"]),
    "mixed-simulated-only": ("mixed", ["--simulated", "only"]),
    "mixed-options": ("mixed", ["--tie-rule", "any", "--touches", "live", "--js-include-yoto",
                                "--configuration", "noDA"]),
}


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def build_sets(root: Path) -> dict[str, Path]:
    """Lay out the record sets under ``root``; return the data folder of each."""
    from analysis.synthetic import write_synthetic_records

    demo = root / "demo"
    shutil.copytree(DATA / "demo-small", demo)
    synthetic = root / "synthetic" / "data"
    write_synthetic_records(synthetic, participants=3, rounds=4, seeds=2,
                            configurations=("DA", "noDA"), n_fabrics=4, seed=3)
    shutil.copytree(DATA / "classify", synthetic / "robot" / "classify")
    mixed = root / "mixed"
    shutil.copytree(demo, mixed)
    shutil.copytree(synthetic, mixed / "data", dirs_exist_ok=True)
    return {"demo": demo / "data", "synthetic": synthetic, "mixed": mixed / "data"}


def compute(root: Path) -> dict[str, dict[str, str]]:
    """Digests of the synthetic records and of every case's tables."""
    from tart.cli import main

    sets = build_sets(root)
    out: dict[str, dict[str, str]] = {"synthetic-records": {
        p.relative_to(sets["synthetic"]).as_posix(): _sha(p)
        for p in sorted(sets["synthetic"].rglob("*.tsv")) if "classify" not in p.parts}}
    for case, (data, options) in CASES.items():
        report = root / "reports" / case
        assert main(["analyze", str(sets[data]), "--out", str(report), "--no-figures",
                     *options]) == 0
        out[case] = {p.name: _sha(p) for p in sorted((report / "tables").iterdir())}
    return out


@pytest.fixture(scope="module")
def digests(tmp_path_factory) -> dict[str, dict[str, str]]:
    return compute(tmp_path_factory.mktemp("digests"))


def test_synthetic_records_unchanged(digests):
    expected = json.loads(DIGESTS.read_text(encoding="utf-8"))["synthetic-records"]
    assert digests["synthetic-records"] == expected


@pytest.mark.parametrize("case", list(CASES))
def test_tables_unchanged(digests, case):
    expected = json.loads(DIGESTS.read_text(encoding="utf-8"))[case]
    got = digests[case]
    assert sorted(got) == sorted(expected)  # the same tables, none lost or added
    differing = [name for name in expected if got[name] != expected[name]]
    assert differing == []


if __name__ == "__main__":  # python tests/analysis/test_report_digests.py --write
    import tempfile

    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/analysis/test_report_digests.py --write")
    with tempfile.TemporaryDirectory() as tmp:
        result = compute(Path(tmp))
    DIGESTS.write_text(json.dumps(result, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {DIGESTS}: {sum(len(v) for v in result.values())} digests")
