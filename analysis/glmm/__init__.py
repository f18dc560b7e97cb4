"""Logistic mixed models of trials: the Laplace fit (``laplace``) and the two-group model
(``mixed``) the report's primary test and ``tart power --tests mixed`` use."""

from analysis.glmm.laplace import GlmmFit, Intercepts, fit_logistic_glmm
from analysis.glmm.mixed import (
    MIXED_COLUMNS,
    difference_test,
    fit_mixed,
    logistic_mixed,
    marginal_difference,
    mixed_terms,
    population_accuracy,
)

__all__ = ["MIXED_COLUMNS", "GlmmFit", "Intercepts", "difference_test", "fit_logistic_glmm",
           "fit_mixed", "logistic_mixed", "marginal_difference", "mixed_terms",
           "population_accuracy"]
