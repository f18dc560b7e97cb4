"""What "same seed, same records" promises on every machine, and what it lets differ.

The contract (docs/architecture.md, "Same seed, same records"):

- **Exact on every CPU**: every choice and every record that is not a learner's float —
  the trials tables (layout, response, correct, touches), the touches tables (object,
  onset, duration) and, in the rounds tables, the columns that are not floats
  (``agent``, ``trial``, ``round``, ``n_touches``, ``touched``, ``prediction``,
  ``correct``). These are compared as SHA-256 digests or cell for cell.
- **Within :data:`ROUNDS_ATOL` on every CPU**: the learner's floating-point outputs
  (``p_1..p_4``, ``var_1..var_4``, ``entropy``). Torch, oneDNN, MKL, numpy and XLA pick
  their kernels by the CPU's vector instructions (AVX-512, AVX2, SSE), and a kernel
  of other width sums in another order: the last bit of a float32 differs, and training
  carries it through every epoch of a trial. The bound was set from
  ``benchmarks/bench_kernel_paths.py`` (``benchmarks/results/kernel-paths.tsv``): the
  tiny protocols under every kernel path that can be forced on an AVX-512 CPU
  (AVX-512, AVX2 and baseline kernels of each library, and all at their lowest at
  once), the largest difference seen, times a margin; it is still far below what a
  real change of the learner moves (one more epoch, another dropout rate, another seed:
  the same file's last rows). ``tests/test_records_contract.py`` keeps the bound
  between the two.

All these numbers are probabilities or their variances and entropies, bounded and of
order one, so the bound is absolute: a relative one would call a variance of 2e-9
against 2.1e-9 a change.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

ROUNDS_ATOL = 2e-5
"""Absolute tolerance of a rounds table's float cells (see the module docstring)."""

FLOAT_COLUMNS = ("p_1", "p_2", "p_3", "p_4", "var_1", "var_2", "var_3", "var_4", "entropy")
"""The learner's floating-point outputs in a rounds table: the only cells the bound applies to."""


def renders_digest(cache: Path) -> str:
    """One SHA-256 of the synthetic touches rendered into the touch cache ``cache``.

    Order-free (the digest of the sorted digests of the ``.npy`` files), so it names the
    set of images, not the cache's file names, which hash the library versions."""
    files = sorted(hashlib.sha256(path.read_bytes()).hexdigest() for path in cache.rglob("*.npy"))
    return hashlib.sha256("\n".join(files).encode()).hexdigest()


def is_rounds(name: str) -> bool:
    """Whether a records path names a rounds table."""
    return name.endswith("_rounds.tsv")


@dataclass
class FloatReport:
    """How two rounds tables differ: their structure, and their float cells."""

    structure_equal: bool = True
    cells: int = 0
    differing: int = 0
    max_abs: float = 0.0
    faults: list[str] = field(default_factory=list)


def float_differences(got: str, expected: str, atol: float = ROUNDS_ATOL) -> FloatReport:
    """Compare two rounds tables' texts under the contract.

    Every line, column and non-float cell must be equal; a float cell may differ by
    ``atol``. ``faults`` lists each cell outside the contract as ``line L column: got !=
    expected``.

    Examples
    --------
    >>> a = "agent\\tp_1\\ttouched\\nv1\\t0.30055476559345035\\tn/a\\n"
    >>> float_differences(a.replace("0.30055476559345035", "0.3005542630731364"), a).faults
    []
    >>> float_differences(a.replace("0.30055476559345035", "0.3007"), a).faults
    ['line 2 p_1: 0.3007 != 0.30055476559345035']
    """
    a = [line.split("\t") for line in got.splitlines()]
    b = [line.split("\t") for line in expected.splitlines()]
    report = FloatReport()
    if len(a) != len(b) or a[0] != b[0]:
        report.structure_equal = False
        report.faults.append(f"{len(a)} lines, header {a[0]} != {len(b)} lines, header {b[0]}")
        return report
    for row, (x, y) in enumerate(zip(a[1:], b[1:], strict=True), 2):
        for column, u, v in zip(a[0], x, y, strict=True):
            if column in FLOAT_COLUMNS and u != "n/a" and v != "n/a":
                difference = abs(float(u) - float(v))
                report.cells += 1
                report.differing += u != v
                report.max_abs = max(report.max_abs, difference)
                if not math.isfinite(difference) or difference > atol:
                    report.faults.append(f"line {row} {column}: {u} != {v}")
            elif u != v:
                report.structure_equal = False
                report.faults.append(f"line {row} {column}: {u} != {v}")
    return report


def baseline_kernels() -> dict[str, str]:
    """The environment that moves torch, MKL and numpy off this CPU's widest kernels.

    What ``.ci/run`` runs the ``recorded`` tests under, a second instruction-set path:
    torch's default (non-vectorised) ATen kernels, MKL's conditional-numerical-
    reproducibility mode, numpy without every dispatched target (AVX2/FMA3 and AVX-512:
    its x86-64-v2 baseline only), and oneDNN and XLA capped at AVX2. Measured by
    ``benchmarks/bench_kernel_paths.py``: each of the first three changes the learner's
    floats (every rounds cell), and the renders stay the same; oneDNN at SSE4.1 would
    change the renders too, which the contract does not cover.
    """
    from numpy._core._multiarray_umath import __cpu_dispatch__

    return {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE",
            "NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__),
            "DNNL_MAX_CPU_ISA": "AVX2", "XLA_FLAGS": "--xla_cpu_max_isa=AVX2"}


def kernels_in_effect() -> list[str]:
    """Faults of the baseline path in this process: settings the libraries did not take."""
    import torch
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    faults = []
    if torch.backends.cpu.get_cpu_capability() != "DEFAULT":
        faults.append(f"torch runs {torch.backends.cpu.get_cpu_capability()} kernels, not DEFAULT")
    left = [name for name in __cpu_dispatch__ if __cpu_features__.get(name)]
    if left:
        faults.append(f"numpy still dispatches to {', '.join(left)}")
    return faults


def main(argv: list[str]) -> int:
    """``python -m tests.records_contract PYTEST-ARGS``: pytest on the baseline kernel path.

    Sets :func:`baseline_kernels`, checks in a fresh process that torch and numpy took
    them (exit 1 naming what did not), then runs ``python -m pytest PYTEST-ARGS``.
    """
    import os
    import subprocess
    import sys

    env = {**os.environ, **baseline_kernels()}
    check = subprocess.run(
        [sys.executable, "-c", "import sys; from tests.records_contract import kernels_in_effect;"
         " faults = kernels_in_effect(); print('; '.join(faults) or 'baseline kernels in "
         "effect'); sys.exit(1 if faults else 0)"], env=env)
    if check.returncode:
        return 1
    return subprocess.run([sys.executable, "-m", "pytest", *argv], env=env).returncode


if __name__ == "__main__":
    import sys

    raise SystemExit(main(sys.argv[1:]))
