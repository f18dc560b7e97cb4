"""EIG: touch where the expected information gain about the match is largest (this suite's own).

The match ``M`` (which comparison is the reference's fabric) is the quantity the
trial must learn. Its posterior is the paper's decision rule averaged over the
dropout masks, and its entropy splits, by the chain rule of mutual information,
into what each kind of touch can remove:

- *the model's uncertainty*, ``I(M; m)`` — the dropout masks disagree about the
  match (BALD, Houlsby et al. 2011, on the match posterior). Touching comparison
  ``i`` teaches the model fabric ``i``; the part of ``I(M; m)`` due to platform
  ``i`` is its share;
- *the reference's uncertainty*, ``I(M; k | m)`` — for a given model, the
  reference copies (views of the reference) disagree about the match. The
  decision averages the reference samples, so another reference touch shrinks this
  part (``reference: choose``).

Each part is valued by what one more touch is expected to remove when the part
left after ``n`` touches of its source falls as ``1 / n`` (the variance of a mean
of ``n`` independent samples): removing ``U / n - U / (n + 1)`` of a part that
is ``U / n`` after ``n`` touches, that is ``(U / n) / (n + 1)``.

With ``reference: once`` (default) the rule chooses among the comparisons only,
the reference touched once as in the paper; with ``reference: choose`` it may
return 0, a reference touch (a new reference sample: the learner's prediction
then averages over every reference copy, as the paper's equations do).

Examples
--------
>>> import numpy as np
>>> probs = np.array([[[0.7, 0.1, 0.1, 0.1], [0.7, 0.1, 0.1, 0.1]],
...                   [[0.1, 0.1, 0.7, 0.1], [0.1, 0.1, 0.7, 0.1]]])  # 2 masks, 2 copies
>>> ExpectedInformation().score(probs).round(3).tolist()  # the reference first
[0.0, 0.063, 0.0, 0.063, 0.0]
>>> ExpectedInformation(reference="choose").select(probs)
1
>>> one_view = probs[:, :1]  # a learner that combines its reference touches: H(p_m) = 0.94
>>> ExpectedInformation().score(one_view).round(3).tolist()
[0.47, 0.063, 0.0, 0.063, 0.0]
>>> ExpectedInformation(reference="choose").select(one_view)
0
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from robot.strategies.base import (
    ReferenceParams,
    Strategy,
    check_probs,
    register_strategy,
)

__all__ = ["ExpectedInformation", "expected_information"]


def _plogp(p: np.ndarray) -> np.ndarray:
    """``p ln p`` elementwise, with ``0 ln 0 = 0``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0)


def expected_information(probs: np.ndarray, touches: Sequence[int]) -> np.ndarray:
    """The expected information gain (nats) of one more touch of each object 0-4.

    Parameters
    ----------
    probs : numpy.ndarray
        ``[T, K, C]``: ``probs[m, k, i - 1] = p(i | o_k, m)`` over ``T`` dropout masks
        and the ``K`` copies of every reference sample so far (``C`` = 4 platforms).
    touches : sequence of int
        ``[C + 1]``: how many times each object (0 = reference, 1-4) has been touched in
        the trial (each at least 1: the initial phase touches every object once).

    Returns
    -------
    numpy.ndarray
        ``[C + 1]``: ``gain[0]`` for the reference, ``gain[i]`` for comparison ``i``.

    Notes
    -----
    With ``pi_m = mean_k p[m, k]`` (mask ``m``'s match posterior, the paper's average
    over every reference copy), ``P = mean_m pi_m`` (the decision's posterior),
    ``H`` the entropy and ``n_j`` the touches of object ``j``:

    - comparison ``i``:
      ``c_i = mean_m[pi_m(i) ln pi_m(i)] - P(i) ln P(i)`` (``>= 0``, ``x ln x`` is
      convex), whose sum over ``i`` is ``I(M; m) = H(P) - mean_m H(pi_m)``, BALD's
      mutual information between the match and the mask;
      ``gain_i = c_i / (n_i + 1)``;
    - the reference:
      ``V = mean_m[H(pi_m) - mean_k H(p[m, k])] = I(M; k | m)`` (``>= 0``, ``H`` is
      concave), the disagreement of the reference copies given the model. It is a
      spread of single views, and the decision averages all ``K`` copies (the
      paper's rule treats every copy alike), so the part left is ``V / K``; one more
      reference touch adds ``R = K / n_0`` copies and leaves ``V / (K + R)``:
      ``gain_0 = V / K - V / (K + R) = V / (K (n_0 + 1))``.

    ``H(P) = I(M; m) + I(M; k | m) + mean_{m,k} H(p[m, k])``: the last term, what no
    touch is modelled to remove, gets no credit.

    With **one view** (``K = 1``) the views cannot disagree, and ``V = 0`` says nothing of
    the reference. That is the shape of a learner that combines every reference touch as
    evidence itself and whose draws are models (``plda``, :mod:`robot.model.plda`: each
    ``p[m, 0]`` is the match posterior were the model ``m`` true). Then
    ``H(P) = I(M; m) + mean_m H(p[m, 0])`` exactly, and the last term is what would remain
    were the model known: the reference's own noise, which only reference touches reduce.
    So with ``K = 1`` the reference's part is ``U = mean_m H(p[m, 0])``, valued as a part
    that falls as ``1 / n_0``: ``gain_0 = U / (n_0 + 1)``.
    """
    p = check_probs(probs)
    counts = np.asarray(touches, dtype=np.float64)
    if counts.shape != (p.shape[-1] + 1,) or np.any(counts < 1):
        raise ValueError(f"touches must be {p.shape[-1] + 1} counts (reference first), each "
                         f">= 1, got {list(touches)}")
    per_mask = p.mean(axis=1)                                   # pi_m: [T, C]
    posterior = per_mask.mean(axis=0)                           # P: [C]
    shares = _plogp(per_mask).mean(axis=0) - _plogp(posterior)  # c_i: [C]
    entropy_mask = -_plogp(per_mask).sum(axis=1)                # H(pi_m): [T]
    entropy_copy = -_plogp(p).sum(axis=2).mean(axis=1)          # mean_k H(p[m, k]): [T]
    views = float((entropy_mask - entropy_copy).mean())         # V
    # float round-off may leave -1e-17 where the parts are zero
    shares, views = np.maximum(shares, 0.0), max(views, 0.0)
    if p.shape[1] == 1:  # one view: the reference's part is what remains given the model
        views = float(entropy_copy.mean())
    left = np.concatenate([[views / p.shape[1]], shares])  # the parts left now: V / K, c_i
    return left / (counts + 1.0)


@register_strategy
class ExpectedInformation(Strategy):
    """Touch the object whose next touch is expected to tell the most about the match.

    :meth:`score` is :func:`expected_information` (reference first, ``[5]``). The
    touch counts it needs are not in ``probs``: pass ``touches`` (the counts per
    object 0-4) when the loop knows them; otherwise the strategy counts them
    itself: the initial phase touched every object once, and each :meth:`select`
    since :meth:`reset` was touched (the trial loop touches what it selects).

    :meth:`select` returns the comparison (1-4) with the largest gain, or, with
    ``reference: choose``, 0 when the reference's gain is strictly larger than
    every comparison's (ties go to the lowest comparison).

    Parameters
    ----------
    reference : {"once", "choose"}
        :class:`~robot.strategies.base.ReferenceParams` (default ``once``).
    """

    name = "eig"
    Params = ReferenceParams
    order = 6

    def reset(self, *, seed: int | None = None) -> None:
        super().reset(seed=seed)
        self._selected: list[int] = []

    def _touches(self, n_platforms: int) -> list[int]:
        selected = getattr(self, "_selected", [])
        return [1 + selected.count(j) for j in range(n_platforms + 1)]

    def score(self, probs: np.ndarray, touches: Sequence[int] | None = None) -> np.ndarray:
        """Expected information gain of objects 0-4: ``[T, K, 4]`` → ``[5]`` (reference first)."""
        p = check_probs(probs)
        return expected_information(p, self._touches(p.shape[-1]) if touches is None
                                    else touches)

    def select(self, probs: np.ndarray, touches: Sequence[int] | None = None) -> int:
        """The object to touch next: 1-4, or 0 (the reference) with ``reference: choose``."""
        gain = self.score(probs, touches)
        choice = int(np.argmax(gain[1:])) + 1
        if self.chooses_reference and gain[0] > gain[choice]:
            choice = 0
        if touches is None:
            if not hasattr(self, "_selected"):
                self._selected = []
            self._selected.append(choice)
        return choice
