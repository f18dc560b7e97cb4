"""Properties of the canonical design and the participant orders, over many seeds and sizes."""

from __future__ import annotations

import itertools
from collections import Counter

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from protocols import DesignError
from study.design import (
    OrderConstraints,
    canonical_design,
    participant_order,
    placement_changes,
    williams_rows,
)
from study.design_check import check_design

COMPARISONS = [f"comparison_{p}" for p in range(1, 5)]


def fabric_ids(n):
    return [f"F{i:02d}" for i in range(1, n + 1)]


def distractors(row):
    return [row[c] for p, c in enumerate(COMPARISONS, start=1) if p != row["match_position"]]


@settings(max_examples=40, deadline=None)
@given(n=st.integers(4, 14), q=st.sampled_from([1, 2]), seed=st.integers(0, 2**32 - 1))
def test_canonical_design_is_balanced(n, q, seed):
    design = canonical_design(fabric_ids(n), 4 * q, seed)
    assert len(design) == 4 * q * n
    # every fabric is the reference 4q times, with its match q times at each position
    for fabric in fabric_ids(n):
        mine = design[design["reference"] == fabric]
        assert len(mine) == 4 * q
        assert Counter(mine["match_position"]) == {1: q, 2: q, 3: q, 4: q}
    position_counts = Counter()
    pair_counts = Counter()
    for _, row in design.iterrows():
        ds = distractors(row)
        assert row["reference"] not in ds  # never the reference's fabric
        assert len(set(ds)) == 3  # never twice in one trial
        layout = Counter(row[c] for c in ["reference", *COMPARISONS])
        assert max(layout.values()) <= 2  # two physical samples per fabric
        for p, c in enumerate(COMPARISONS, start=1):
            if p != row["match_position"]:
                position_counts[(row[c], p)] += 1
                pair_counts[(row["reference"], row[c])] += 1
    # every fabric a distractor exactly 3q times at each position (12q in all)
    assert set(position_counts.values()) == {3 * q}
    assert len(position_counts) == 4 * n
    # reference x distractor pairs as even as possible: floor/ceil of 12q / (n - 1)
    counts = [pair_counts.get((a, b), 0) for a in fabric_ids(n) for b in fabric_ids(n) if a != b]
    assert max(counts) - min(counts) <= 1
    assert sum(counts) == 12 * q * n


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(4, 10), seed=st.integers(0, 2**32 - 1), k=st.integers(0, 20),
       max_run=st.sampled_from([None, 2, 3]))
def test_participant_orders_obey_the_rules(n, seed, k, max_run):
    constraints = OrderConstraints(no_repeat_reference=True, max_match_position_run=max_run)
    canonical = canonical_design(fabric_ids(n), 4, seed)
    order = participant_order(canonical, k, "01", seed=seed, constraints=constraints,
                              iterations=1500)
    assert order["trial"].tolist() == list(range(1, 4 * n + 1))
    # the same trials as the canonical design, each once
    assert sorted(order["design_trial"]) == sorted(canonical["design_trial"])
    refs = order["reference"].tolist()
    assert all(a != b for a, b in itertools.pairwise(refs))
    if max_run:
        runs = [len(list(g)) for _, g in itertools.groupby(order["match_position"])]
        assert max(runs) <= max_run
    # each block of n trials holds every reference once
    for b in range(4):
        assert sorted(refs[b * n:(b + 1) * n]) == sorted(fabric_ids(n))
    assert check_design(order, constraints) == []


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 9))
def test_same_seed_same_design(seed, n):
    a = canonical_design(fabric_ids(n), 4, seed)
    b = canonical_design(fabric_ids(n), 4, seed)
    pd.testing.assert_frame_equal(a, b)
    pa = participant_order(a, 3, "04", seed=seed, iterations=500)
    pb = participant_order(b, 3, "04", seed=seed, iterations=500)
    pd.testing.assert_frame_equal(pa, pb)


def test_different_seeds_give_different_designs():
    a = canonical_design(fabric_ids(8), 4, 1)
    b = canonical_design(fabric_ids(8), 4, 2)
    assert not a.equals(b)


def test_williams_square_of_four_is_the_published_one():
    # Williams (1949) for 4 treatments A-D: ABDC / BCAD / CDBA / DACB.
    assert williams_rows(4) == [[0, 1, 3, 2], [1, 2, 0, 3], [2, 3, 1, 0], [3, 0, 2, 1]]


@pytest.mark.parametrize("n", [4, 5, 6, 7, 8, 9, 10])
def test_williams_rows_balance_position_and_carry_over(n):
    rows = williams_rows(n)
    assert len(rows) == (n if n % 2 == 0 else 2 * n)
    copies = len(rows) // n
    for position in range(n):
        assert Counter(row[position] for row in rows) == {t: copies for t in range(n)}
    pairs = Counter((a, b) for row in rows for a, b in itertools.pairwise(row))
    assert set(pairs.values()) == {copies}
    assert len(pairs) == n * (n - 1)


def test_participants_are_counterbalanced_over_block_positions():
    canonical = canonical_design(fabric_ids(8), 4, 7)
    orders = [participant_order(canonical, k, f"{k:02d}", seed=7, iterations=200)
              for k in range(8)]
    # across 8 participants every reference takes every position of the first block once
    first_block = Counter((i, o["reference"].iloc[i]) for o in orders for i in range(8))
    assert set(first_block.values()) == {1}
    assert len(first_block) == 64


def test_swap_minimisation_lowers_placement_changes_without_losing_balance():
    canonical = canonical_design(fabric_ids(8), 4, 7)
    plain = [participant_order(canonical, k, "01", seed=7, minimise_swaps=False)
             for k in range(4)]
    tuned = [participant_order(canonical, k, "01", seed=7) for k in range(4)]
    assert sum(placement_changes(o).sum() for o in tuned) < sum(
        placement_changes(o).sum() for o in plain)
    for o in tuned:
        assert check_design(o) == []
        # match positions stay balanced within each block of 8 (2 each)
        for b in range(4):
            assert Counter(o["match_position"].iloc[b * 8:(b + 1) * 8]) == {1: 2, 2: 2, 3: 2, 4: 2}


@pytest.mark.parametrize(
    ("fabrics", "message"),
    [(["A", "B", "C"], "at least 4 fabrics"), (["A", "B", "C", "A"], "'A' is given more than once"),
     (["A", "B", "C", "D-1"], "letters and digits")],
)
def test_bad_fabric_sets_are_refused(fabrics, message):
    with pytest.raises(DesignError, match=message):
        canonical_design(fabrics, 4, 0)


def test_repeats_must_balance_positions():
    with pytest.raises(DesignError, match="multiple of 4"):
        canonical_design(fabric_ids(8), 6, 0)


def test_placement_changes_counts_platforms_by_hand():
    d = pd.DataFrame({"reference": ["A", "B", "C"], "comparison_1": ["B", "B", "A"],
                      "comparison_2": ["A", "C", "B"], "comparison_3": ["C", "D", "C"],
                      "comparison_4": ["D", "A", "D"]})
    # A->B: ref, c2, c3, c4 change (4); B->C: ref, c1, c2, c3, c4 change (5)
    assert placement_changes(d).tolist() == [4, 5]
