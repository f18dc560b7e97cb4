"""Most-touched comparison = chosen: tie rules by hand, and the paper's totals."""

from __future__ import annotations

import pandas as pd
import pytest

from analysis.most_touched import most_touched
from protocols import TartError

from .conftest import frame, trial


def touches(rows: list[tuple[str, int, list[int]]]) -> pd.DataFrame:
    out = []
    for agent, trial_no, objects in rows:
        for i, obj in enumerate(objects):
            out.append({"agent": agent, "session": "01", "trial": trial_no, "onset": float(i),
                        "duration": 1.0, "object": obj, "source": "live"})
    return pd.DataFrame(out)


@pytest.fixture()
def case():
    # trial 1: 2 touched most (3 vs 1), response 2 -> hit
    # trial 2: 1 and 3 tied (2 each), response 3 -> tied hit (k = 2)
    # trial 3: 4 touched most, response 1 -> miss
    # trial 4: four-way tie, response 2 -> tied hit (k = 4)
    # trial 5: no touch records -> not counted
    t = frame([trial("a", 1, 0, response=2), trial("a", 2, 0, response=3),
               trial("a", 3, 1, response=1), trial("a", 4, 0, response=2),
               trial("a", 5, 1, response=1)])
    e = touches([("a", 1, [0, 2, 2, 2, 1]), ("a", 2, [0, 1, 3, 1, 3]),
                 ("a", 3, [0, 4, 4, 0, 1]), ("a", 4, [0, 1, 2, 3, 4])])
    return t, e


@pytest.mark.parametrize(("rule", "n", "credit"), [
    ("fractional", 4, 1 + 0.5 + 0.25),  # by hand: 1 + 1/2 + 0 + 1/4
    ("any", 4, 3.0),
    ("none", 4, 1.0),
    ("exclude", 2, 1.0),
])
def test_tie_rules(case, rule, n, credit):
    t, e = case
    row = most_touched(t, e, tie=rule).iloc[0]
    assert row["n_trials"] == n
    assert row["n_tied"] == 2
    assert row["credit"] == pytest.approx(credit)
    assert row["share"] == pytest.approx(credit / n)


def test_reference_touches_do_not_count():
    # object 0 touched 3 times, comparison 3 once -> 3 is the most-touched comparison
    t = frame([trial("a", 1, 0, response=3)])
    row = most_touched(t, touches([("a", 1, [0, 0, 0, 3])])).iloc[0]
    assert row["credit"] == 1.0 and row["n_tied"] == 0


def test_unknown_rule_is_a_user_error(case):
    with pytest.raises(TartError, match="tie rule"):
        most_touched(*case, tie="coin")
