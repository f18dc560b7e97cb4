"""When a training run has converged: the plateau rule of ``tart robot classify --until-plateau``.

The paper trains each model of its supervised experiment (Fig. 2) "until the validation
accuracy converges" and states no rule; this is the suite's: a run has plateaued at the
first evaluation that ends ``patience`` evaluations in a row none of which rose above the
best accuracy before them. Free of torch, so that the reproduction page can apply the
rule to a record without loading a model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["plateau_reached"]


def plateau_reached(val_accuracy: Sequence[float], patience: int) -> int | None:
    """Where the plateau rule stops a run: the index of the first evaluation that ends
    ``patience`` evaluations in a row none of which rose above the best before them.

    ``val_accuracy`` is a run's validation accuracy at its evaluations in order, the
    first at step 0 (before training), which sets the first best; a tie is no gain.
    ``None``: the rule has not stopped the run (it is still rising, or has fewer
    evaluations).

    Examples
    --------
    >>> plateau_reached([0.25, 0.5, 0.75, 0.75, 0.7, 0.75], patience=3)
    5
    >>> plateau_reached([0.25, 0.5, 0.75, 0.75, 0.8, 0.75], patience=3) is None
    True
    """
    best, since = -math.inf, 0
    for i, accuracy in enumerate(val_accuracy):
        if accuracy > best:
            best, since = accuracy, 0
        else:
            since += 1
            if since >= patience:
                return i
    return None
