"""The rule that chooses the ablation's hard fabric set, on features whose answer is known."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from robot.survey.hard_set import choose_rung, ladder_pools, ladder_subsets


def test_rung_p_holds_the_first_p_fabrics_of_every_structure_and_the_rung_below():
    pools = ladder_pools({"woven": ["w0", "w1", "w2"], "felt": ["f0", "f1", "f2"]}, 3)
    assert pools[0] == ["w0", "f0"]
    assert pools[2] == ["w0", "w1", "w2", "f0", "f1", "f2"]
    assert all(set(a) <= set(b) for a, b in itertools.pairwise(pools))


def _fabrics(centres: dict[str, np.ndarray], touches: int = 10, spread: float = 0.3, seed=0):
    rng = np.random.default_rng(seed)
    rows = np.concatenate([c + rng.normal(0, spread, (touches, len(c)))
                           for c in centres.values()])
    labels = np.repeat(list(centres), touches)
    return rows, labels


def test_a_larger_pool_gives_the_harder_set_it_holds():
    # six fabrics far apart, and two more that sit on top of a: the pool of the first six
    # has no confusable pair; the pool of all eight holds a's near-twins
    far = {name: 10.0 * np.eye(8)[i] for i, name in enumerate("abcdef")}
    twins = {"a2": far["a"] + 0.05, "a3": far["a"] - 0.05}
    rows, labels = _fabrics({**far, **twins})
    small, large = ladder_subsets(rows, labels, [list("abcdef"), [*"abcdef", "a2", "a3"]], k=3)
    assert len(small) == 3 and set(small) <= set("abcdef")
    # the greedy search starts from the most confused pair and adds the fabric most confused
    # with both: the three look-alikes
    assert set(large) == {"a", "a2", "a3"}
    # a pool no larger than k is the set itself
    assert ladder_subsets(rows, labels, [["a", "b", "c"]], k=4) == [["a", "b", "c"]]


def test_the_rung_nearest_the_target_among_those_in_the_band():
    one = [0.92, 0.75, 0.55, 0.47, 0.36]
    many = [0.97, 0.90, 0.80, 0.70, 0.49]
    # nearest 0.485 overall is rung 3 (0.47), whose 6-touch 0.70 lies in the band
    assert choose_rung(one, many, target=0.485, band=(0.50, 0.8656)) == 3
    # rung 3 out of the band: the nearest of the rest (0.55, |0.065|) beats 0.36 (|0.125|)
    assert choose_rung(one, [0.97, 0.90, 0.80, 0.95, 0.49], target=0.485,
                       band=(0.50, 0.8656)) == 2
    # a tie goes to the smaller pool
    assert choose_rung([0.5, 0.47], [0.6, 0.6], target=0.485, band=(0.5, 0.87)) == 0
    with pytest.raises(ValueError, match="no rung has a many-touch accuracy in"):
        choose_rung(one, [0.97, 0.95, 0.9, 0.88, 0.2], target=0.485, band=(0.50, 0.8656))


def test_the_shipped_hard_set_is_the_selection_files_chosen_rung():
    # the packaged catalogue and the committed selection results agree: the catalogue's
    # fabrics are the chosen rung's, in its order, and the rule picks that rung again from
    # the committed figures
    import csv
    from pathlib import Path

    from benchmarks.select_hard_fabrics import PAPER_ACTIVE_BAND, PAPER_YOTO
    from robot.fabrics.catalogue import load_catalogue

    root = Path(__file__).resolve().parents[2]
    with open(root / "benchmarks" / "results" / "hard-fabrics-selection.tsv",
              newline="", encoding="utf-8") as handle:
        rows = [r for r in csv.DictReader(handle, delimiter="\t") if r["rung"] != "easy"]
    pick = choose_rung([float(r["shots1"]) for r in rows], [float(r["shots6"]) for r in rows],
                       target=PAPER_YOTO, band=PAPER_ACTIVE_BAND)
    assert rows[pick]["chosen"] == "yes"
    assert [r["chosen"] for r in rows].count("yes") == 1
    catalogue = load_catalogue("ablation-hard")
    origin = [catalogue[f].name.split(" ")[0] for f in catalogue]
    assert origin == rows[pick]["fabrics"].split(",")
    assert list(catalogue) == [f"H{i:02d}" for i in range(1, 9)]
    # the paper's YOTO column, by hand: (46.88 + 49.22 + 49.06 + 47.19 + 50.00) / 5
    assert pytest.approx(0.48470) == PAPER_YOTO
