"""plda-adaptive: the trial's own comparison touches set the within-fabric spread.

Checked on touches drawn from a known model whose fabrics spread 4 times more, or 4 times
less, than the prior says: the plain model is then over- or under-confident, the adaptive one
misjudges its confidence by less than half as much (not perfectly calibrated), its spread
weights find the true scale to a factor of 2, and its posterior draws average to its
posterior.
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.calibration import expected_calibration_error
from robot.model.plda import FabricPrior, match_posterior
from robot.model.plda_adaptive import (
    SPREAD_SCALES,
    adaptive_match_posterior,
    adaptive_posterior_draws,
    spread_weights,
)

DIMS = 6
PRIOR = FabricPrior(centre=np.zeros(DIMS), projection=np.eye(DIMS),
                    between=np.full(DIMS, 2.0), nu=4.0, spread=1.0)


def trial(rng: np.random.Generator, within: float, shots: int = 3, between: float = 2.0):
    """Four fabrics' means with variance ``between`` (the prior's is 2); touches with
    variance ``within`` (the prior's is 1); one reference touch of a random comparison."""
    means = rng.normal(0.0, np.sqrt(between), (4, DIMS))
    noise = np.sqrt(within)
    touches = [m + noise * rng.standard_normal((shots, DIMS)) for m in means]
    match = int(rng.integers(4))
    reference = means[match] + noise * rng.standard_normal((1, DIMS))
    return touches, reference, match


def calibration(posteriors: list[np.ndarray], matches: list[int]) -> tuple[float, float, float]:
    p = np.array(posteriors)
    right = p.argmax(axis=1) == np.array(matches)
    return (expected_calibration_error(p.max(axis=1), right), float(right.mean()),
            float(p.max(axis=1).mean()))


@pytest.mark.parametrize(("within", "between"), [(4.0, 2.0), (0.25, 0.5)])
def test_where_the_prior_misjudges_the_spread_the_adaptive_posterior_halves_the_ece(
        within, between):
    rng = np.random.default_rng([int(within * 4), 35])
    plain, adaptive, matches = [], [], []
    for _ in range(800):
        touches, reference, match = trial(rng, within, between=between)
        plain.append(match_posterior(PRIOR, touches, reference))
        adaptive.append(adaptive_match_posterior(PRIOR, touches, reference))
        matches.append(match)
    plain_ece, plain_acc, plain_conf = calibration(plain, matches)
    ece, acc, conf = calibration(adaptive, matches)
    # the test has power: told the wrong spread, the plain model misjudges its confidence
    # in the expected direction (spread 4x: over-confident; 1/4: under-confident) ...
    assert plain_ece > 0.08
    assert (plain_conf > plain_acc) == (within > 1)
    # ... and the adaptive one by less than half as much (a calibrated learner shows about
    # 0.01-0.02 with 800 answers by chance: benchmarks/calibration.py calibrated_ece)
    assert ece < plain_ece / 2, (ece, acc, conf, plain_ece)


@pytest.mark.parametrize("within", [4.0, 1.0, 0.25])
def test_the_spread_weights_find_the_true_scale(within):
    rng = np.random.default_rng([int(within * 4), 36])
    logs = []
    for _ in range(200):
        touches, _, _ = trial(rng, within, shots=4)
        weights = spread_weights(PRIOR, touches)
        logs.append(weights @ np.log(SPREAD_SCALES))
    # the scale's posterior mean in log, over trials: within a factor of 2 of the truth (the
    # weights judge the spread by how well it sorts touches, not by its likelihood)
    assert abs(np.mean(logs) - np.log(within)) < np.log(2.0), np.exp(np.mean(logs))


def test_no_comparison_touched_twice_leaves_the_grid_uniform():
    touches = [np.full((1, DIMS), float(i)) for i in range(4)]
    assert np.allclose(spread_weights(PRIOR, touches), 1.0 / len(SPREAD_SCALES))


def test_the_draws_average_to_the_posterior():
    rng = np.random.default_rng(5)
    touches, reference, _ = trial(rng, 2.0, shots=2)
    touches[1] = touches[1][:1]  # unequal counts, as an active strategy leaves them
    posterior = adaptive_match_posterior(PRIOR, touches, reference)
    draws = adaptive_posterior_draws(PRIOR, touches, reference, 4000, rng)
    assert draws.shape == (4000, 4) and np.allclose(draws.sum(axis=1), 1.0)
    # 4,000 draws: the mean's noise is below 0.01 for any probability
    assert np.abs(draws.mean(axis=0) - posterior).max() < 0.02
