"""Helpers of the hostile-file tests (``tests/*/test_hostile_files.py``).

:func:`run_bounded` runs ``tart`` in a child process whose address space and wall time are
capped, so a guard that fails shows as a failed test (a ``MemoryError`` traceback, or the
timeout) rather than a machine that swaps or a suite that never ends. The caps are far
above what a refusal needs (it reads a few kB) and far below what the hostile files would
take unguarded (gigabytes, hours).
"""

from __future__ import annotations

import hashlib
import os
import resource
import subprocess
import sys
from pathlib import Path

MEMORY_BYTES = 3 * 2**30
"""Address space of the child: torch, pandas and openpyxl import in well under this."""

TIMEOUT_S = 180
"""Wall time of the child (a refusal takes a few seconds, most of it imports)."""

REPO = Path(__file__).resolve().parents[1]


def _cap_memory() -> None:  # runs in the child, before exec
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))


def run_bounded(args: list[str], cwd: Path) -> tuple[int, list[str]]:
    """``tart ARGS`` in ``cwd``, capped; returns the exit status and stderr's lines."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run([sys.executable, "-m", "tart", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT_S,
                          preexec_fn=_cap_memory, check=False)
    return done.returncode, done.stderr.strip().splitlines()


def tree_digest(root: Path) -> str:
    """One digest of every path and file's bytes under ``root`` (``""`` if it is absent)."""
    if not root.exists():
        return ""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        digest.update(str(path.relative_to(root)).encode() + b"\0")
        if path.is_file():
            digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def billion_laughs_entities(levels: int = 9) -> str:
    """An XML DTD of ``levels`` entities, each ten of the one before (10^levels "lol"s)."""
    parts = ['<!ENTITY lol0 "lol">']
    parts += [f'<!ENTITY lol{i + 1} "{f"&lol{i};" * 10}">' for i in range(levels)]
    return f"<!DOCTYPE lolz [{''.join(parts)}]>"


def billion_laughs_yaml(levels: int = 9) -> str:
    """YAML anchors, each a list of ten aliases of the one before (10^levels items)."""
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    lines += [f"a{i + 1}: &a{i + 1} [{', '.join([f'*a{i}'] * 10)}]" for i in range(levels)]
    return "\n".join(lines) + "\n"
