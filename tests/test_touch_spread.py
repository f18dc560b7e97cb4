"""benchmarks/touch_spread.py measures what the plda model assumes: on touches drawn from
that model it gives the model's values, and on touches that vary along one direction it
says so."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.touch_spread import family_rows


def touches(rng: np.random.Generator, directions: int | None, dims: int = 8):
    """8 fabrics x 24 touches in ``dims`` coordinates; each fabric's touches vary in every
    coordinate alike (``None``) or along ``directions`` random directions of its own."""
    x, fabrics = [], []
    for f in range(8):
        mean = rng.normal(0.0, 3.0, dims)
        if directions is None:
            noise = rng.standard_normal((24, dims))
        else:
            basis = np.linalg.qr(rng.standard_normal((dims, directions)))[0]
            noise = rng.standard_normal((24, directions)) @ basis.T
        x.append(mean + noise)
        fabrics += [f"f{f}"] * 24
    return np.concatenate(x), np.array(fabrics)


def test_on_the_models_touches_it_gives_the_models_values():
    y, fabrics = touches(np.random.default_rng(3), None)
    rows = {r["n"]: r for r in family_rows("sim", y, fabrics, draws=4000, seed=1)}
    one = rows[1]
    assert one["participation_ratio"] == pytest.approx(one["model_participation_ratio"], rel=0.1)
    for n, r in rows.items():
        # chi-square with 8 degrees of freedom: CV sqrt(2/8) = 0.5; mean (1 + 1/n) / 2
        assert r["model_cv"] == pytest.approx(0.5) and r["cv_within_fabric"] == pytest.approx(
            0.5, abs=0.07)
        assert r["mean_vs_one"] == pytest.approx((1 + 1 / n) / 2, abs=0.05)


def test_touches_along_one_direction_show_one_direction():
    y, fabrics = touches(np.random.default_rng(4), 1)
    one = {r["n"]: r for r in family_rows("sim", y, fabrics, draws=4000, seed=1)}[1]
    assert one["participation_ratio"] == pytest.approx(1.0, abs=0.01)
    # one direction: a chi-square with 1 degree of freedom, CV sqrt(2)
    assert one["cv_within_fabric"] == pytest.approx(math.sqrt(2), abs=0.2)
