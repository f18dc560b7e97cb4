"""Logistic mixed models with crossed random intercepts, fitted as lme4's ``glmer`` fits them.

A binary outcome ``y`` with fixed effects ``X β`` and random intercepts of one
or more groupings (crossed or nested), each on the rows it applies to::

    logit P(y_i = 1) = x_i β + Σ_k on_k(i) · b_k[level_k(i)],   b_k ~ Normal(0, σ_k²)

(``on_k(i)`` is 1 where term ``k`` applies: a participant's ability applies to
the participant's trials, not to the robot's trials matched to them). The fit is
the maximum of the Laplace approximation of the marginal likelihood, as
``lme4::glmer(..., family = binomial, nAGQ = 1)`` computes it (Bates, Mächler,
Bolker & Walker 2015, *J. Statistical Software* 67(1), section 5 of the
``lme4`` vignette for GLMMs): for given ``(σ, β)`` the conditional modes of the
spherical random effects ``u`` (``b = σ u``) are found by penalised iteratively
reweighted least squares, and the deviance is

    −2 log L ≈ Σ_i d_i(η̂_i) + ‖û‖² + log det(Λ Zᵀ W Z Λ + I),

``d_i`` the binomial deviance residuals, ``W`` the weights ``μ(1 − μ)`` at the
mode. Like ``glmer``, the optimum is found in two stages: ``σ`` alone with
``β`` inside the penalised least squares (``nAGQ = 0``), then ``(σ, β)``
together on the Laplace deviance. The covariance of the estimates is twice the
inverse of the finite-difference Hessian of the deviance over ``(σ, β)``
(``vcov(fit, use.hessian = TRUE)``, glmer's default), so the fixed effects'
standard errors carry the uncertainty of the variances.

The model matrices are built from level codes, never as dense indicator
matrices: ``Zᵀ W Z`` is a few ``numpy.bincount`` calls, and a study's model
(two variances per participant, one per layout: q ≈ 100 random effects) fits
in tens of milliseconds. ``tests/analysis/test_glmm.py`` checks the fits
against ``lme4`` on committed fixture data; :mod:`analysis.glmm.mixed` builds the
participants-against-a-strategy model on it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize
from scipy.special import expit

__all__ = ["GlmmFit", "Intercepts", "fit_logistic_glmm"]


@dataclass(frozen=True)
class Intercepts:
    """A random-intercept term: one intercept per level of a grouping, on the rows it applies to.

    Parameters
    ----------
    name : str
        The term's name (e.g. ``participant``).
    codes : numpy.ndarray of int
        Each row's level, ``0 .. n_levels − 1`` (any value on rows the term does not
        apply to).
    n_levels : int
        Number of levels.
    on : numpy.ndarray of float, optional
        1 on the rows the term applies to, 0 elsewhere (default: every row).
    """

    name: str
    codes: np.ndarray
    n_levels: int
    on: np.ndarray | None = None


@dataclass(frozen=True)
class GlmmFit:
    """A fitted logistic mixed model (see :func:`fit_logistic_glmm`).

    Attributes
    ----------
    names : tuple of str
        Fixed-effect names, in the order of ``beta``.
    beta : numpy.ndarray
        Fixed effects (log-odds).
    vcov : numpy.ndarray
        Their covariance (glmer's ``vcov``, from the Hessian of the deviance).
    terms : tuple of str
        Random-effect term names, in the order of ``sd``.
    sd : numpy.ndarray
        Random-intercept SDs (log-odds scale).
    covariance : numpy.ndarray
        Covariance of ``(sd, beta)`` jointly, ``2 H⁻¹``; rows and columns of an SD on
        its boundary (0) are 0: it is held fixed.
    deviance : float
        Laplace approximation of ``−2 log L`` (glmer's ``deviance``, ``-2 * logLik``).
    modes : dict of str to numpy.ndarray
        The conditional modes of each term's intercepts (glmer's ``ranef``).
    n_obs : int
        Rows fitted.
    singular : tuple of str
        Terms whose SD is estimated at 0 (glmer's "boundary (singular) fit").
    """

    names: tuple[str, ...]
    beta: np.ndarray
    vcov: np.ndarray
    terms: tuple[str, ...]
    sd: np.ndarray
    covariance: np.ndarray
    deviance: float
    modes: dict[str, np.ndarray] = field(repr=False)
    n_obs: int = 0
    singular: tuple[str, ...] = ()

    @property
    def se(self) -> np.ndarray:
        """Standard errors of ``beta``."""
        return np.sqrt(np.diag(self.vcov))

    @property
    def loglik(self) -> float:
        """The Laplace log-likelihood (glmer's ``logLik``)."""
        return -self.deviance / 2


_BOUNDARY = 1e-4
"""An SD estimated below this (log-odds) is on the boundary: the term is singular (lme4's
``isSingular`` tolerance)."""


class _Model:
    """The Laplace deviance of one data set and its gradient in (σ, β).

    Row ``i``'s random effects sit at columns ``idx[i, k]`` of ``u`` (one per term, with
    weight ``on[i, k]``), so ``Z Λ u`` is a gather and ``Zᵀ r`` a ``bincount``. The
    conditional modes are warm-started from the previous call.
    """

    def __init__(self, y: np.ndarray, x_fixed: np.ndarray, terms: Sequence[Intercepts]) -> None:
        self.y = np.asarray(y, dtype=np.float64)
        self.x_fixed = np.asarray(x_fixed, dtype=np.float64)
        self.terms = list(terms)
        n, k = len(self.y), len(self.terms)
        if self.x_fixed.ndim != 2 or self.x_fixed.shape[0] != n:
            raise ValueError(f"x_fixed must have one row per outcome ({n}), not "
                             f"{self.x_fixed.shape}")
        if not np.isin(self.y, (0.0, 1.0)).all():
            raise ValueError("outcomes must be 0 or 1")
        codes = [np.asarray(t.codes, dtype=np.int64) for t in self.terms]
        on = [np.ones(n) if t.on is None else np.asarray(t.on, dtype=np.float64)
              for t in self.terms]
        self.sizes = np.array([int(t.n_levels) for t in self.terms], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum(self.sizes)]).astype(np.int64)
        self.q = int(self.offsets[-1])
        for c, o, size, term in zip(codes, on, self.sizes, self.terms, strict=True):
            if len(c) != n or len(o) != n:
                raise ValueError(f"term {term.name!r}: one level code per outcome")
            used = c[o != 0]
            if used.size and (used.min() < 0 or used.max() >= size):
                raise ValueError(f"term {term.name!r}: level codes must be 0..{size - 1}")
        self.idx = np.column_stack([self.offsets[j] + np.where(on[j] != 0, codes[j], 0)
                                    for j in range(k)])
        self.on = np.column_stack(on)
        pairs = [(a, b) for a in range(k) for b in range(k)]
        self.pair_flat = np.concatenate([self.idx[:, a] * self.q + self.idx[:, b]
                                         for a, b in pairs])
        self.pair_on = np.concatenate([self.on[:, a] * self.on[:, b] for a, b in pairs])
        self.u = np.zeros(self.q)

    def z_times(self, b: np.ndarray) -> np.ndarray:
        """``Z b`` (one value per row)."""
        return (self.on * b[self.idx]).sum(axis=1)

    def zt_times(self, r: np.ndarray) -> np.ndarray:
        """``Zᵀ r`` (one value per random effect)."""
        return np.bincount(self.idx.ravel(), weights=(self.on * r[:, None]).ravel(),
                           minlength=self.q)

    def ztwz(self, w: np.ndarray) -> np.ndarray:
        """``Zᵀ diag(w) Z``."""
        weights = self.pair_on * np.tile(w, len(self.pair_on) // len(w))
        return np.bincount(self.pair_flat, weights=weights,
                           minlength=self.q * self.q).reshape(self.q, self.q)

    @staticmethod
    def _residual_deviance(y: np.ndarray, eta: np.ndarray) -> float:
        # Σ -2 log p(y | eta) for 0/1 outcomes: 2 log(1 + exp(-(2y - 1) eta)), stable
        return float(2.0 * np.logaddexp(0.0, -(2.0 * y - 1.0) * eta).sum())

    def modes(self, theta: np.ndarray, beta: np.ndarray, tol: float = 1e-12,
              max_iter: int = 200) -> dict:
        """PIRLS: the conditional modes at (σ, β) and what the deviance needs there."""
        lam = np.repeat(np.asarray(theta, dtype=np.float64), self.sizes)
        offset = self.x_fixed @ beta
        u = self.u.copy()

        def penalised(v: np.ndarray) -> float:
            return self._residual_deviance(self.y, offset + self.z_times(lam * v)) + v @ v

        current = penalised(u)
        for _ in range(max_iter):
            mu = expit(offset + self.z_times(lam * u))
            w = mu * (1 - mu)
            hess = lam[:, None] * self.ztwz(w) * lam[None, :] + np.eye(self.q)
            step = cho_solve(cho_factor(hess, lower=True), u - lam * self.zt_times(self.y - mu))
            t = 1.0
            while True:
                candidate = u - t * step
                value = penalised(candidate)
                if value <= current or t < 1e-10:
                    break
                t /= 2
            change = current - value
            if value <= current:
                u, current = candidate, value
            if change <= tol * (1.0 + abs(current)) or float(np.abs(t * step).max()) < 1e-10:
                break
        self.u = u
        eta = offset + self.z_times(lam * u)
        mu = expit(eta)
        w = mu * (1 - mu)
        hess = lam[:, None] * self.ztwz(w) * lam[None, :] + np.eye(self.q)
        chol = np.linalg.cholesky(hess)
        return {"u": u, "lam": lam, "mu": mu, "w": w, "chol": chol, "penalised": current,
                "logdet": 2.0 * float(np.log(np.diag(chol)).sum())}

    def deviance(self, theta: np.ndarray, beta: np.ndarray) -> float:
        """The Laplace deviance at (σ, β) (glmer's ``nAGQ = 1`` objective)."""
        m = self.modes(theta, beta)
        return m["penalised"] + m["logdet"]

    def deviance_and_gradient(self, params: np.ndarray) -> tuple[float, np.ndarray]:
        """The Laplace deviance at ``params = (σ, β)`` and its gradient.

        The gradient is the total derivative through the modes: with ``A = Z Λ``,
        ``H = Aᵀ W A + I`` and ``s_i = (A H⁻¹ Aᵀ)_ii``, ``d log det H / dφ`` has a
        direct part ``tr(H⁻¹ ∂H/∂φ)`` and a part through ``dû/dφ = −H⁻¹ ∂F/∂φ``
        (``F = u − Aᵀ(y − μ)``, zero at the mode); the penalised deviance needs only
        its direct part (the mode minimises it).
        """
        k = len(self.terms)
        theta, beta = params[:k], params[k:]
        m = self.modes(theta, beta)
        u, lam, mu, w = m["u"], m["lam"], m["mu"], m["w"]
        r = self.y - mu
        dw = w * (1 - 2 * mu)
        hinv = cho_solve((m["chol"], True), np.eye(self.q))
        c = self.on * np.asarray(theta)[None, :]                 # A's entries, row by row
        block = hinv[self.idx[:, :, None], self.idx[:, None, :]]  # (n, k, k)
        s = np.einsum("na,nab,nb->n", c, block, c)
        cross = np.einsum("na,nab->nb", c, block) * self.on        # (A H⁻¹ B_kᵀ)_ii
        v = hinv @ (lam * self.zt_times(dw * s))
        av = self.z_times(lam * v)
        grad_beta = self.x_fixed.T @ (-2 * r + dw * s - w * av)
        a = self.on * u[self.idx]                                 # ∂η/∂θ_k
        bv = self.on * v[self.idx]
        grad_theta = (-2 * r[:, None] * a + 2 * w[:, None] * cross
                      + (dw * s)[:, None] * a + r[:, None] * bv
                      - (av * w)[:, None] * a).sum(axis=0)
        return m["penalised"] + m["logdet"], np.concatenate([grad_theta, grad_beta])


def _hessian(gradient, x: np.ndarray, step: float = 1e-5) -> np.ndarray:
    """Central differences of the analytic gradient, symmetrised."""
    n = len(x)
    h = np.zeros((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = step * max(1.0, abs(x[i]))
        h[:, i] = (gradient(x + e) - gradient(x - e)) / (2 * e[i])
    return (h + h.T) / 2


def _glm_start(y: np.ndarray, x_fixed: np.ndarray) -> np.ndarray:
    """Logistic regression without random effects (a few IRLS steps): the start of β."""
    beta = np.zeros(x_fixed.shape[1])
    for _ in range(25):
        mu = expit(x_fixed @ beta)
        w = np.maximum(mu * (1 - mu), 1e-6)
        step = np.linalg.lstsq(x_fixed * np.sqrt(w)[:, None], (y - mu) / np.sqrt(w), rcond=None)[0]
        beta = np.clip(beta + step, -15, 15)
        if np.abs(step).max() < 1e-10:
            break
    return beta


def fit_logistic_glmm(y: np.ndarray, x_fixed: np.ndarray, terms: Sequence[Intercepts],
                      names: Sequence[str] | None = None, start_sd: float = 1.0
                      ) -> GlmmFit:
    """Fit a logistic mixed model with random intercepts by the Laplace approximation.

    Parameters
    ----------
    y : numpy.ndarray
        0/1 outcomes, one per row.
    x_fixed : numpy.ndarray, shape (n_rows, n_fixed)
        Fixed-effect model matrix (include the intercept column).
    terms : sequence of Intercepts
        The random-intercept terms (crossed or nested groupings).
    names : sequence of str, optional
        Fixed-effect names (default ``b0, b1, ...``).
    start_sd : float
        Starting SD of every term (glmer starts at 1).

    Returns
    -------
    GlmmFit

    Notes
    -----
    The Laplace deviance is minimised over (σ, β) by L-BFGS-B (σ ≥ 0) with its
    analytic gradient, from σ = ``start_sd`` and β of the logistic regression
    without random effects. glmer gets there in two stages (bobyqa over σ with
    β in the penalised least squares, then Nelder–Mead over both); the optimum,
    not the path, is what ``tests/analysis/test_glmm.py`` compares with lme4.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> person = np.repeat(np.arange(20), 30)
    >>> ability = rng.normal(0.5, 1.0, 20)
    >>> y = (rng.random(600) < expit(ability[person])).astype(float)
    >>> fit = fit_logistic_glmm(y, np.ones((600, 1)), [Intercepts("person", person, 20)])
    >>> fit.terms, bool(0.5 < fit.sd[0] < 1.6), fit.singular
    (('person',), True, ())
    """
    model = _Model(y, x_fixed, terms)
    p, k = model.x_fixed.shape[1], len(model.terms)
    names = tuple(names) if names is not None else tuple(f"b{i}" for i in range(p))
    if len(names) != p:
        raise ValueError(f"{len(names)} names for {p} fixed effects")
    start = np.concatenate([np.full(k, float(start_sd)), _glm_start(model.y, model.x_fixed)])
    result = minimize(model.deviance_and_gradient, start, jac=True, method="L-BFGS-B",
                      bounds=[(0.0, None)] * k + [(None, None)] * p,
                      options={"ftol": 1e-15, "gtol": 1e-8, "maxiter": 2000})
    params = result.x.copy()
    deviance, _ = model.deviance_and_gradient(params)
    modes_u = model.u.copy()
    # the deviance is even in each σ (a sign flip of its u), so the Hessian at σ = 0 is
    # taken as it stands and the boundary terms are held fixed
    hess = _hessian(lambda x: model.deviance_and_gradient(x)[1], params)
    model.u = modes_u
    sd, beta = params[:k], params[k:]
    free = np.concatenate([sd > _BOUNDARY, np.ones(p, dtype=bool)])
    covariance = np.zeros((k + p, k + p))
    sub = hess[np.ix_(free, free)]
    try:
        covariance[np.ix_(free, free)] = 2.0 * np.linalg.inv(sub)
    except np.linalg.LinAlgError:
        covariance[np.ix_(free, free)] = 2.0 * np.linalg.pinv(sub)
    b = np.repeat(sd, model.sizes) * modes_u
    modes = {t.name: b[model.offsets[i]:model.offsets[i + 1]]
             for i, t in enumerate(model.terms)}
    return GlmmFit(names=names, beta=beta, vcov=covariance[k:, k:],
                   terms=tuple(t.name for t in model.terms), sd=sd, covariance=covariance,
                   deviance=float(deviance), modes=modes, n_obs=len(model.y),
                   singular=tuple(t.name for t, s in zip(model.terms, sd, strict=True)
                                  if s <= _BOUNDARY))
