"""The table "Files from outside" of docs/architecture.md: every test a row names exists, and
every limit it quotes is the one the code enforces."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "architecture.md"


def table_rows() -> list[list[str]]:
    lines = DOC.read_text(encoding="utf-8").split("## Files from outside", 1)[1].splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| input |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split(" | ")])
    return rows


def named_tests(cell: str) -> list[tuple[str, str]]:
    """``(file, test)`` of each ``path::name`` or ``::name`` (the file before it) in a cell."""
    found, current = [], None
    for ref in re.findall(r"`([^`]*::[^`]+)`", cell):
        path, name = ref.split("::", 1)
        current = path or current
        found.append((current, name))
    return found


def functions(path: str) -> set[str]:
    tree = ast.parse((ROOT / path).read_text(encoding="utf-8"))
    return {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef)}


def test_every_row_names_a_test_that_exists():
    rows = table_rows()
    assert len(rows) >= 12
    for row in rows:
        assert len(row) == 5, row[0]
        tests = named_tests(row[4])
        assert tests, f"row {row[0]!r} names no test"
        for path, name in tests:
            assert (ROOT / path).is_file(), path
            assert name in functions(path), f"{path}::{name}"


def row(start: str) -> str:
    return " | ".join(next(r for r in table_rows() if r[0].startswith(start)))


def mib(value: int) -> str:
    return f"{value // 2**20} MiB"


@pytest.mark.parametrize("start", ["protocol, sweep", "policy `.zip`", "replay data set",
                                   "BORIS XLSX", "BORIS TSV", "ELAN", "confusion", "record TSVs"])
def test_the_limits_quoted_are_the_codes(start):
    from protocols import tsv
    from protocols.safe_yaml import MAX_YAML_BYTES, MAX_YAML_DEPTH, MAX_YAML_NODES
    from robot.sensors.replay import MAX_IMAGE_PIXELS
    from study.coding.cells import MAX_TEXT_BYTES, MAX_WORKBOOK_BYTES
    from study.coding.elan import MAX_EAF_BYTES
    from study.fabric_selection import MAX_TABLE_BYTES

    quoted = {
        "protocol, sweep": [f"at most {mib(MAX_YAML_BYTES)} read", f"{MAX_YAML_NODES:,} nodes",
                            f"{MAX_YAML_DEPTH} levels"],
        "replay data set": [f"at most {MAX_IMAGE_PIXELS / 1e6:.1f} Mpx"],
        "BORIS XLSX": [f"at most {mib(MAX_WORKBOOK_BYTES)} unpacked"],
        "BORIS TSV": [f"at most {mib(MAX_TEXT_BYTES)}"],
        "ELAN": [f"at most {mib(MAX_EAF_BYTES)}"],
        "confusion": [f"at most {mib(MAX_TABLE_BYTES)}"],
        "record TSVs": [f"at most {mib(tsv.MAX_SIDECAR_BYTES)}"],
    }
    if start == "policy `.zip`":
        from robot.strategies.policy_file import MAX_MEMBER_BYTES

        quoted[start] = [f"`data` at most {mib(MAX_MEMBER_BYTES['data'])}",
                         f"`policy.pth` {mib(MAX_MEMBER_BYTES['policy.pth'])}"]
    text = row(start)
    for figure in quoted[start]:
        assert figure in text, (start, figure)
