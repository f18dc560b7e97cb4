"""Numbers, tables and figures from records, whoever made them.

Flat, pingouin-style functions (a tidy DataFrame in, a tidy DataFrame out) and
``tart analyze`` — :func:`analyze` (``analysis.report``), which ``tart analyze`` and
``tart demo`` call. The names below are imported lazily, so ``import analysis``
(and every ``tart`` command) stays fast. ``accuracy`` and ``most_touched`` share
their module's name, so import them from it: ``from analysis.accuracy import
accuracy``.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "load_records": "analysis.load",
    "comparison_set": "analysis.load",
    "sweep_set": "analysis.load",
    "participant_accuracy": "analysis.accuracy",
    "wilson_ci": "analysis.accuracy",
    "binomial_test": "analysis.accuracy",
    "touches_per_trial": "analysis.touches",
    "touches_distribution": "analysis.touches",
    "dwell_distributions": "analysis.dwell",
    "jensenshannon": "analysis.dwell",
    "js_inter_participant": "analysis.dwell",
    "js_participant_strategy": "analysis.dwell",
    "js_strategy_strategy": "analysis.dwell",
    "js_matrix": "analysis.dwell",
    "confusion_matrix": "analysis.accuracy",
    "fabric_accuracy": "analysis.accuracy",
    "learning_curves": "analysis.learning",
    "mcnemar_test": "analysis.stats",
    "clustered_mcnemar": "analysis.stats",
    "durkalski_test": "analysis.stats",
    "friedman_strategies": "analysis.stats",
    "mixed_vs_participants": "analysis.stats",
    "logistic_mixed": "analysis.glmm",
    "paired_participants": "analysis.stats",
    "analyze": "analysis.report.page",
    "build_report": "analysis.report.page",
    "write_synthetic_records": "analysis.synthetic",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'analysis' has no attribute {name!r}")
