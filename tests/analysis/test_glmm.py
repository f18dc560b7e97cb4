"""The logistic mixed model against lme4's glmer, and its pieces against hand values.

The reference numbers are lme4's (``tests/analysis/data/glmm/fit_lme4.R`` on
``trials.tsv`` beside it; R 4.2.2, lme4 1.1.31). Tolerances:

- against lme4 run to tight tolerances (``tight``: PIRLS to 1e-11, Nelder–Mead to
  1e-12), whose optimum is the Laplace deviance's own: fixed effects and SDs within
  2e-3 on the log-odds scale (the optimizers stop at different points of a flat
  optimum; at a boundary SD the deviance changes by ~σ² · 1e-6, so an SD of 3e-4 and
  one of 0 are the same fit), SEs within 0.1 % and the log-likelihood within 1e-4
  (measured on this data: 3e-5, 1e-5 and 1e-8);
- against lme4's defaults (``default``), whose penalised least squares stop at
  tolPwrss = 1e-7 (its deviance ~0.004 above the optimum here): fixed effects within
  5e-3, SEs within 2 %, the log-likelihood within 5e-3. A lab running glmer as it
  comes sees numbers this close to the suite's.

A 0.1 % SE is far below what moves a reported p (an SE 1 % off moves z = 2 by 0.02).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.special import expit

from analysis.glmm import (
    Intercepts,
    fit_logistic_glmm,
    fit_mixed,
    logistic_mixed,
    population_accuracy,
)
from analysis.glmm.laplace import _Model

DATA = Path(__file__).parent / "data" / "glmm"
TOLERANCE = {"tight": {"beta": 2e-3, "se": 1e-3, "sd": 2e-3, "loglik": 1e-4},
             "default": {"beta": 5e-3, "se": 2e-2, "sd": 5e-3, "loglik": 5e-3}}
LME4_SD = {"participant.human": "participant:humans", "participant.robot": None,
           "design_trial.(Intercept)": "design_trial", "reference.(Intercept)": "reference"}


def lme4_rows() -> pd.DataFrame:
    return pd.read_csv(DATA / "lme4_estimates.tsv", sep="\t", comment="#",
                       na_values=["n/a"])


def trials() -> pd.DataFrame:
    return pd.read_csv(DATA / "trials.tsv", sep="\t", dtype={"participant": str})


@pytest.fixture(scope="module")
def fits() -> dict:
    data = trials()
    out = {}
    for strategy in ("variance", "entropy"):
        part = data[data["group"].isin(["humans", strategy])]
        for model, shared in (("participants", ["design_trial"]),
                              ("reference", ["design_trial", "reference"])):
            out[strategy, model] = fit_mixed(part, versus="humans", shared=shared)[0]
    return out


@pytest.mark.parametrize("control", ["tight", "default"])
@pytest.mark.parametrize("model", ["participants", "reference"])
@pytest.mark.parametrize("strategy", ["variance", "entropy"])
def test_the_fit_is_lme4s(fits, strategy, model, control):
    fit = fits[strategy, model]
    tol = TOLERANCE[control]
    ref = lme4_rows()
    ref = ref[(ref["strategy"] == strategy) & (ref["model"] == model)
              & (ref["control"] == control)]
    fixed = ref[ref["kind"] == "fixed"].set_index("name")
    assert fit.beta == pytest.approx([fixed.at["(Intercept)", "estimate"],
                                      fixed.at["robot", "estimate"]], abs=tol["beta"])
    assert fit.se == pytest.approx([fixed.at["(Intercept)", "se"], fixed.at["robot", "se"]],
                                   rel=tol["se"])
    sds = dict(zip(fit.terms, fit.sd, strict=True))
    sds["participant.robot"] = sds[f"participant:{strategy}"]
    for name, value in ref[ref["kind"] == "sd"].set_index("name")["estimate"].items():
        mine = sds[LME4_SD[name] or "participant.robot"]
        assert mine == pytest.approx(value, abs=tol["sd"]), name
    loglik = float(ref.loc[ref["kind"] == "loglik", "estimate"].iloc[0])
    assert fit.loglik == pytest.approx(loglik, abs=tol["loglik"])


def test_the_data_have_what_the_model_is_for():
    # the fixture is not a degenerate case: the runs matched to a participant share
    # something (the variance runs' SD is well away from 0) and layouts differ
    ref = lme4_rows()
    sd = ref[(ref["kind"] == "sd") & (ref["control"] == "tight")
             & (ref["model"] == "participants")].set_index(["strategy", "name"])["estimate"]
    assert sd["variance", "participant.robot"] > 0.5
    assert sd["variance", "design_trial.(Intercept)"] > 0.5
    assert sd["entropy", "participant.robot"] < 1e-3  # and a boundary fit beside it


def test_the_gradient_is_the_derivative_of_the_deviance():
    data = trials()
    part = data[data["group"].isin(["humans", "variance"])]
    robot = (part["group"] == "variance").to_numpy(float)
    codes = part["participant"].astype(int).to_numpy() - 1
    layout = part["design_trial"].to_numpy() - 1
    model = _Model(part["correct"].to_numpy(float), np.column_stack([np.ones(len(part)), robot]),
                   [Intercepts("p", codes, 10, 1 - robot), Intercepts("r", codes, 10, robot),
                    Intercepts("t", layout, 32)])
    for x in (np.array([0.9, 0.3, 0.8, 1.1, 1.0]), np.array([0.2, 0.0, 1.5, -0.3, 0.4])):
        _, grad = model.deviance_and_gradient(x)
        numeric = [(model.deviance_and_gradient(x + e)[0] - model.deviance_and_gradient(x - e)[0])
                   / 2e-6 for e in np.eye(5) * 1e-6]
        assert grad == pytest.approx(numeric, abs=1e-4)


def test_units_that_do_not_differ_give_the_logistic_regression():
    # every unit gets 3 of 5 right in group 0 and 4 of 5 in group 1: no spread between
    # units beyond the binomial, so σ = 0 (a boundary fit), the Laplace deviance is the
    # binomial deviance and β is the logistic regression's: logit(0.6), logit(0.8) -
    # logit(0.6), with SEs sqrt(1 / (n p (1 - p))) (and their sum in squares)
    y = np.tile([1, 1, 1, 0, 0, 1, 1, 1, 1, 0], 10).astype(float)
    group = np.tile([0.0] * 5 + [1.0] * 5, 10)
    unit = np.repeat(np.arange(10), 10)
    fit = fit_logistic_glmm(y, np.column_stack([np.ones(100), group]),
                            [Intercepts("unit", unit, 10)])
    assert fit.singular == ("unit",)
    assert fit.beta == pytest.approx([math.log(1.5), math.log(4) - math.log(1.5)], abs=1e-5)
    se0, se1 = 1 / math.sqrt(50 * 0.6 * 0.4), 1 / math.sqrt(50 * 0.8 * 0.2)
    assert fit.se == pytest.approx([se0, math.hypot(se0, se1)], rel=1e-4)
    assert fit.deviance == pytest.approx(-2 * (50 * (0.6 * math.log(0.6) + 0.4 * math.log(0.4))
                                               + 50 * (0.8 * math.log(0.8)
                                                       + 0.2 * math.log(0.2))), abs=1e-6)


def test_population_accuracy_is_the_normal_integral():
    # E[expit(a + s Z)] by brute force on a fine grid
    z = np.linspace(-12, 12, 200001)
    phi = np.exp(-z ** 2 / 2) / math.sqrt(2 * math.pi)
    for a, s in ((0.7, 0.9), (2.0, 1.5), (-1.0, 0.3)):
        brute = float(np.trapezoid(expit(a + s * z) * phi, z))
        assert population_accuracy(a, s) == pytest.approx(brute, abs=1e-10)


def test_logistic_mixed_reports_the_difference_of_the_models_accuracies(fits):
    data = trials()
    row = logistic_mixed(data[data["group"].isin(["humans", "variance"])], versus="humans"
                         ).iloc[0]
    fit = fits["variance", "participants"]
    # the participants' accuracy: over people (their SD) and layouts (theirs), in squares
    people = population_accuracy(fit.beta[0], math.hypot(fit.sd[0], fit.sd[2]))
    runs = population_accuracy(fit.beta[0] + fit.beta[1], math.hypot(fit.sd[1], fit.sd[2]))
    assert row["accuracy_versus"] == pytest.approx(people)
    assert row["accuracy_group"] == pytest.approx(runs)
    assert row["difference"] == pytest.approx(runs - people)
    assert row["dof"] == 9 and row["n_units"] == 10 and row["n_trials"] == 640
    assert row["odds_ratio"] == pytest.approx(math.exp(fit.beta[1]))
    # close to the observed shares (63.75 % and 85.63 %): the model describes the data
    assert abs(row["accuracy_versus"] - 0.6375) < 0.02
    assert abs(row["accuracy_group"] - 0.85625) < 0.02
    assert row["ci_low"] < row["difference"] < row["ci_high"]


def test_bad_input_is_refused_by_name():
    frame = pd.DataFrame({"participant": ["1"], "design_trial": [1], "group": ["humans"],
                          "correct": [1]})
    with pytest.raises(ValueError, match="must take two values"):
        logistic_mixed(frame)
    with pytest.raises(ValueError, match="no column 'site'"):
        logistic_mixed(frame, shared=["site"])


def test_a_group_right_on_every_trial_gets_no_test():
    # complete separation: the robot right on all its trials, the participants on none. The
    # Wald test's se goes to 0 with the log odds to infinity (it printed p = 3e-5 for two
    # participants of one trial each); the model gives its levels and no test
    from analysis.glmm.mixed import logistic_mixed

    rows = [{"participant": p, "design_trial": t, "group": g, "correct": int(g == "robot")}
            for p in range(2) for t in (1, 2) for g in ("humans", "robot")]
    row = logistic_mixed(pd.DataFrame(rows)).iloc[0]
    assert row["accuracy_versus"] == pytest.approx(0.0, abs=1e-3)
    assert row["accuracy_group"] == pytest.approx(1.0, abs=1e-3)
    for column in ("se", "ci_low", "ci_high", "T", "p_val", "or_ci_low", "or_ci_high"):
        assert math.isnan(row[column]), column
