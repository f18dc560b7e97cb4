"""The leave-one-family-out families' touches in their prior's coordinates, for the scripts
that measure something on them offline (``touch_spread.py``, ``tempering_bound.py``)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from robot.fabrics.catalogue import FAMILIES


def positive_int(text: str) -> int:
    """An ``argparse`` type: a whole number of at least 1 (else argparse's one-line error)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def family_list(text: str) -> list[str]:
    """An ``argparse`` type: comma-separated LOFO families, each one of the catalogue's."""
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in FAMILIES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown famil{'ies' if len(unknown) > 1 else 'y'} {', '.join(unknown) or '(none)'}"
            f" (one of {', '.join(FAMILIES)})")
    return names


def held_out_parser(description: str, out: str) -> argparse.ArgumentParser:
    """The options such a script shares: ``--trunks`` (the LOFO trunks and their priors),
    ``--work`` (the held-out replay sets), ``--families``, ``--seed`` and ``--out``."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--trunks", type=Path, required=True)
    parser.add_argument("--work", type=Path, default=Path("benchmarks/results/lofo-active"))
    parser.add_argument("--families", type=family_list, default=list(FAMILIES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path(out))
    return parser


def held_out_touches(trunks: Path, work: Path, family: str, seed: int, script: str
                     ) -> tuple[np.ndarray, np.ndarray, object]:
    """The held-out family's replay set (8 fabrics x 24 touches, seed ``seed + 2``, as
    ``bench_ceiling.py`` reads it) embedded by the trunk that never saw the family: its
    touches in that trunk's prior's coordinates ``[n, d]``, their fabrics, and the prior.
    A missing trunk or prior ends ``script`` with one line."""
    from benchmarks.bench_ceiling import embedded, trunk_file
    from benchmarks.bench_lofo_active import held_out_set
    from robot.model.plda import FabricPrior, prior_path
    from robot.model.registry import ModelError

    trunk = trunk_file(trunks, family)
    try:
        x, fabrics, _ = embedded(held_out_set(work, family, 8, 24, seed + 2), trunk)
        prior = FabricPrior.load(prior_path(trunk))
    except ModelError as exc:
        raise SystemExit(f"{script}: {exc}") from None
    return prior.coordinates(x), fabrics, prior
