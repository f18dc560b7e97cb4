"""The ceiling's oracle: right where fabrics are told apart, at chance where they are not."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.bench_ceiling import Oracle, draw_touches, layouts


def _fabrics(separation: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    means = rng.normal(0, separation, (8, 6))
    x = np.concatenate([m + rng.normal(0, 1, (24, 6)) for m in means])
    return x, np.repeat([f"f{i}" for i in range(8)], 24)


def _accuracy(x: np.ndarray, fabrics: np.ndarray, k: int, count: int = 600) -> float:
    oracle = Oracle(x, fabrics)
    rng = np.random.default_rng(1)
    hits = []
    for lay, match in layouts(fabrics, count, 0):
        _, reference = draw_touches(oracle.rows, lay, match, 0, k, rng)
        hits.append(oracle.decide(lay, reference) == match)
    return float(np.mean(hits))


def test_the_oracle_tells_well_separated_fabrics_apart():
    x, fabrics = _fabrics(separation=10.0)
    assert _accuracy(x, fabrics, k=1) == 1.0


def test_the_oracle_is_at_chance_on_one_fabric_under_eight_names():
    x, fabrics = _fabrics(separation=0.0)
    # 600 layouts at p = 1/4: SE 0.018, so 0.25 +- 0.07 holds with p > 0.9999; the
    # match's mean lacks the reference touches, which cannot lift it above chance
    assert _accuracy(x, fabrics, k=1) == pytest.approx(0.25, abs=0.07)


def test_more_reference_touches_help_the_oracle_where_fabrics_overlap():
    x, fabrics = _fabrics(separation=0.5)
    one, five = _accuracy(x, fabrics, k=1), _accuracy(x, fabrics, k=5)
    assert 0.3 < one < 0.9 and five > one + 0.1, (one, five)


def test_a_reference_touch_is_never_one_of_the_comparison_touches():
    rows = {f"f{i}": np.arange(10 * i, 10 * i + 10) for i in range(4)}
    rng = np.random.default_rng(0)
    for _ in range(50):
        comparison, reference = draw_touches(rows, ["f0", "f1", "f2", "f3"], 2, 4, 3, rng)
        assert len(reference) == 3 and set(reference) <= set(rows["f2"])
        assert not set(reference) & set(comparison[2])
