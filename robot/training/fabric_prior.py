"""Learning a trunk's fabric prior (for ``model: plda``) from synthetic touches of the catalogue.

:class:`~robot.model.plda.PldaLearner` needs, for its trunk, how touches of one fabric
vary and how fabrics differ in that trunk's features (:class:`~robot.model.plda.FabricPrior`).
They are learned here, before any trial, from fresh random fabrics of the catalogue's
families (:func:`prior_touchset`: another seed than the trunk's pretraining set, so the
within-fabric spread is that of fabrics the trunk was not trained on, as a trial's are),
embedded exactly as the learner embeds a touch (:func:`embed_touches`).

The hyper-parameters (the prior coordinates kept, the covariance shrinkage, the scale's
degrees of freedom) are chosen by leave-one-family-out *within the families given*
(:func:`select_hyperparameters`): fitted on all but one family, scored on 4-way trials of
the family left out (the log posterior of the match, a proper score: it rewards accuracy
and calibration alike), the mean over the families decides. A prior for a leave-one-family-out
trunk is made without the held-out family's touches at all (``exclude``), so nothing of it
enters the choice.

Examples
--------
>>> rng = np.random.default_rng(0)
>>> fabrics = np.repeat([f"f{i}" for i in range(40)], 6)
>>> families = np.repeat(["a", "b", "c", "d"], 60)
>>> x = np.repeat(rng.normal(0, 3, (40, 8)), 6, axis=0) + rng.normal(0, 1, (240, 8))
>>> scores = select_hyperparameters(x, fabrics, families, dims=(4, 8), shrinkage=(0.1,),
...                                 nu=(math.inf,), trials=50)
>>> sorted(scores.columns)[:4]
['accuracy', 'dims', 'family', 'log_score']
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
import torch

from robot.model.plda import (
    FabricPrior,
    batch_match_posterior,
    fit_prior,
    rotation_features,
)
from robot.model.registry import DEFAULT_INPUT_SIZE
from robot.training.probe import probe_trials
from robot.training.touchset import TouchSet, synthetic_touchset

__all__ = ["DIMS", "NU", "PRIOR_SEED", "SHOTS", "SHRINKAGE", "SPREAD", "embed_touches",
           "fit_selected_prior", "make_prior", "prior_touchset", "score_prior",
           "select_hyperparameters"]

PRIOR_SEED = 3
"""Seed of the prior's fabrics: not the pretraining's (0), the probe's (1) or the
leave-one-family-out benchmark's held-out fabrics (2)."""
DIMS = (8, 16, 32)
"""Prior coordinates tried."""
SHRINKAGE = (0.3, 0.6)
"""Within-fabric covariance shrinkage tried."""
NU = (4.0, 16.0, math.inf)
"""Degrees of freedom of the scale tried (``inf``: Gaussian)."""
SPREAD = (1.0, 4.0, 8.0, 16.0, 32.0, 64.0)
"""The scale's prior centre (``kappa``) tried: on a family its directions were not fitted on,
touches of one fabric spread several times more along them than the catalogue's did."""
SHOTS = (1, 2, 4)
"""Touches per comparison of the selection's trials (one reference touch each)."""


def prior_touchset(structures: Sequence[str], per_structure: int, touches: int,
                   seed: int = PRIOR_SEED, *, cache_dir: Any = None) -> TouchSet:
    """Render ``touches`` touches of ``per_structure`` random fabrics of each structure."""
    from robot.fabrics.sampler import random_catalogue

    return synthetic_touchset(random_catalogue(list(structures), per_structure, seed), touches,
                              seed, cache_dir=cache_dir)


def embed_touches(net: torch.nn.Module, touches: TouchSet, *, background: bool,
                  rotations: int, input_size: tuple[int, int]) -> np.ndarray:
    """Each touch's mean feature over the learner's fixed rotated copies: ``[n, D]``.

    The images are in the learner's scale (less the no-contact frame if ``background``),
    and each touch goes through :func:`~robot.model.plda.rotation_features` alone, as in
    a trial.
    """
    from robot.training.pretrain import images_to_tensor

    x = images_to_tensor(touches.images, touches.background if background else None)
    net.eval()
    out = [rotation_features(net, x[i], rotations, input_size).double().mean(dim=0).cpu()
           for i in range(len(x))]
    return torch.stack(out).numpy()


def score_prior(prior: FabricPrior, features: np.ndarray, fabrics: Sequence, *,
                shots: Sequence[int] = SHOTS, trials: int = 300, seed: int = 0
                ) -> dict[str, float]:
    """Mean log posterior of the match and accuracy of ``prior`` on 4-way trials of
    ``features`` (:func:`robot.training.probe.probe_trials`: ``shots`` touches of each
    comparison, one other touch of the match as the reference), over every shot count."""
    y = prior.coordinates(features)
    logs, hits = [], []
    for n in shots:
        plan = probe_trials(fabrics, n, trials, seed)
        comparison = y[np.stack([rows for rows, _, _ in plan])]       # [T, 4, n, d]
        reference = y[np.array([ref for _, ref, _ in plan])][:, None]  # [T, 1, d]
        match = np.array([m for _, _, m in plan])
        posterior = batch_match_posterior(prior, comparison, reference)
        logs.extend(np.log(np.maximum(posterior[np.arange(len(plan)), match], 1e-300)))
        hits.extend(posterior.argmax(axis=1) == match)
    return {"log_score": float(np.mean(logs)), "accuracy": float(np.mean(hits))}


def select_hyperparameters(features: np.ndarray, fabrics: Sequence, families: Sequence, *,
                           dims: Sequence[int] | None = None,
                           shrinkage: Sequence[float] | None = None,
                           nu: Sequence[float] | None = None,
                           spread: Sequence[float] | None = None,
                           trials: int = 300, seed: int = 0) -> pd.DataFrame:
    """Score every combination by leave-one-family-out within ``families``.

    The grids default to :data:`DIMS`, :data:`SHRINKAGE`, :data:`NU` and :data:`SPREAD`.

    Returns
    -------
    pandas.DataFrame
        One row per combination and family left out: ``dims``, ``shrinkage``, ``nu``,
        ``spread``, ``family``, ``log_score`` and ``accuracy`` (:func:`score_prior` on that family,
        the prior fitted on the others).
    """
    dims, shrinkage = dims or DIMS, shrinkage or SHRINKAGE
    nu, spread = nu or NU, spread or SPREAD
    features = np.asarray(features, dtype=np.float64)
    fabrics, families = np.asarray(fabrics), np.asarray(families)
    rows = []
    for family in dict.fromkeys(families.tolist()):
        fit, held = families != family, families == family
        for d, lam in itertools.product(dims, shrinkage):
            base = fit_prior(features[fit], fabrics[fit], dims=min(d, features.shape[1]),
                             shrinkage=lam)
            for v, kappa in itertools.product(nu, spread):
                prior = FabricPrior(base.centre, base.projection, base.between, float(v),
                                    float(kappa))
                score = score_prior(prior, features[held], fabrics[held], trials=trials,
                                    seed=seed)
                rows.append({"dims": d, "shrinkage": lam, "nu": v, "spread": kappa,
                             "family": family, **score})
    return pd.DataFrame(rows)


def fit_selected_prior(features: np.ndarray, fabrics: Sequence, families: Sequence, *,
                       card: dict[str, Any], trials: int = 300, seed: int = 0,
                       **grid: Any) -> tuple[FabricPrior, pd.DataFrame]:
    """:func:`select_hyperparameters`, then the prior of the best combination (the highest
    mean log score over the families left out) fitted on every touch given.

    The card gets the choice, its mean scores, and how it was made."""
    scores = select_hyperparameters(features, fabrics, families, trials=trials, seed=seed,
                                    **grid)
    means = scores.groupby(["dims", "shrinkage", "nu", "spread"], as_index=False)[
        ["log_score", "accuracy"]].mean()
    best = means.loc[means["log_score"].idxmax()]
    chosen = {"dims": int(best["dims"]), "shrinkage": float(best["shrinkage"]),
              "nu": float(best["nu"]), "spread": float(best["spread"])}
    prior = fit_prior(features, fabrics, card=dict(
        card, selection={"by": "leave-one-family-out log score of the match, "
                               f"{len(set(np.asarray(families).tolist()))} families, "
                               f"shots {list(SHOTS)}, {trials} trials each",
                         "log_score": float(best["log_score"]),
                         "accuracy": float(best["accuracy"]),
                         "tried": {k: [v if math.isfinite(v) else "inf"
                                       for v in sorted(set(means[k].tolist()))]
                                   for k in ("dims", "shrinkage", "nu", "spread")}},
        families=sorted(set(np.asarray(families).tolist())),
        fabrics=len(set(np.asarray(fabrics).tolist())), touches=len(fabrics)),
        **chosen)
    return prior, scores


def make_prior(trunk: str | Any, pool: TouchSet, *, exclude: Sequence[str] = (),
               rotations: int = 10, input_size: tuple[int, int] = DEFAULT_INPUT_SIZE,
               command: str = "", trials: int = 300, out: Any = None,
               seed_of_fabrics: int = PRIOR_SEED, features_cache: Any = None,
               **grid: Any) -> tuple[FabricPrior, pd.DataFrame]:
    """The prior of ``trunk`` (a file or a packaged trunk's name) from ``pool``'s touches of
    every family but ``exclude``, written to ``out`` (default: beside the trunk,
    :func:`~robot.model.plda.prior_path`). Returns the prior and the selection's scores.
    ``features_cache`` (a benchmark's): an ``.npz`` the embedded touches are kept in and
    read back from."""
    import time
    from pathlib import Path

    from robot.model.plda import prior_path, trunk_sha256
    from robot.model.registry import build

    built = build("plda", num_classes=4, dropout=0.0, weights=str(trunk))
    net = built.net.eval().to(memory_format=torch.channels_last)
    keep = ~np.isin(np.asarray(pool.families), list(exclude))
    touches = pool.subset(keep)
    if features_cache is not None and Path(features_cache).exists():
        with np.load(features_cache, allow_pickle=False) as saved:
            features = saved["features"]
    else:
        features = embed_touches(net, touches, background=built.background,
                                 rotations=rotations, input_size=input_size)
        if features_cache is not None:
            np.savez(features_cache, features=features)
    card = {"trunk_sha256": trunk_sha256(trunk), "trunk": Path(str(trunk)).name,
            "rotations": int(rotations), "input_size": list(input_size),
            "background": bool(built.background), "excluded_families": sorted(exclude),
            "seed": int(seed_of_fabrics), "command": command,
            "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    prior, scores = fit_selected_prior(features, touches.fabrics, touches.families, card=card,
                                       trials=trials, **grid)
    prior.save(out if out is not None else prior_path(trunk))
    return prior, scores
