"""A few-shot learner in the trunk's feature space: PLDA with a Student-t scale (``model: plda``).

The MC-dropout head (:mod:`robot.model.learner`) learns each trial's four fabrics by
training a layer with Adam on 4-10 touches, and its uncertainty comes from dropout masks.
The trunk's features hold more than that head recovers: measured on fabrics of families
no trunk saw, a nearest-centroid rule on the same features beats it at YOTO's touches,
and an oracle that knows each fabric's spread does far better (docs/robot-plda.md,
"the task's ceiling on unseen families"). What the head lacks is what the catalogue
already teaches: how touches of *one* fabric vary (pose, depth, which patch) and how
fabrics differ. This learner learns both before any trial and does exact Bayesian
inference in the trial.

**The model**: probabilistic linear discriminant analysis, the two-covariance model of
few-shot verification (Ioffe 2006, "Probabilistic linear discriminant analysis"; Prince
& Elder 2007), with a per-dimension scale that makes its predictive a Student t. A
touch's trunk feature ``x`` (the mean over ``rotations`` evenly spaced rotated copies, see
:func:`rotation_features`) is mapped to ``y = A (x - c)``, coordinates in which the
catalogue's within-fabric covariance is the identity and its between-fabric covariance is
``diag(psi)`` (:func:`fit_prior`: the generalised eigenvectors of the two covariances).
Per dimension ``d``:

- ``s_d ~ Inv-Gamma(nu / 2, kappa nu / 2)``: how far this trial's fabrics spread, centred
  on ``kappa`` times the catalogue's (``nu = inf``: ``s_d = kappa``, a Gaussian model);
- ``mu_fd | s_d ~ N(0, s_d psi_d / kappa)``: the mean of fabric ``f``;
- ``y_d | mu_f, s_d ~ N(mu_fd, s_d)``: one touch of fabric ``f``.

``A``, ``c``, ``psi``, ``nu`` and ``kappa`` are a :class:`FabricPrior`, learned from synthetic
touches of the catalogue's families (never the trial's fabrics; ``tart robot prior``,
:mod:`robot.training.fabric_prior`). A trial's hypotheses are ``h = 1..4``, "comparison
``h`` is the reference's fabric": under ``h`` the reference touches join comparison ``h``'s
touches as one fabric's group. With a group's ``n_g`` touches, mean ``m_g`` and
within-group scatter ``W_g`` (per dimension), its quadratic form is
``q_g = W_g + n_g m_g^2 / (1 + n_g psi')`` with ``psi' = psi / kappa``, and over every group,
``N`` touches in all::

    log p(D | h) = sum_d [ -1/2 sum_g log(1 + n_g psi'_d)
                           - (nu + N) / 2 log(kappa nu / 2 + Q_hd / 2) ]

up to a constant, ``Q_hd = sum_g q_gd`` (``nu = inf``: ``-Q_hd / (2 kappa)`` for the last term).
The match posterior ``P(h | D)`` is its softmax (:func:`log_evidence`,
:func:`match_posterior`). Every reference touch enters as evidence of the same fabric
(their likelihoods multiply, given the fabric's mean); fewer touches of a comparison
leave its mean less certain (``psi / (1 + n psi)``), so its predictive is wider.

**The draws.** The strategies read ``probs[m, k, i]`` (:mod:`robot.strategies.base`), where
each ``m`` was a dropout mask. Here each ``m`` is a draw of the model from its posterior
(:func:`posterior_draws`): a match ``h_m ~ P(h | D)`` (systematic sampling: each
hypothesis gets its share of the draws to within one), then the scales and the four
fabric means from their conditional posteriors given ``h_m`` (closed form), and
``probs[m, 0, i] = P(i | reference touches, theta_m)``, the match posterior were the model
``theta_m``. By the tower property their mean over ``m`` is ``P(i | D)``, so the decision
rule (the mean over draws) is the posterior up to the draws' noise, and the spread over
draws is the model's uncertainty, which only comparison touches reduce (BALD's
``I(M; theta)``). All reference touches are combined in the one view ``k = 0``, as
evidence; the draws' mean entropy is then the reference's part of the uncertainty
(the EIG strategy values a reference touch by it).

Examples
--------
>>> rng = np.random.default_rng(0)
>>> prior = FabricPrior(centre=np.zeros(3), projection=np.eye(3), between=np.full(3, 9.0))
>>> means = rng.normal(0, 3, (4, 3))               # four fabrics, psi = 9
>>> touches = [means[i] + rng.normal(0, 1, (2, 3)) for i in range(4)]
>>> reference = means[2] + rng.normal(0, 1, (1, 3))  # comparison 3 is the match
>>> match_posterior(prior, touches, reference).round(3).tolist()
[0.0, 0.0, 1.0, 0.0]
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor

from robot.model.registry import ModelError, model_spec
from robot.model.trunks import prior_path

__all__ = ["PRIOR_FORMAT", "FabricPrior", "PldaLearner", "batch_match_posterior", "fit_prior",
           "log_evidence",
           "match_posterior", "posterior_draws", "prior_path", "rotation_angles",
           "rotation_features", "systematic_sample"]

PRIOR_FORMAT = "tart-fabric-prior-1"
"""The ``format`` of a prior file's card."""


# --------------------------------------------------------------------------- the prior


@dataclass(frozen=True)
class FabricPrior:
    """What the learner knows before a trial: the prior coordinates and spreads.

    Attributes
    ----------
    centre : numpy.ndarray
        ``c``, ``[D]``: the mean of the catalogue's fabric means in trunk features.
    projection : numpy.ndarray
        ``A``, ``[d, D]``: trunk features to prior coordinates, in which the within-fabric
        covariance is the identity.
    between : numpy.ndarray
        ``psi``, ``[d]``: the between-fabric variance of each prior coordinate.
    nu : float
        Degrees of freedom of the per-dimension scale (``inf``: Gaussian).
    spread : float
        ``kappa``: how much more a trial's touches of one fabric are expected to spread than
        the catalogue's (the scale's prior centre; fabrics of an unseen family spread more
        in the catalogue's directions than the catalogue's own fabrics do).
    card : dict
        How it was made: the trunk's SHA-256, the feature recipe (``rotations``,
        ``input_size``, ``background``), the touches, the hyper-parameters and how they
        were chosen.
    """

    centre: np.ndarray
    projection: np.ndarray
    between: np.ndarray
    nu: float = math.inf
    spread: float = 1.0
    card: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        d, big_d = np.shape(self.projection)
        if np.shape(self.centre) != (big_d,) or np.shape(self.between) != (d,):
            raise ModelError(f"fabric prior: centre {np.shape(self.centre)}, projection "
                             f"{np.shape(self.projection)} and between "
                             f"{np.shape(self.between)} do not fit")
        if not (np.all(np.isfinite(self.projection)) and np.all(np.isfinite(self.centre))
                and np.all(np.isfinite(self.between)) and np.all(self.between > 0)):
            raise ModelError("fabric prior: non-finite values, or a between-fabric variance "
                             "that is not positive")
        if not self.nu > 0:
            raise ModelError(f"fabric prior: nu must be > 0 (inf: Gaussian), got {self.nu}")
        if not (math.isfinite(self.spread) and self.spread > 0):
            raise ModelError(f"fabric prior: spread must be finite and > 0, got {self.spread}")

    @property
    def dims(self) -> int:
        """``d``, the prior coordinates."""
        return len(self.between)

    def coordinates(self, features: np.ndarray) -> np.ndarray:
        """Trunk features ``[n, D]`` → prior coordinates ``[n, d]``."""
        return (np.asarray(features, dtype=np.float64) - self.centre) @ self.projection.T

    def save(self, path: str | Path) -> None:
        """Write the prior as ``.npz`` (arrays and the card as JSON; no pickles), atomically."""
        import io

        from protocols.atomic import atomic_write_bytes

        buffer = io.BytesIO()
        card = dict(self.card, format=PRIOR_FORMAT, nu=_nu_text(self.nu),
                    spread=float(self.spread))
        np.savez(buffer, centre=self.centre, projection=self.projection, between=self.between,
                 card=np.array(json.dumps(card, sort_keys=True)))
        atomic_write_bytes(Path(path), buffer.getvalue())

    @classmethod
    def load(cls, path: str | Path) -> FabricPrior:
        """Read a :meth:`save` file; anything else is a one-line :class:`ModelError`."""
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"{path}: no such fabric prior file (tart robot prior writes one "
                             "beside a trunk)")
        stat = path.stat()
        return _read_prior(str(path.resolve()), stat.st_mtime_ns, stat.st_size)


def _nu_text(nu: float) -> str | float:
    return "inf" if math.isinf(nu) else float(nu)


@functools.lru_cache(maxsize=16)
def _read_prior(path: str, mtime_ns: int, size: int) -> FabricPrior:
    try:
        with np.load(path, allow_pickle=False) as blob:
            card = json.loads(str(blob["card"]))
            arrays = {k: np.array(blob[k], dtype=np.float64)
                      for k in ("centre", "projection", "between")}
    except (OSError, ValueError, KeyError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ModelError(f"{path}: not a tart fabric prior ({first})") from None
    if not isinstance(card, dict) or card.get("format") != PRIOR_FORMAT:
        raise ModelError(f"{path}: not a tart fabric prior (format "
                         f"{card.get('format', '?') if isinstance(card, dict) else '?'})")
    try:
        prior = FabricPrior(nu=float(card.get("nu", "inf")), spread=float(card.get("spread", 1)),
                            card=card, **arrays)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{path}: {exc}") from None
    except ModelError as exc:
        raise ModelError(f"{path}: {exc}") from None
    return prior


def fit_prior(features: np.ndarray, fabrics: Sequence, *, dims: int, shrinkage: float,
              nu: float = math.inf, spread: float = 1.0,
              card: dict[str, Any] | None = None) -> FabricPrior:
    """Learn a :class:`FabricPrior` from touches of many fabrics.

    Parameters
    ----------
    features : numpy.ndarray
        ``[N, D]`` trunk features, one row per touch.
    fabrics : sequence
        The fabric of each row (every fabric at least two touches).
    dims : int
        ``d``, the prior coordinates kept: the directions of largest between- to
        within-fabric variance.
    shrinkage : float
        In [0, 1): the within-fabric covariance is shrunk towards its mean variance,
        ``(1 - shrinkage) S_w + shrinkage tr(S_w) / D I`` (Ledoit & Wolf's target): with
        a few hundred touches in hundreds of dimensions the sample covariance's smallest
        directions are too small, and the model would be sure where it should not be.
    nu : float
        The scale's degrees of freedom (``inf``: Gaussian).
    spread : float
        The scale's prior centre ``kappa`` (:class:`FabricPrior`).
    card : dict, optional
        Kept as the prior's card.

    Notes
    -----
    ``S_w`` is the pooled within-fabric covariance (``N - C`` degrees of freedom), ``S_b``
    the covariance of the fabric means less the part their own noise adds
    (``mean_f(1 / n_f) S_w``). With ``L`` the Cholesky factor of the shrunk ``S_w`` and
    ``U``, ``psi`` the eigenvectors and eigenvalues of ``L^-1 S_b L^-T`` (largest first),
    ``A = U[:, :d]^T L^-1``: then ``A S_w A^T = I`` and ``A S_b A^T = diag(psi)``. A
    ``psi`` below ``1e-3`` is raised to it (a direction along which the catalogue's
    fabrics do not differ tells nothing, and must not divide by zero).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> means = rng.normal(0, 2, (30, 5))
    >>> x = np.repeat(means, 6, axis=0) + rng.normal(0, 1, (180, 5))
    >>> prior = fit_prior(x, np.repeat(np.arange(30), 6), dims=5, shrinkage=0.0)
    >>> bool(np.allclose(np.cov(prior.coordinates(x - np.repeat(means, 6, axis=0)).T),
    ...                  np.eye(5), atol=0.3))
    True
    """
    x = np.asarray(features, dtype=np.float64)
    labels, index, counts = np.unique(np.asarray(fabrics), return_inverse=True,
                                      return_counts=True)
    n, big_d = x.shape
    if len(labels) < 2 or np.any(counts < 2):
        raise ValueError("fit_prior needs at least 2 fabrics of at least 2 touches each")
    if not 1 <= dims <= big_d:
        raise ValueError(f"dims must be in [1, {big_d}], got {dims}")
    if not 0.0 <= shrinkage < 1.0:
        raise ValueError(f"shrinkage must be in [0, 1), got {shrinkage}")
    means = np.zeros((len(labels), big_d))
    np.add.at(means, index, x)
    means /= counts[:, None]
    centre = means.mean(axis=0)
    residual = x - means[index]
    within = residual.T @ residual / (n - len(labels))
    within = ((1.0 - shrinkage) * within
              + shrinkage * np.trace(within) / big_d * np.eye(big_d))
    offsets = means - centre
    between = offsets.T @ offsets / (len(labels) - 1) - np.mean(1.0 / counts) * within
    cholesky = np.linalg.cholesky(within)
    whiten = np.linalg.inv(cholesky)
    values, vectors = np.linalg.eigh(whiten @ between @ whiten.T)
    order = np.argsort(values)[::-1][:dims]
    projection = vectors[:, order].T @ whiten
    return FabricPrior(centre=centre, projection=projection,
                       between=np.maximum(values[order], 1e-3), nu=float(nu),
                       spread=float(spread),
                       card=dict(card or {}, dims=int(dims), shrinkage=float(shrinkage)))


# --------------------------------------------------------------------------- inference


def _stats(y: np.ndarray, dims: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Count, mean and within-group scatter per dimension of touches ``[..., n, d]``."""
    y = np.asarray(y, dtype=np.float64)
    if y.shape[-2] == 0:
        lead = y.shape[:-2]
        return np.zeros(lead), np.zeros((*lead, dims)), np.zeros((*lead, dims))
    mean = y.mean(axis=-2)
    return (np.full(y.shape[:-2], float(y.shape[-2])), mean,
            ((y - mean[..., None, :]) ** 2).sum(axis=-2))


@dataclass(frozen=True)
class _Hypotheses:
    """Every hypothesis "comparison ``h`` is the match", over any leading (batch) dimensions.

    ``log_evidence [..., C]``; ``quadratic`` ``Q_h`` ``[..., C, d]``; per comparison its
    group alone (``n``, ``mean``) and joined with the reference touches (``joined_n``,
    ``joined_mean``); the reference's ``ref_n`` and ``ref_mean``.
    """

    log_evidence: np.ndarray
    quadratic: np.ndarray
    n: np.ndarray
    mean: np.ndarray
    joined_n: np.ndarray
    joined_mean: np.ndarray
    ref_n: np.ndarray
    ref_mean: np.ndarray
    total: np.ndarray


def _hypotheses(prior: FabricPrior, n: np.ndarray, mean: np.ndarray, scatter: np.ndarray,
                ref_n: np.ndarray, ref_mean: np.ndarray, ref_scatter: np.ndarray
                ) -> _Hypotheses:
    """The module docstring's ``log p(D | h)`` from the groups' statistics (``n [..., C]``,
    ``mean``, ``scatter`` ``[..., C, d]``; the reference's ``[...]``, ``[..., d]``)."""
    psi = prior.between / prior.spread
    if np.any(ref_n < 1):
        raise ValueError("no reference touch")

    def terms(count: np.ndarray, centre: np.ndarray, spread: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        shrink = 1.0 + count[..., None] * psi
        return spread + count[..., None] * centre ** 2 / shrink, 0.5 * np.log(shrink)

    r_n, r_mean = ref_n[..., None], ref_mean[..., None, :]
    joined_n = n + r_n
    joined_mean = (n[..., None] * mean + r_n[..., None] * r_mean) / joined_n[..., None]
    joined_scatter = (scatter + ref_scatter[..., None, :]
                      + (n * r_n / joined_n)[..., None] * (mean - r_mean) ** 2)
    q_alone, l_alone = terms(n, mean, scatter)
    q_joined, l_joined = terms(joined_n, joined_mean, joined_scatter)
    quadratic = q_alone.sum(axis=-2, keepdims=True) - q_alone + q_joined
    logdet = (l_alone.sum(axis=-2, keepdims=True) - l_alone + l_joined).sum(axis=-1)
    total = n.sum(axis=-1) + ref_n
    if math.isinf(prior.nu):
        evidence = -(logdet + 0.5 * quadratic.sum(axis=-1) / prior.spread)
    else:
        half = 0.5 * prior.nu
        evidence = -(logdet + (half + 0.5 * total[..., None])
                     * np.log(half * prior.spread + 0.5 * quadratic).sum(axis=-1))
    return _Hypotheses(evidence, quadratic, n, mean, joined_n, joined_mean, ref_n, ref_mean,
                       total)


def _from_touches(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                  reference: np.ndarray) -> _Hypotheses:
    d = prior.dims
    groups = [_stats(np.asarray(c, dtype=np.float64).reshape(-1, d), d) for c in comparisons]
    n, mean, scatter = (np.stack(part) for part in zip(*groups, strict=True))
    ref = _stats(np.asarray(reference, dtype=np.float64).reshape(-1, d), d)
    return _hypotheses(prior, n, mean, scatter, *ref)


def log_evidence(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                 reference: np.ndarray) -> np.ndarray:
    """``log p(D | h)`` of each hypothesis "comparison ``h`` is the match", up to a constant.

    Parameters
    ----------
    prior : FabricPrior
    comparisons : sequence of numpy.ndarray
        Per comparison, its touches in prior coordinates (``[n_i, d]``, ``n_i >= 0``).
    reference : numpy.ndarray
        The reference touches in prior coordinates (``[K, d]``, ``K >= 1``).

    Returns
    -------
    numpy.ndarray
        ``[len(comparisons)]`` (see the module docstring for the formula).
    """
    return _from_touches(prior, comparisons, reference).log_evidence


def _softmax(logits: np.ndarray, axis: int = -1) -> np.ndarray:
    z = np.exp(logits - logits.max(axis=axis, keepdims=True))
    return z / z.sum(axis=axis, keepdims=True)


def match_posterior(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                    reference: np.ndarray) -> np.ndarray:
    """``P(h | D)``, the exact match posterior (a uniform prior over the positions): ``[C]``."""
    return _softmax(log_evidence(prior, comparisons, reference))


def batch_match_posterior(prior: FabricPrior, comparisons: np.ndarray,
                          reference: np.ndarray) -> np.ndarray:
    """:func:`match_posterior` of many trials with the same touch counts at once.

    ``comparisons`` ``[T, C, n, d]`` and ``reference`` ``[T, K, d]`` in prior coordinates
    → ``[T, C]``.
    """
    d = prior.dims
    n, mean, scatter = _stats(comparisons, d)
    return _softmax(_hypotheses(prior, n, mean, scatter, *_stats(reference, d)).log_evidence)


def systematic_sample(weights: np.ndarray, draws: int, rng: np.random.Generator) -> np.ndarray:
    """``draws`` indices from ``weights`` by systematic sampling: index ``i`` appears
    ``floor`` or ``ceil`` of ``draws * weights[i]`` times (Kitagawa 1996), in random order.

    >>> rng = np.random.default_rng(0)
    >>> np.bincount(systematic_sample(np.array([0.5, 0.3, 0.2]), 10, rng)).tolist()
    [5, 3, 2]
    """
    weights = np.asarray(weights, dtype=np.float64)
    edges = np.cumsum(weights / weights.sum())
    points = (rng.random() + np.arange(draws)) / draws
    chosen = np.minimum(np.searchsorted(edges, points, side="right"), len(weights) - 1)
    return rng.permutation(chosen)


def posterior_draws(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                    reference: np.ndarray, draws: int, rng: np.random.Generator) -> np.ndarray:
    """Draws of the match posterior given a drawn model: ``[draws, C]`` (rows sum to 1).

    Draw ``m``: the match ``h_m`` (:func:`systematic_sample` of :func:`match_posterior`),
    per dimension the scale ``s ~ Inv-Gamma((nu + N) / 2, (kappa nu + Q_{h_m}) / 2)``
    (``kappa`` when ``nu = inf``), each fabric's mean
    ``mu_i ~ N(n psi' m / (1 + n psi'), s psi' / (1 + n psi'))`` (``psi' = psi / kappa``)
    from its group (comparison ``h_m``'s joined with the reference touches), then
    ``P(i | reference, theta_m) ∝ exp(-K sum_d (rbar_d - mu_id)^2 / (2 s_d))``.
    """
    hyp = _from_touches(prior, comparisons, reference)
    match = systematic_sample(_softmax(hyp.log_evidence), draws, rng)
    psi = prior.between / prior.spread
    c, d = hyp.n.shape[0], prior.dims
    if math.isinf(prior.nu):
        scale = np.full((draws, d), prior.spread)
    else:
        shape = 0.5 * (prior.nu + hyp.total)
        rate = 0.5 * (prior.nu * prior.spread + hyp.quadratic[match])  # [draws, d]
        scale = rate / rng.gamma(shape, 1.0, size=(draws, d))  # Inv-Gamma(shape, rate)
    own = np.arange(c)[None, :] == match[:, None]              # [draws, C]: joined or alone
    count = np.where(own, hyp.joined_n[None, :], hyp.n[None, :])
    centre = np.where(own[..., None], hyp.joined_mean[None], hyp.mean[None])
    shrink = 1.0 + count[..., None] * psi
    mu = (count[..., None] * psi * centre / shrink
          + np.sqrt(scale[:, None, :] * psi / shrink) * rng.standard_normal((draws, c, d)))
    logits = -0.5 * hyp.ref_n * (((hyp.ref_mean - mu) ** 2) / scale[:, None, :]).sum(axis=2)
    return _softmax(logits, axis=1)


# --------------------------------------------------------------------------- touch features


def rotation_angles(rotations: int) -> np.ndarray:
    """The learner's fixed copies of a touch: ``rotations`` angles evenly over 360 degrees.

    Fixed, not drawn: the mean over evenly spaced angles is the lower-variance estimate of
    the rotation average, and a touch's features are then a function of the image alone
    (the same touch gives the same features, and :class:`PldaLearner` computes them once).

    >>> rotation_angles(4).tolist()
    [0.0, 90.0, 180.0, 270.0]
    """
    return 360.0 * np.arange(int(rotations)) / int(rotations)


def rotation_features(net: torch.nn.Module, image: Tensor, rotations: int,
                      input_size: tuple[int, int]) -> Tensor:
    """Trunk features of the fixed rotated copies of one touch: ``[3, H, W]`` → ``[R, D]``.

    ``image`` is in the learner's scale (``to_tensor``, less the no-contact frame where the
    trunk was trained so); the copies are :func:`~robot.model.learner.rotated_crops` at
    :func:`rotation_angles`. A prior is fitted on the mean of these rows
    (:mod:`robot.training.fabric_prior`), and the learner uses the same function.
    """
    from robot.model.learner import rotated_crops

    copies = rotated_crops(image, rotation_angles(rotations), input_size)
    with torch.no_grad():
        return net.features(copies.to(next(net.parameters()).device))


_FEATURES: OrderedDict[tuple, Tensor] = OrderedDict()
_FEATURES_KEPT = 4096
"""Touch features kept per process: a replay data set's touches recur in every trial, and
each is embedded once per trunk (4,096 touches of 10 copies of 768 floats: 126 MB)."""


@functools.lru_cache(maxsize=8)
def _file_sha256(path: str, mtime_ns: int, size: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def trunk_sha256(weights: str | Path) -> str:
    """SHA-256 of a trunk file (a packaged trunk's name resolves to its file), read once."""
    from robot.model.trunks import trunk_path

    path = trunk_path(weights).resolve()
    stat = path.stat()
    return _file_sha256(str(path), stat.st_mtime_ns, stat.st_size)


# --------------------------------------------------------------------------- the learner


class PldaLearner:
    """The trial's learner for ``model: {name: plda}``: the frozen trunk's features and exact
    Bayesian inference under a :class:`FabricPrior`.

    The same interface as :class:`~robot.model.learner.Learner` (:meth:`observe`,
    :meth:`update`, :meth:`predict`, :attr:`n_train`; ``net``, ``train_h``, ``ref_h``):
    :meth:`update` embeds the touches not yet embedded (nothing is trained);
    :meth:`predict` returns ``settings.mc_samples`` posterior draws as ``[M, 1, 4]``
    (:func:`posterior_draws`). The prior is the trunk's, ``<trunk>.prior.npz``
    (:func:`prior_path`); it must have been fitted on this trunk, with this
    ``rotations``, ``input_size`` and background subtraction (else a :class:`ModelError`
    naming what differs).

    Parameters
    ----------
    settings : LearnerSettings
        ``name`` a model whose learner is this one; ``weights`` the trunk.
    seed : int
        Seeds the posterior draws.
    background : callable, optional
        The sensor's no-contact frame, for a trunk trained on background-subtracted touches.
    """

    def __init__(self, settings: Any, seed: int, *,
                 background: Callable[[], np.ndarray | None] | None = None) -> None:
        from robot.model.learner import resolve_device

        self.settings = settings
        self.device = resolve_device(settings.device)
        spec = model_spec(settings.name)
        spec.check_input(settings.input_size)
        if settings.train_layers != "head" or not settings.weights:
            raise ModelError(f"{settings.name} needs a trained trunk (model.weights) and "
                             "train_layers: head (it trains no layer)")
        built = spec.build(num_classes=4, dropout=0.0, dropout_after=settings.dropout_after,
                           weights=settings.weights)
        self.net = built.net.eval()
        self.net.to(self.device, memory_format=torch.channels_last)
        self.trunk_card = built.card
        from robot.model.learner import trunk_background

        self.background: Tensor | None = trunk_background(built, background, settings.weights)
        self.prior = FabricPrior.load(prior_path(settings.weights))
        self._check_recipe(built.background)
        self.rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x9D1A]))
        self._trunk_key = (trunk_sha256(settings.weights), bool(built.background),
                           int(settings.rotations), tuple(settings.input_size))
        self._pending: list[tuple[int, np.ndarray]] = []
        self.train_y: list[int] = []
        self.train_h: list[Tensor] = []  # per comparison touch: [rotations, D]
        self.ref_h: list[Tensor] = []

    def _check_recipe(self, background: bool) -> None:
        card = self.prior.card
        expected = {"trunk_sha256": trunk_sha256(self.settings.weights),
                    "rotations": int(self.settings.rotations),
                    "input_size": list(self.settings.input_size), "background": background}
        for key, value in expected.items():
            if key in card and card[key] != value:
                raise ModelError(f"{prior_path(self.settings.weights)}: fitted with {key} "
                                 f"{card[key]}, this learner has {value}")

    def observe(self, platform: int, image: np.ndarray) -> None:
        """Add one touch: 0 = the reference, 1-4 = a comparison (embedded by :meth:`update`)."""
        if platform not in (0, 1, 2, 3, 4):
            raise ValueError(f"platform must be 0-4, got {platform}")
        self._pending.append((int(platform), np.asarray(image, dtype=np.uint8)))
        if platform:
            self.train_y.append(platform - 1)

    def _embed(self, image: np.ndarray) -> Tensor:
        from robot.model.learner import to_tensor

        key = (*self._trunk_key, hashlib.sha1(np.ascontiguousarray(image)).hexdigest(),
               image.shape)
        hit = _FEATURES.get(key)
        if hit is not None:
            _FEATURES.move_to_end(key)
            return hit
        x = to_tensor(image)
        if self.background is not None:
            x = x - self.background
        features = rotation_features(self.net, x, self.settings.rotations,
                                     self.settings.input_size).float().cpu()
        _FEATURES[key] = features
        if len(_FEATURES) > _FEATURES_KEPT:
            _FEATURES.popitem(last=False)
        return features

    def update(self, epochs: int = 0) -> None:
        """Embed the touches observed since the last call (the model itself needs no training)."""
        for platform, image in self._pending:
            (self.ref_h if platform == 0 else self.train_h).append(self._embed(image))
        self._pending = []

    def _groups(self) -> tuple[list[np.ndarray], np.ndarray]:
        self.update()
        if not self.ref_h:
            raise ValueError("no reference touch yet")
        coords = self.prior.coordinates
        reference = coords(torch.stack([h.double().mean(dim=0) for h in self.ref_h]).numpy())
        rows = (coords(torch.stack([h.double().mean(dim=0) for h in self.train_h]).numpy())
                if self.train_h else np.zeros((0, self.prior.dims)))
        labels = np.asarray(self.train_y)
        return [rows[labels == i] for i in range(4)], reference

    posterior_rule = staticmethod(match_posterior)
    """``(prior, comparisons, reference) -> [4]``: the match posterior (a variant's own)."""
    draws_rule = staticmethod(posterior_draws)
    """``(prior, comparisons, reference, draws, rng) -> [draws, 4]``: its posterior draws."""

    def posterior(self) -> np.ndarray:
        """The match posterior ``P(i | D)`` of comparisons 1-4 (``[4]``)."""
        comparisons, reference = self._groups()
        return self.posterior_rule(self.prior, comparisons, reference)

    def predict(self) -> np.ndarray:
        """Posterior draws of the match posterior: ``[mc_samples, 1, 4]``."""
        comparisons, reference = self._groups()
        draws = self.draws_rule(self.prior, comparisons, reference, self.settings.mc_samples,
                                self.rng)
        return draws[:, None, :]

    @property
    def n_train(self) -> int:
        """Comparison samples seen (touches)."""
        return len(self.train_y)
