"""The PLDA few-shot learner: its evidence against brute force, its draws, its prior, its file."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from robot.model.plda import (
    FabricPrior,
    fit_prior,
    log_evidence,
    match_posterior,
    posterior_draws,
    systematic_sample,
)
from robot.model.registry import ModelError


def brute_log_evidence(psi, groups_by_hypothesis, kappa=1.0):
    """log p(D | h) from the joint normal of every group's touches (nu = inf), dimension by
    dimension: a group of n touches is N(0, kappa I + psi 11^T)."""
    out = []
    for groups in groups_by_hypothesis:
        total = 0.0
        for y in groups:
            n = len(y)
            for d in range(y.shape[1]):
                cov = kappa * np.eye(n) + psi[d] * np.ones((n, n))
                total += stats.multivariate_normal(np.zeros(n), cov).logpdf(y[:, d])
        out.append(total)
    return np.array(out)


def brute_log_evidence_t(psi, nu, groups_by_hypothesis, kappa=1.0):
    """The same with a per-dimension scale s ~ Inv-Gamma(nu/2, kappa nu/2) integrated
    numerically: given s a group is N(0, s (I + psi / kappa 11^T))."""
    out = []
    for groups in groups_by_hypothesis:
        total = 0.0
        for d in range(groups[0].shape[1]):
            def joint(s, d=d, groups=groups):
                dens = stats.invgamma(nu / 2, scale=kappa * nu / 2).pdf(s)
                for y in groups:
                    n = len(y)
                    cov = s * (np.eye(n) + psi[d] / kappa * np.ones((n, n)))
                    dens *= stats.multivariate_normal(np.zeros(n), cov).pdf(y[:, d])
                return dens
            value, _ = integrate.quad(joint, 0, np.inf, limit=200)
            total += math.log(value)
        out.append(total)
    return np.array(out)


def layout(rng, d=3, counts=(1, 2, 1, 3), k=2, psi=None):
    psi = np.full(d, 4.0) if psi is None else psi
    means = rng.normal(0, np.sqrt(psi), (4, d))
    comparisons = [means[i] + rng.normal(0, 1, (n, d)) for i, n in enumerate(counts)]
    reference = means[1] + rng.normal(0, 1, (k, d))
    return psi, comparisons, reference


def hypotheses(comparisons, reference):
    return [[np.vstack([c, reference]) if i == h else c for i, c in enumerate(comparisons)]
            for h in range(len(comparisons))]


def identity_prior(psi, nu=math.inf, kappa=1.0):
    d = len(psi)
    return FabricPrior(centre=np.zeros(d), projection=np.eye(d), between=psi, nu=nu,
                       spread=kappa)


@pytest.mark.parametrize("kappa", [1.0, 2.5])
def test_gaussian_evidence_is_the_joint_normal_of_each_hypothesis(kappa):
    psi, comparisons, reference = layout(np.random.default_rng(1))
    got = log_evidence(identity_prior(psi, kappa=kappa), comparisons, reference)
    want = brute_log_evidence(psi, hypotheses(comparisons, reference), kappa)
    np.testing.assert_allclose(got - got[0], want - want[0], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("kappa", [1.0, 3.0])
def test_student_t_evidence_is_the_scale_integrated_numerically(kappa):
    psi, comparisons, reference = layout(np.random.default_rng(2), d=2, counts=(2, 1, 1, 2))
    got = log_evidence(identity_prior(psi, nu=5.0, kappa=kappa), comparisons, reference)
    want = brute_log_evidence_t(psi, 5.0, hypotheses(comparisons, reference), kappa)
    np.testing.assert_allclose(got - got[0], want - want[0], rtol=1e-6, atol=1e-6)


def test_reference_touches_combine_as_evidence_not_as_an_average():
    # two reference touches of the match: the posterior is the product rule's, sharper than
    # either touch alone, and not the average of the two single-touch posteriors
    psi, comparisons, reference = layout(np.random.default_rng(3), k=2, psi=np.full(3, 1.0))
    prior = identity_prior(psi)
    both = match_posterior(prior, comparisons, reference)
    single = [match_posterior(prior, comparisons, reference[[j]]) for j in range(2)]
    want = np.exp(brute_log_evidence(psi, hypotheses(comparisons, reference)))
    np.testing.assert_allclose(both, want / want.sum(), rtol=1e-9)
    assert not np.allclose(both, np.mean(single, axis=0), atol=1e-3)


def test_fewer_touches_widen_the_predictive():
    # one touch of a comparison at the reference's place is weaker evidence than five there
    psi = np.full(2, 4.0)
    prior = identity_prior(psi)
    reference = np.array([[1.0, 1.0]])
    far = [np.full((1, 2), -3.0)] * 3
    one = match_posterior(prior, [np.array([[1.0, 1.0]]), *far], reference)[0]
    five = match_posterior(prior, [np.ones((5, 2)), *far], reference)[0]
    assert 0.5 < one < five < 1.0


def test_the_draws_average_to_the_exact_posterior():
    rng = np.random.default_rng(4)
    psi, comparisons, reference = layout(rng, psi=np.full(3, 0.8))  # a hard, uncertain layout
    for nu, kappa in ((math.inf, 1.0), (6.0, 1.0), (6.0, 3.0)):
        prior = identity_prior(psi, nu, kappa)
        exact = match_posterior(prior, comparisons, reference)
        draws = posterior_draws(prior, comparisons, reference, 20000, rng)
        assert draws.shape == (20000, 4)
        np.testing.assert_allclose(draws.sum(axis=1), 1.0)
        np.testing.assert_allclose(draws.mean(axis=0), exact, atol=0.01)


def test_systematic_sampling_gives_each_hypothesis_its_share():
    rng = np.random.default_rng(5)
    weights = np.array([0.52, 0.3, 0.17, 0.01])
    for _ in range(20):
        counts = np.bincount(systematic_sample(weights, 50, rng), minlength=4)
        assert np.all(np.abs(counts - 50 * weights) < 1.0 + 1e-9)


def test_fit_prior_whitens_the_within_and_diagonalises_the_between_covariance():
    rng = np.random.default_rng(6)
    d, fabrics, touches = 4, 400, 10
    mix = rng.normal(size=(d, d))
    within = mix @ mix.T + np.eye(d)
    between = np.diag([9.0, 4.0, 1.0, 0.25])
    means = rng.multivariate_normal(np.zeros(d), between, fabrics)
    x = np.repeat(means, touches, axis=0) + rng.multivariate_normal(
        np.zeros(d), within, fabrics * touches)
    prior = fit_prior(x + 5.0, np.repeat(np.arange(fabrics), touches), dims=d, shrinkage=0.0)
    a = prior.projection
    np.testing.assert_allclose(a @ within @ a.T, np.eye(d), atol=0.08)
    np.testing.assert_allclose(a @ between @ a.T, np.diag(prior.between), atol=0.35)
    sample_means = (x + 5.0).reshape(fabrics, touches, d).mean(axis=1)
    np.testing.assert_allclose(prior.centre, sample_means.mean(axis=0), atol=1e-9)
    # the between-fabric variances are the generalised eigenvalues, largest first
    want = np.sort(np.linalg.eigvals(np.linalg.solve(within, between)).real)[::-1]
    np.testing.assert_allclose(prior.between, want, rtol=0.15)


def test_a_posterior_is_calibrated_when_the_model_is_true():
    # layouts drawn from the model itself: of the answers given with confidence p, a
    # fraction p is right (expected calibration error near 0)
    rng = np.random.default_rng(7)
    psi = np.full(4, 0.6)
    prior = identity_prior(psi, 8.0)
    confidence, correct = [], []
    for _ in range(3000):
        scale = stats.invgamma(4.0, scale=4.0).rvs(size=4, random_state=rng)
        means = rng.normal(0, np.sqrt(scale * psi), (4, 4))
        match = rng.integers(4)
        comparisons = [means[i] + rng.normal(0, np.sqrt(scale), (2, 4)) for i in range(4)]
        reference = means[match] + rng.normal(0, np.sqrt(scale), (1, 4))
        p = match_posterior(prior, comparisons, reference)
        confidence.append(p.max())
        correct.append(float(np.argmax(p) == match))
    confidence, correct = np.array(confidence), np.array(correct)
    bins = np.minimum((confidence * 10).astype(int), 9)
    ece = sum(abs(correct[bins == b].mean() - confidence[bins == b].mean()) * np.mean(bins == b)
              for b in np.unique(bins))
    assert 0.4 < correct.mean() < 0.9  # neither trivial nor hopeless
    assert ece < 0.03


def test_a_prior_file_round_trips_and_a_foreign_file_is_one_line(tmp_path):
    prior = FabricPrior(np.zeros(3), np.eye(2, 3), np.array([2.0, 1.0]), 7.0, 2.5,
                        card={"trunk_sha256": "ab", "rotations": 10})
    path = tmp_path / "t.prior.npz"
    prior.save(path)
    back = FabricPrior.load(path)
    np.testing.assert_array_equal(back.projection, prior.projection)
    assert back.nu == 7.0 and back.spread == 2.5 and back.card["rotations"] == 10
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelError, match=r"bad.npz: not a tart fabric prior") as error:
        FabricPrior.load(tmp_path / "bad.npz")
    assert "\n" not in str(error.value)
    with pytest.raises(ModelError, match="no such fabric prior file"):
        FabricPrior.load(tmp_path / "none.npz")
    np.savez(tmp_path / "other.npz", centre=np.zeros(3))
    with pytest.raises(ModelError, match="not a tart fabric prior"):
        FabricPrior.load(tmp_path / "other.npz")
