"""Write a whole study design to disk: per-participant design.tsv, sidecars, setup sheets.

Everything is built and validated in memory first, then written into a
staging folder next to the target and moved into place, so a failure never
leaves a partial output folder behind.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from protocols import DESIGN, TartError, atomic_write_text, human_path, read_table, write_table
from protocols.atomic import staged_directory
from protocols.dataset import ensure_dataset
from study.design import (
    OrderConstraints,
    balance_report,
    canonical_design,
    participant_order,
    williams_rows,
)
from study.design_check import check_design
from study.setup_sheet import setup_sheet_html

__all__ = ["build_study_design", "read_designs", "write_study_design"]

CANONICAL_NAME = "task-fabric4afc_canonical_design.tsv"


def build_study_design(
    fabrics: Sequence[str],
    participants: int,
    seed: int,
    repeats_per_reference: int = 4,
    constraints: OrderConstraints | None = None,
    counterbalance: str = "williams",
    minimise_swaps: bool = True,
    labels: Sequence[str] | None = None,
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame]]:
    """Build the canonical design and every participant's order (nothing is written).

    Returns ``(canonical, {participant label: design})``; labels default to
    ``01``, ``02``, ... Raises :class:`DesignError` for bad input or rules
    that no order can satisfy.
    """
    if participants < 1:
        raise TartError(f"--participants is {participants}; at least 1 is needed")
    constraints = constraints or OrderConstraints()
    width = max(2, len(str(participants)))
    labels = list(labels) if labels else [f"{i + 1:0{width}d}" for i in range(participants)]
    canonical = canonical_design(fabrics, repeats_per_reference, seed)
    orders = {}
    for index, label in enumerate(labels):
        order = participant_order(canonical, index, label, seed=seed, constraints=constraints,
                                  minimise_swaps=minimise_swaps, counterbalance=counterbalance)
        problems = check_design(order, constraints)
        if problems:  # a generator bug, not a user error: fail loudly
            raise RuntimeError(f"generated design breaks its own rules: {problems[0]}")
        orders[label] = order
    return canonical, orders


def _design_description(
    canonical: pd.DataFrame, orders: dict[str, pd.DataFrame], label: str, seed: int,
    counterbalance: str, constraints: OrderConstraints, repeats: int,
) -> dict:
    fabrics = list(dict.fromkeys(canonical["reference"]))
    rows = len(williams_rows(len(fabrics)))
    n = len(orders)
    complete = n % rows == 0
    report = balance_report(pd.concat(orders.values()))
    own = report["placement_changes"][label]
    report["placement_changes"] = {label: own}
    return {
        "Design": {
            "fabrics": fabrics,
            "repeats_per_reference": repeats,
            "seed": seed,
            "counterbalance": counterbalance,
            "participant_index": list(orders).index(label),
            "constraints": {"no_repeat_reference": constraints.no_repeat_reference,
                            "max_match_position_run": constraints.max_match_position_run},
            "counterbalancing_note": (
                f"Williams square of {rows} rows; {n} participant(s): "
                + ("complete (every row used equally often)." if complete else
                   f"incomplete: a multiple of {rows} participants balances it fully.")
            ) if counterbalance == "williams" else "random reference order per block",
        },
        "Balance": report,
    }


def write_study_design(
    fabrics: Sequence[str],
    participants: int,
    seed: int,
    out: str | Path,
    repeats_per_reference: int = 4,
    constraints: OrderConstraints | None = None,
    counterbalance: str = "williams",
    minimise_swaps: bool = True,
    session: str = "01",
    protocol: str | None = None,
    force: bool = False,
    title: str = "",
) -> list[Path]:
    """Build a study design and write it under ``out``; return the participants' design paths.

    Layout (BIDS-style)::

        out/dataset_description.json, README.md, .bidsignore (kept if there)
        out/task-fabric4afc_canonical_design.tsv (+ .json)
        out/sub-01/ses-01/beh/sub-01_ses-01_task-fabric4afc_design.tsv (+ .json)
        out/sub-01/ses-01/beh/sub-01_ses-01_task-fabric4afc_setup.html
    """
    constraints = constraints or OrderConstraints()
    out = Path(out)
    canonical, orders = build_study_design(
        fabrics, participants, seed, repeats_per_reference, constraints, counterbalance,
        minimise_swaps,
    )
    if out.exists() and not out.is_dir():
        raise TartError(f"{out}: exists and is not a folder")
    targets = [human_path(out, label, session, "design") for label in orders]
    if not force:
        taken = [p for p in targets if p.exists()]
        if taken:
            raise TartError(f"{taken[0]}: already exists; choose another --out or pass --force")

    with staged_directory(out, merge=True) as staging:
        provenance = {"seed": seed, "protocol": protocol}
        write_table(staging / CANONICAL_NAME, canonical, DESIGN, provenance,
                    {"Design": {"fabrics": list(dict.fromkeys(canonical["reference"])),
                                "seed": seed, "repeats_per_reference": repeats_per_reference},
                     "Balance": {k: v for k, v in balance_report(canonical).items()
                                 if k != "placement_changes"}})
        for label, order in orders.items():
            path = human_path(staging, label, session, "design")
            write_table(path, order, DESIGN, provenance, _design_description(
                canonical, orders, label, seed, counterbalance, constraints,
                repeats_per_reference))
            sheet = path.with_name(path.name.replace("_design.tsv", "_setup.html"))
            atomic_write_text(sheet, setup_sheet_html(order, title=title or f"seed {seed}"))
    # the folder's BIDS files (kept where they exist: a data folder's own, a lab's edits);
    # its .bidsignore lists the design files, which BIDS has no name for
    ensure_dataset(out, name=title or "Fabric 4AFC study design")
    return targets


def read_designs(paths: Sequence[str | Path]) -> pd.DataFrame:
    """Read design tables from files or folders (every ``*_design.tsv`` under a folder).

    The canonical design (participant ``canonical``) is skipped when found in
    a folder, since it is not a participant's order.
    """
    files: list[Path] = []
    for item in paths:
        item = Path(item)
        if item.is_dir():
            found = sorted(p for p in item.rglob("*_design.tsv") if p.name != CANONICAL_NAME)
            if not found:
                raise TartError(f"{item}: no *_design.tsv files in this folder")
            files.extend(found)
        else:
            files.append(item)
    frames = [read_table(p, DESIGN) for p in files]
    return pd.concat(frames, ignore_index=True)
