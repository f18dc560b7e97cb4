"""The BIDS validator (npm ``bids-validator``, the version OpenNeuro's uploads ran) for tests.

``.ci/run`` installs it into ``.bids-validator/`` of the checkout::

    npm install --prefix .bids-validator bids-validator@1.15.0

It is looked for there, then at ``$TART_BIDS_VALIDATOR`` (the executable), then on the
``PATH``. Only the standard library is used, so the GUI tests' environment (PsychoPy,
no suite dependencies) can use it too.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VERSION = "1.15.0"
INSTALL = f"npm install --prefix .bids-validator bids-validator@{VERSION}"
MISSING = (f"bids-validator is not installed (.ci/run installs it where node and npm are: "
           f"{INSTALL})")


def find_validator() -> str | None:
    """The ``bids-validator`` executable, or None."""
    for candidate in (ROOT / ".bids-validator" / "node_modules" / ".bin" / "bids-validator",
                      os.environ.get("TART_BIDS_VALIDATOR")):
        if candidate and Path(candidate).is_file():
            return str(candidate)
    return shutil.which("bids-validator")


def validate(folder: str | Path, validator: str | None = None) -> dict:
    """The validator's JSON report on ``folder`` (its ``issues`` and ``summary``)."""
    validator = validator or find_validator()
    if validator is None:
        raise FileNotFoundError(MISSING)
    done = subprocess.run([validator, str(folder), "--json"], capture_output=True, text=True,
                          timeout=300, check=False)
    try:  # the exit status is 1 with errors; the report is on stdout either way
        return json.loads(done.stdout)
    except json.JSONDecodeError:
        raise RuntimeError(f"bids-validator gave no JSON report on {folder} (exit "
                           f"{done.returncode}): {done.stderr.strip()[-500:]}") from None


def issue_summary(report: dict) -> dict[str, Counter]:
    """``{"errors": Counter(key -> files), "warnings": ...}``: what the validator found."""
    out = {}
    for severity in ("errors", "warnings"):
        out[severity] = Counter({issue["key"]: max(1, len(issue.get("files") or []))
                                 for issue in report["issues"][severity]})
    return out


def describe(report: dict) -> str:
    """The issues, one line each with an example file and its evidence, for a failing test."""
    lines = []
    for severity in ("errors", "warnings"):
        for issue in report["issues"][severity]:
            files = issue.get("files") or []
            first = files[0] if files else {}
            where = (first.get("file") or {}).get("relativePath", "")
            lines.append(f"{severity}: {issue['key']} ({len(files)} files) {where}: "
                         f"{first.get('evidence') or issue.get('reason', '')}")
    return "\n".join(lines)
