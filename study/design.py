"""Counterbalanced designs for the fabric 4AFC study.

Vocabulary (after expyriment): a *canonical design* is the set of trials
every participant does; a participant's *order* is the sequence in which they
meet them. Each trial is a layout: a reference fabric on platform 0 and four
comparisons on platforms 1-4, one of which (``match_position``) is the
reference's fabric.

The canonical design
--------------------
With ``n`` fabrics and ``4q`` trials per reference (``q`` = 1 in the paper),
fabric ``r`` is the reference of trials ``(r, m, c)`` for match position
``m`` = 1..4 and copy ``c`` = 1..q. Fabrics are placed on a cycle (a seeded
random relabelling of ``Z_n``), and the distractor at position ``p`` of trial
``(r, m, c)`` is the fabric ``r + d[m, c, p] (mod n)`` for an offset
``d != 0`` that depends on ``(m, c, p)`` but not on ``r``. Because of that:

* for a fixed position ``p`` and slot ``(m, c)``, ``r + d`` runs over every
  fabric exactly once as ``r`` does, so **every fabric is a distractor exactly
  3q times at every position** (perfect position balance) and 12q times in all;
* the three offsets of one trial are distinct and non-zero, so a trial never
  holds the reference's fabric as a distractor nor one distractor twice (each
  fabric exists as two physical samples: at most twice per trial);
* the 12q offsets are spread as evenly as possible over the ``n - 1`` non-zero
  residues, so each fabric meets every other fabric as a distractor
  ``floor(12q/(n-1))`` or ``ceil(12q/(n-1))`` times.

Participant orders
------------------
A session is cut into ``4q`` blocks; each block holds every reference once.
Within a block the references follow a row of a Williams balanced Latin square
(Williams 1949; Bradley 1958): across ``n`` participants (``2n`` for odd
``n``) each reference takes every ordinal position once and every ordered
pair of references is adjacent equally often. Participant ``k`` uses row
``k + b`` in block ``b``. Which of a reference's trials falls in which block
is then free; it is chosen (seeded simulated annealing) to keep the match
position as even as possible per block and the number of fabric placements
that change between consecutive trials low, since the experimenter swaps every
piece by hand. None of that touches the Williams property.
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from protocols import DESIGN, DesignError, DesignRow, records_to_frame

__all__ = [
    "N_POSITIONS",
    "OrderConstraints",
    "balance_report",
    "canonical_design",
    "participant_order",
    "placement_changes",
    "williams_rows",
]

N_POSITIONS = 4
PLATFORMS = ("reference", "comparison_1", "comparison_2", "comparison_3", "comparison_4")


@dataclass(frozen=True)
class OrderConstraints:
    """Rules for one participant's trial order (mirrors the protocol's ``constraints``)."""

    no_repeat_reference: bool = True
    max_match_position_run: int | None = None


@dataclass
class _Slots:
    """Canonical trials grouped by reference: ``slots[f]`` lists design-trial indices."""

    by_reference: list[list[int]] = field(default_factory=list)


def check_fabrics(fabrics: Sequence[str]) -> list[str]:
    """Return the fabric ids as a list, or raise :class:`DesignError` naming the problem."""
    import re

    fabrics = [str(f).strip() for f in fabrics]
    bad = [f for f in fabrics if not re.fullmatch(r"[A-Za-z0-9]+", f)]
    if bad:
        raise DesignError(f"fabric id {bad[0]!r} must be letters and digits only")
    dupes = sorted(f for f, n in Counter(fabrics).items() if n > 1)
    if dupes:
        raise DesignError(f"fabric id {dupes[0]!r} is given more than once")
    if len(fabrics) < N_POSITIONS:
        raise DesignError(
            f"{len(fabrics)} fabric(s) given; a trial needs the reference plus 3 other fabrics "
            f"as distractors, so at least {N_POSITIONS} fabrics"
        )
    return fabrics


def _offsets(n: int, q: int, rng: np.random.Generator) -> np.ndarray:
    """Offsets ``d[m, c, j]`` (j = the three non-match positions in order), shape (4, q, 3).

    The 12q offsets cover the non-zero residues of Z_n as evenly as possible and
    the three of each trial are distinct.
    """
    slots = N_POSITIONS * q
    residues = np.arange(1, n)
    values = np.concatenate(
        [rng.permutation(residues) for _ in range(math.ceil(3 * slots / (n - 1)))]
    )[: 3 * slots]
    values = np.sort(values)
    # Triples take items j, j + slots, j + 2*slots of the sorted list: a residue
    # occupies a run of at most `slots` items, so no triple holds it twice.
    triples = np.stack([values[j::slots] for j in range(slots)])
    triples = triples[rng.permutation(slots)]
    triples = np.array([rng.permutation(t) for t in triples])
    return triples.reshape(N_POSITIONS, q, 3)


def canonical_design(
    fabrics: Sequence[str], repeats_per_reference: int = 4, seed: int = 0
) -> pd.DataFrame:
    """Build the canonical design: every fabric the reference ``repeats_per_reference`` times.

    Parameters
    ----------
    fabrics : sequence of str
        Fabric ids (at least 4, unique, letters and digits).
    repeats_per_reference : int
        Trials per reference; a multiple of 4 so each match position is used equally.
    seed : int
        Seed of the relabelling and the offset choice.

    Returns
    -------
    pandas.DataFrame
        A design table (columns of ``protocols.DESIGN``) with ``participant =
        'canonical'`` and ``trial == design_trial``; trials are numbered by
        reference (in the given fabric order) then match position.

    Examples
    --------
    >>> d = canonical_design([f"F0{i}" for i in range(1, 9)], seed=7)
    >>> len(d), d["reference"].value_counts().unique().tolist()
    (32, [4])
    >>> sorted(d.loc[d["reference"] == "F01", "match_position"])
    [1, 2, 3, 4]
    """
    fabrics = check_fabrics(fabrics)
    if repeats_per_reference <= 0 or repeats_per_reference % N_POSITIONS:
        raise DesignError(
            f"repeats_per_reference is {repeats_per_reference}; it must be a positive multiple "
            f"of {N_POSITIONS} so the match is equally often at each position"
        )
    n, q = len(fabrics), repeats_per_reference // N_POSITIONS
    rng = np.random.default_rng(seed)
    cycle = rng.permutation(n)  # fabric index -> place on the cycle
    at_place = np.empty(n, dtype=int)
    at_place[cycle] = np.arange(n)  # place on the cycle -> fabric index
    offsets = _offsets(n, q, rng)
    rows = []
    design_trial = 0
    for f in range(n):
        for m in range(1, N_POSITIONS + 1):
            for c in range(q):
                design_trial += 1
                others = [p for p in range(1, N_POSITIONS + 1) if p != m]
                layout = {m: fabrics[f]}
                for p, d in zip(others, offsets[m - 1, c], strict=True):
                    layout[p] = fabrics[at_place[(cycle[f] + d) % n]]
                rows.append(DesignRow(
                    participant="canonical", trial=design_trial, design_trial=design_trial,
                    reference=fabrics[f],
                    comparison_1=layout[1], comparison_2=layout[2],
                    comparison_3=layout[3], comparison_4=layout[4],
                    match_position=m,
                ))
    return records_to_frame(rows, DESIGN)


def williams_rows(n: int) -> list[list[int]]:
    """Rows of a Williams balanced Latin square over ``n`` treatments.

    For even ``n`` the ``n`` rows balance first-order carry-over: every ordered
    pair of distinct treatments is adjacent exactly once. For odd ``n`` no single
    square does, and the ``2n`` rows of the square and its mirror image do
    (each ordered pair adjacent exactly twice). Construction after Williams
    (1949): row ``i`` is ``(i + b_j) mod n`` with base ``0, 1, n-1, 2, n-2, ...``.

    Examples
    --------
    >>> williams_rows(4)
    [[0, 1, 3, 2], [1, 2, 0, 3], [2, 3, 1, 0], [3, 0, 2, 1]]
    """
    base, low, high = [0], 1, n - 1
    while len(base) < n:
        base.append(low)
        low += 1
        if len(base) < n:
            base.append(high)
            high -= 1
    rows = [[(i + b) % n for b in base] for i in range(n)]
    if n % 2:
        rows += [row[::-1] for row in rows]
    return rows


def placement_changes(frame: pd.DataFrame) -> np.ndarray:
    """Fabric placements that change from each trial to the next (one value per transition).

    A placement is a platform 0-4; it changes when its fabric differs from the
    previous trial's. Rows must be in presentation order.

    Examples
    --------
    >>> d = pd.DataFrame({"reference": ["A", "B"], "comparison_1": ["A", "B"],
    ...                   "comparison_2": ["C", "C"], "comparison_3": ["D", "A"],
    ...                   "comparison_4": ["E", "E"]})
    >>> placement_changes(d).tolist()
    [3]
    """
    layout = frame[list(PLATFORMS)].to_numpy(dtype=object)
    return (layout[1:] != layout[:-1]).sum(axis=1)


def _block_assignment_cost(
    order: list[list[int]],
    layouts: np.ndarray,
    matches: np.ndarray,
    constraints: OrderConstraints,
) -> float:
    flat = [t for block in order for t in block]
    seq = layouts[flat]
    swaps = int((seq[1:] != seq[:-1]).sum())
    cost = float(swaps)
    # Match positions as even as possible within each block (hard, weight 1000).
    per_block = len(order[0])
    ideal_low = per_block // N_POSITIONS
    for block in order:
        counts = np.bincount(matches[block] - 1, minlength=N_POSITIONS)
        cost += 1000.0 * int(np.clip(ideal_low - counts, 0, None).sum())
    if constraints.max_match_position_run:
        cost += 1000.0 * _run_excess(matches[flat], constraints.max_match_position_run)
    return cost


def _run_excess(values: np.ndarray, limit: int) -> int:
    excess, run = 0, 1
    for prev, cur in itertools.pairwise(values):
        run = run + 1 if cur == prev else 1
        if run > limit:
            excess += 1
    return excess


def _balanced_move(
    assign: list[list[int]], matches: np.ndarray, n_blocks: int, rng: np.random.Generator
) -> list[list[int]] | None:
    """Exchange two blocks' trials of one reference, keeping each block's match positions.

    If the two trials have different match positions ``x`` and ``y``, a second
    reference whose trials in the same two blocks have ``y`` and ``x`` is
    exchanged too, so the per-block counts of match positions stay the same.
    """
    if n_blocks < 2:
        return None
    n = len(assign)
    f = int(rng.integers(n))
    b1, b2 = (int(b) for b in rng.choice(n_blocks, size=2, replace=False))
    x, y = matches[assign[f][b1]], matches[assign[f][b2]]
    candidate = [row[:] for row in assign]
    candidate[f][b1], candidate[f][b2] = candidate[f][b2], candidate[f][b1]
    if x != y:
        partners = [g for g in range(n) if g != f
                    and matches[assign[g][b1]] == y and matches[assign[g][b2]] == x]
        if not partners:
            return None
        g = partners[int(rng.integers(len(partners)))]
        candidate[g][b1], candidate[g][b2] = candidate[g][b2], candidate[g][b1]
    return candidate


def participant_order(
    canonical: pd.DataFrame,
    participant_index: int,
    participant: str,
    seed: int = 0,
    constraints: OrderConstraints | None = None,
    minimise_swaps: bool = True,
    counterbalance: str = "williams",
    iterations: int = 4000,
) -> pd.DataFrame:
    """Order the canonical design for one participant.

    Parameters
    ----------
    canonical : DataFrame
        The canonical design (from :func:`canonical_design`).
    participant_index : int
        0-based index of the participant; it picks the Williams rows.
    participant : str
        The participant label written into the table.
    seed : int
        Study seed; the order depends on ``(seed, participant_index)`` only.
    constraints : OrderConstraints
        Order rules; infeasible rules raise :class:`DesignError`.
    minimise_swaps : bool
        Choose block assignments that keep fabric placement changes low.
    counterbalance : {"williams", "random"}
        Reference order within blocks: Williams rows, or a fresh random
        permutation per block (rerolled until the constraints hold).
    iterations : int
        Annealing steps for the swap minimisation.

    Returns
    -------
    DataFrame
        The participant's design table, ``trial`` = 1..N in presentation order.
    """
    constraints = constraints or OrderConstraints()
    refs = list(dict.fromkeys(canonical["reference"].tolist()))
    n = len(refs)
    ref_index = {f: i for i, f in enumerate(refs)}
    trials_of = [[] for _ in range(n)]
    for i, f in enumerate(canonical["reference"]):
        trials_of[ref_index[f]].append(i)
    repeats = {len(t) for t in trials_of}
    if len(repeats) != 1:
        raise DesignError("every fabric must be the reference equally often to build blocks")
    n_blocks = repeats.pop()
    rng = np.random.default_rng([seed, participant_index])
    layouts = canonical[list(PLATFORMS)].to_numpy(dtype=object)
    matches = canonical["match_position"].to_numpy(dtype=np.int64)

    if constraints.no_repeat_reference and n < 2:
        raise DesignError("one reference fabric cannot avoid two consecutive trials")

    # Reference order within each block.
    if counterbalance == "williams":
        rows = williams_rows(n)
        block_rows = [rows[(participant_index + b) % len(rows)] for b in range(n_blocks)]
    else:
        block_rows = [list(rng.permutation(n)) for _ in range(n_blocks)]
    if constraints.no_repeat_reference:
        for b in range(1, n_blocks):
            if block_rows[b][0] == block_rows[b - 1][-1]:
                # reverse carries the same adjacency balance for the block
                block_rows[b] = block_rows[b][::-1]
            if block_rows[b][0] == block_rows[b - 1][-1]:  # pragma: no cover - n >= 2
                raise DesignError("cannot order references without a repeat at a block edge")

    # assign[f][b] = which of reference f's trials goes in block b (a permutation).
    start = int(rng.integers(n_blocks))
    assign = [[trials_of[f][(b + f + start) % n_blocks] for b in range(n_blocks)]
              for f in range(n)]

    def order_of(assignment: list[list[int]]) -> list[list[int]]:
        return [[assignment[f][b] for f in block_rows[b]] for b in range(n_blocks)]

    cost = _block_assignment_cost(order_of(assign), layouts, matches, constraints)
    if minimise_swaps or constraints.max_match_position_run:
        temperature0 = 2.0
        for step in range(iterations):
            candidate = _balanced_move(assign, matches, n_blocks, rng)
            if candidate is None:
                continue
            new_cost = _block_assignment_cost(order_of(candidate), layouts, matches, constraints)
            temperature = temperature0 * (1 - step / iterations) + 1e-3
            if new_cost <= cost or rng.random() < math.exp((cost - new_cost) / temperature):
                assign, cost = candidate, new_cost

    flat = [t for block in order_of(assign) for t in block]
    if constraints.max_match_position_run and _run_excess(
        matches[flat], constraints.max_match_position_run
    ):
        raise DesignError(
            f"no order found with at most {constraints.max_match_position_run} consecutive "
            "trials sharing a match position; relax max_match_position_run"
        )
    ordered = canonical.iloc[flat].reset_index(drop=True).copy()
    ordered["participant"] = participant
    ordered["trial"] = np.arange(1, len(ordered) + 1)
    return ordered[DESIGN.column_names]


def balance_report(design: pd.DataFrame) -> dict:
    """How balanced a design is: the figures a sidecar and the closing note show.

    Returns reference counts, match-position counts per reference, distractor
    counts per fabric (total and per position, with the spread max - min),
    reference x distractor pair counts (min/max), and for each participant the
    placement changes between consecutive trials.
    """
    comparisons = [f"comparison_{p}" for p in range(1, N_POSITIONS + 1)]
    first = design[design["participant"] == design["participant"].iloc[0]]
    fabrics = sorted(set(first[["reference", *comparisons]].to_numpy().ravel()))
    per_position = {f: [0] * N_POSITIONS for f in fabrics}
    pairs: Counter[tuple[str, str]] = Counter()
    for row in first.itertuples(index=False):
        for p in range(1, N_POSITIONS + 1):
            fabric = getattr(row, f"comparison_{p}")
            if p != row.match_position:
                per_position[fabric][p - 1] += 1
                pairs[(row.reference, fabric)] += 1
    totals = {f: sum(v) for f, v in per_position.items()}
    flat_positions = [c for v in per_position.values() for c in v]
    possible_pairs = [(a, b) for a in fabrics for b in fabrics if a != b]
    pair_counts = [pairs.get(p, 0) for p in possible_pairs]
    match_counts = {
        f: [int(((first["reference"] == f) & (first["match_position"] == p)).sum())
            for p in range(1, N_POSITIONS + 1)]
        for f in fabrics
    }
    swaps = {}
    for label, rows in design.groupby("participant", sort=True):
        changes = placement_changes(rows.sort_values("trial"))
        swaps[str(label)] = {
            "total": int(changes.sum()),
            "mean_per_transition": round(float(changes.mean()), 3) if len(changes) else 0.0,
            "max": int(changes.max()) if len(changes) else 0,
        }
    return {
        "fabrics": fabrics,
        "trials_per_participant": len(first),
        "reference_counts": {f: int((first["reference"] == f).sum()) for f in fabrics},
        "match_position_counts": match_counts,
        "distractor_counts": totals,
        "distractor_counts_spread": max(totals.values()) - min(totals.values()),
        "distractor_position_counts": per_position,
        "distractor_position_spread": max(flat_positions) - min(flat_positions),
        "distractor_pair_counts_min": min(pair_counts),
        "distractor_pair_counts_max": max(pair_counts),
        "placement_changes": swaps,
    }
