"""The mixed model solved by blocks (cost linear in the participants) is the dense fit.

:class:`analysis.glmm.laplace._BlockFactor` takes the per-participant intercepts, which
never share a row, as a diagonal block and the layouts (and sites) through their Schur
complement; from about 70 participants the report's fits use it. Here both ways fit
the same simulated studies (a participants-vs-robot model with layouts, and with
sites too) and must agree to rounding: the deviance, the fixed effects, the SDs, and
the standard errors (these from a finite-difference Hessian, within 1e-3 relative).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import expit

from analysis.glmm.laplace import _BlockFactor, _DenseFactor, _Model, fit_logistic_glmm
from analysis.glmm.mixed import mixed_terms


def study(n: int, layouts: int, sites: int, seed: int):
    rng = np.random.default_rng(seed)
    unit = np.repeat(np.arange(n), 2 * layouts)
    layout = np.tile(np.repeat(np.arange(layouts), 2), n)
    robot = np.tile([0.0, 1.0], n * layouts)
    ability = rng.normal(0.7, 0.8, n)
    difficulty = rng.normal(0.0, 0.5, layouts)
    eta = np.where(robot == 1, 1.8, ability[unit]) + difficulty[layout]
    shared = [("layout", layout, layouts)]
    if sites:
        site = unit % sites
        eta = eta + rng.normal(0.0, 0.4, sites)[site]
        shared.append(("site", site, sites))
    y = (rng.random(len(eta)) < expit(eta)).astype(float)
    return y, np.column_stack([np.ones(len(y)), robot]), mixed_terms(robot, unit, n, shared)


@pytest.mark.parametrize(("n", "layouts", "sites", "seed"), [(12, 8, 0, 1), (40, 16, 3, 2),
                                                             (90, 32, 2, 3)])
def test_the_block_fit_is_the_dense_fit(n, layouts, sites, seed):
    y, x, terms = study(n, layouts, sites, seed)
    dense = fit_logistic_glmm(y, x, terms, block_from=10**9)
    block = fit_logistic_glmm(y, x, terms, block_from=0)
    assert block.deviance == pytest.approx(dense.deviance, abs=1e-8)
    np.testing.assert_allclose(block.beta, dense.beta, atol=1e-7)
    np.testing.assert_allclose(block.sd, dense.sd, atol=1e-7)
    np.testing.assert_allclose(block.se, dense.se, rtol=1e-3)
    assert block.singular == dense.singular


def test_block_solves_logdet_and_inverse_entries_are_the_dense_ones():
    y, x, terms = study(30, 8, 2, 4)
    model = _Model(y, x, terms, block_from=0)
    assert model.split == 60  # the two per-participant terms lead; layouts and sites after
    rng = np.random.default_rng(5)
    lam = np.repeat([0.9, 0.4, 0.6, 0.3], model.sizes)
    w = rng.uniform(0.05, 0.25, len(y))
    block = model.factor(lam, w)
    assert isinstance(block, _BlockFactor)
    hess = lam[:, None] * model.ztwz(w) * lam[None, :] + np.eye(model.q)
    dense = _DenseFactor(hess)
    assert block.logdet == pytest.approx(dense.logdet, abs=1e-9)
    r = rng.normal(size=model.q)
    np.testing.assert_allclose(block.solve(r), np.linalg.solve(hess, r), atol=1e-10)
    want = np.linalg.inv(hess)[model.idx[:, :, None], model.idx[:, None, :]]
    got = block.row_blocks(model.idx, model.lead)
    live = (model.on[:, :, None] != 0) & (model.on[:, None, :] != 0)
    np.testing.assert_allclose(got[live], want[live], atol=1e-10)


def test_any_order_of_terms_gives_the_dense_fit_and_one_term_stays_dense():
    y, x, terms = study(30, 8, 0, 6)
    crossed = [terms[2], terms[0], terms[1]]  # the layouts lead: a diagonal block as well
    assert _Model(y, x, crossed, block_from=0).split == 8
    dense = fit_logistic_glmm(y, x, crossed, block_from=10**9)
    block = fit_logistic_glmm(y, x, crossed, block_from=0)
    np.testing.assert_allclose(block.beta, dense.beta, atol=1e-7)
    np.testing.assert_allclose(block.sd, dense.sd, atol=1e-7)
    assert _Model(y, x, terms[2:], block_from=0).split == 0  # nothing to split from
