"""A fabric set as hard as a target, chosen by a rule that knows nothing of the robot's runs.

The paper's ablation (its Table I) ran on the Active Clothing Perception data set,
where one touch of each platform (YOTO) is right about half the time; on the suite's
default fabrics it is right nine times in ten, and at that ceiling the ablation's
effects cannot show. This module chooses a harder set of ``k`` fabrics, before any
trial of the ablation is run, from measurements of touches alone:

1. **A ladder of pools.** Rung ``p`` is the first ``p`` fabrics of every structure of a
   random catalogue (:func:`robot.fabrics.sampler.random_catalogue`), so each rung holds
   the one below it, and a larger pool has more near-alike fabrics to offer.
2. **The hardest ``k`` of each pool**: the greedy subset of
   :func:`robot.survey.difficulty.hardest_subset` on the pool's pairwise 2AFC
   confusion (:func:`robot.survey.difficulty.difficulty_from_features`), computed on
   *selection* touches; :func:`ladder_subsets`.
3. **Each rung's difficulty, on fresh touches** (other poses, so that the selection's
   luck does not make a set look harder than it is): the one-touch 4AFC accuracy of a
   fixed observer — one touch of each comparison and of the reference, nearest
   centroid (:func:`robot.training.probe.probe_accuracy`) — and the same with ``m``
   touches of each comparison, the touches a strategy spreads over them at a larger
   budget.
4. **The rung** whose one-touch accuracy is nearest the target, among the rungs whose
   many-touch accuracy lies in a band (:func:`choose_rung`); the smaller pool on a tie.

The caller supplies the features (``benchmarks/select_hard_fabrics.py``: the trial
learner's own frozen trunk, as the probe of issue 35 measures its ceiling) and the
targets (the paper's YOTO level and the range of its active strategies).

Examples
--------
>>> choose_rung([0.9, 0.7, 0.52, 0.41], [0.95, 0.9, 0.8, 0.6], target=0.485,
...             band=(0.50, 0.8656))
2
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robot.survey.difficulty import difficulty_from_features

__all__ = ["choose_rung", "ladder_pools", "ladder_subsets"]


def ladder_pools(fabrics_by_structure: dict[str, Sequence[str]], rungs: int) -> list[list[str]]:
    """Rung ``p`` (1 … ``rungs``): the first ``p`` fabrics of every structure.

    Examples
    --------
    >>> ladder_pools({"woven": ["w0", "w1"], "felt": ["f0", "f1"]}, 2)
    [['w0', 'f0'], ['w0', 'w1', 'f0', 'f1']]
    """
    return [[f for names in fabrics_by_structure.values() for f in list(names)[:p]]
            for p in range(1, rungs + 1)]


def ladder_subsets(features: np.ndarray, labels: Sequence[str], pools: Sequence[Sequence[str]],
                   k: int = 8, seed: int = 0) -> list[list[str]]:
    """The hardest ``k`` fabrics of every pool, by the pool's own pairwise confusion.

    Parameters
    ----------
    features
        ``[n_touches, n_features]``, the selection touches of every fabric of the largest
        pool.
    labels
        The fabric of each row.
    pools
        Fabric ids, one list per rung (:func:`ladder_pools`).
    k
        Fabrics in a set.
    seed
        Seed of :func:`~robot.survey.difficulty.difficulty_from_features`'s trials.

    Returns
    -------
    list of list of str
        Per rung, ``k`` fabric ids in the order the greedy search took them (the pool
        itself, when it holds ``k`` or fewer).
    """
    labels = np.asarray(labels)
    out = []
    for pool in pools:
        keep = np.isin(labels, list(pool))
        if len(set(pool)) <= k:
            out.append(list(dict.fromkeys(labels[keep].tolist())))
            continue
        result = difficulty_from_features(features[keep], labels[keep].tolist(), seed=seed,
                                          trials=1, k=k)
        out.append(list(result.hardest))
    return out


def choose_rung(one_touch: Sequence[float], many_touch: Sequence[float], *, target: float,
                band: tuple[float, float]) -> int:
    """The rung whose one-touch accuracy is nearest ``target``, among those whose
    many-touch accuracy lies in ``band`` (inclusive); the earliest rung on a tie.

    Raises
    ------
    ValueError
        No rung's many-touch accuracy lies in ``band``: the ladder cannot give the set
        asked for (make it longer, or the pool another kind).

    Examples
    --------
    >>> choose_rung([0.9, 0.5, 0.47], [0.9, 0.6, 0.4], target=0.485, band=(0.5, 0.87))
    1
    """
    low, high = band
    fits = [i for i, m in enumerate(many_touch) if low <= m <= high]
    if not fits:
        raise ValueError(f"no rung has a many-touch accuracy in [{low}, {high}] "
                         f"(they are {', '.join(f'{m:.3f}' for m in many_touch)})")
    return min(fits, key=lambda i: (abs(one_touch[i] - target), i))
