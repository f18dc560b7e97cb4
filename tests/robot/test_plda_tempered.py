"""plda-tempered: the trial's spreads by their likelihood, the evidence's learning rate by the
trial's own comparison touches.

The evidence is checked against scipy's multivariate normal density of every touch; the
spreads against the spreads the touches were drawn with; the learning rate on touches of
the model itself (it stays near 1: Bayes is right when the model is) and on touches unlike
the model's, as the unseen families' are (fabrics of a few structures, near-twins among
them; touches varying along two directions of their own), where the untempered model is
far too sure and the tempered one's mean confidence is near its accuracy.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from benchmarks.calibration import expected_calibration_error
from robot.model.plda import FabricPrior, _softmax, _stats
from robot.model.plda_tempered import (
    BETWEEN_SCALES,
    LEARNING_RATES,
    WITHIN_SCALES,
    fit_tempered,
    gaussian_log_evidence,
    tempered_posterior_draws,
)

DIMS = 6
PRIOR = FabricPrior(centre=np.zeros(DIMS), projection=np.eye(DIMS),
                    between=np.full(DIMS, 2.0), nu=4.0, spread=1.0)


def test_the_evidence_is_the_gaussian_density_of_every_touch():
    rng = np.random.default_rng(1)
    d = 3
    groups = [rng.normal(size=(k, d)) for k in (2, 1, 0, 3)]
    reference = rng.normal(size=(2, d))
    within = np.array([0.5, 2.0])
    between = np.array([[1.0, 3.0, 0.2], [4.0, 0.5, 1.0]])
    n, mean, scatter = (np.stack(p) for p in zip(*(_stats(g, d) for g in groups), strict=True))
    got = gaussian_log_evidence(n, mean, scatter, *_stats(reference, d), within, between)

    def density(h: int, g: int) -> float:
        total = 0.0
        for i, touches in enumerate(groups):
            y = np.vstack([touches, reference]) if i == h else touches
            for k in range(d):  # per coordinate: covariance s I + b 11^T
                cov = within[g] * np.eye(len(y)) + between[g, k] * np.ones((len(y), len(y)))
                if len(y):
                    total += multivariate_normal(np.zeros(len(y)), cov).logpdf(y[:, k])
        return total

    want = np.array([[density(h, g) for g in range(2)] for h in range(4)])
    # every touch is in one group under every hypothesis: the 2 pi terms are one constant
    assert np.allclose(got - got[0, 0], want - want[0, 0], atol=1e-9)


def draw_trial(rng, within: float, between: float, counts=(3, 3, 3, 3), references: int = 1):
    """Touches of the model itself: four fabrics, means with variance ``between`` per
    coordinate, touches with variance ``within``."""
    means = rng.normal(0.0, np.sqrt(between), (4, DIMS))
    match = int(rng.integers(4))
    touches = [m + np.sqrt(within) * rng.standard_normal((k, DIMS))
               for m, k in zip(means, counts, strict=True)]
    return touches, means[match] + np.sqrt(within) * rng.standard_normal((references, DIMS)), match


WIDE = 16
WIDE_PRIOR = FabricPrior(centre=np.zeros(WIDE), projection=np.eye(WIDE),
                         between=np.full(WIDE, 2.0), spread=1.0)


def structured_trial(rng, counts=(3, 3, 3, 3), references: int = 1):
    """Touches as the unseen families' are not the model's (docs/robot-plda.md, "spread"), in
    16 coordinates: the fabrics come from 3 structures (a fabric's mean is its structure's,
    variance 6, plus its own, variance 0.3: near-twins are common), and a fabric's touches vary
    along 2 directions of its own, its spread 16 x exp(0.7 z), plus 0.01 in every coordinate."""
    structures = rng.normal(0.0, np.sqrt(6.0), (3, WIDE))
    means = structures[rng.integers(0, 3, 4)] + rng.normal(0.0, np.sqrt(0.3), (4, WIDE))
    spread = np.exp(0.7 * rng.standard_normal(4))
    axes = [np.linalg.qr(rng.normal(size=(WIDE, 2)))[0] for _ in range(4)]

    def touches(i: int, k: int) -> np.ndarray:
        along = np.sqrt(spread[i] * WIDE / 2) * rng.standard_normal((k, 2)) @ axes[i].T
        return means[i] + along + 0.1 * rng.standard_normal((k, WIDE))

    match = int(rng.integers(4))
    return [touches(i, k) for i, k in enumerate(counts)], touches(match, references), match


@pytest.mark.parametrize(("within", "between"), [(1 / 8, 4.0), (4.0, 1 / 4)])
def test_the_likelihood_finds_the_spreads_the_touches_were_drawn_with(within, between):
    rng = np.random.default_rng([int(within * 8), 37])
    fits = [fit_tempered(PRIOR, *draw_trial(rng, within, between * 2.0)[:2]) for _ in range(60)]
    # the prior says within 1, between 2: the truth is within x `within`, between x `between`;
    # the median choice within two grid steps (a factor of 2.5) of it
    step = np.log(WITHIN_SCALES[1] / WITHIN_SCALES[0])
    assert abs(np.median(np.log([f.within for f in fits])) - np.log(within)) <= 2 * step
    step = np.log(BETWEEN_SCALES[1] / BETWEEN_SCALES[0])
    assert abs(np.median(np.log([f.between for f in fits])) - np.log(between)) <= 2 * step


def _calibration(rng, structured: bool, trials: int = 400):
    """(ECE, accuracy, mean confidence) of the untempered and the tempered posterior, and the
    median learning rate, over trials of 10 touches in unequal counts."""
    tempered, plain, matches, rates = [], [], [], []
    for _ in range(trials):
        counts = 1 + np.bincount(rng.integers(0, 4, 6), minlength=4)
        if structured:
            touches, reference, match = structured_trial(rng, counts)
            fit = fit_tempered(WIDE_PRIOR, touches, reference)
        else:
            touches, reference, match = draw_trial(rng, 1.0, 2.0, counts)
            fit = fit_tempered(PRIOR, touches, reference)
        tempered.append(fit.posterior)
        plain.append(_softmax(fit.log_evidence))
        matches.append(match)
        rates.append(fit.rate_weights @ np.log(LEARNING_RATES))
    out = []
    for p in (np.array(plain), np.array(tempered)):
        right = p.argmax(axis=1) == np.array(matches)
        out.append((expected_calibration_error(p.max(axis=1), right), float(right.mean()),
                    float(p.max(axis=1).mean())))
    return out, float(np.exp(np.median(rates)))


def test_on_the_models_own_touches_the_learning_rate_stays_near_one():
    (plain, tempered), rate = _calibration(np.random.default_rng(38), structured=False)
    assert 0.5 <= rate <= 2.0, rate
    # both calibrated: 400 answers show about 0.03-0.04 by chance (calibrated_ece)
    assert plain[0] < 0.07 and tempered[0] < 0.07, (plain, tempered)


def test_on_touches_unlike_the_models_the_learning_rate_falls_and_mends_the_confidence():
    (plain, tempered), rate = _calibration(np.random.default_rng(39), structured=True)
    # the test has power: the model's own evidence is far too sure there ...
    assert plain[2] > plain[1] + 0.1 and plain[0] > 0.1, plain
    # ... the learning rate falls well below 1, the tempered posterior's mean confidence is
    # within 6 points of its accuracy (0-4 points under it over seeds 40-45), and its ECE is
    # lower
    assert rate < 0.5, rate
    assert abs(tempered[2] - tempered[1]) < 0.06, tempered
    assert tempered[0] < plain[0], (plain, tempered)


def test_the_draws_average_to_the_posterior():
    rng = np.random.default_rng(5)
    touches, reference, _ = structured_trial(rng, counts=(3, 1, 2, 2), references=2)
    fit = fit_tempered(WIDE_PRIOR, touches, reference)
    assert LEARNING_RATES[fit.rate_weights.argmax()] < 0.9  # tempered: the IPF step matters
    draws = tempered_posterior_draws(WIDE_PRIOR, touches, reference, 500, rng)
    assert draws.shape == (500, 4) and np.allclose(draws.sum(axis=1), 1.0)
    assert np.allclose(draws.mean(axis=0), fit.posterior, atol=1e-8)
    assert draws.std(axis=0).max() > 0.01  # the draws still differ: the model's uncertainty
