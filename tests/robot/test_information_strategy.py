"""EIG (robot/strategies/information.py) on hand-made arrays, checked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocols import TartError
from robot.strategies import StrategySpec, make_strategy
from robot.strategies.information import ExpectedInformation, expected_information

L = math.log

# 2 masks, 2 reference copies (one reference sample of 2 copies), 4 platforms
PROBS = np.array([
    [[0.5, 0.5, 0.0, 0.0], [0.5, 0.5, 0.0, 0.0]],   # mask 1: both copies say 1 or 2
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],   # mask 2: the copies disagree (1 vs 3)
])


def test_the_gain_by_hand():
    # pi_1 = (0.5, 0.5, 0, 0), pi_2 = (0.5, 0, 0.5, 0); P = (0.5, 0.25, 0.25, 0)
    # c_1 = mean(0.5 ln 0.5, 0.5 ln 0.5) - 0.5 ln 0.5 = 0
    # c_2 = mean(0.5 ln 0.5, 0) - 0.25 ln 0.25 = -0.17329 + 0.34657 = 0.17329 (= c_3)
    # c_4 = 0; sum = 2 * 0.17329 = 0.34657 = H(P) - mean H(pi_m) = 1.03972 - 0.69315: BALD
    c2 = 0.5 * 0.5 * L(0.5) - 0.25 * L(0.25)
    # V = mean_m [H(pi_m) - mean_k H(p[m, k])]: mask 1: ln 2 - ln 2 = 0; mask 2: ln 2 - 0
    # V = ln 2 / 2 = 0.34657; K = 2 copies, n_0 = 1: gain_0 = V / (K (n_0 + 1)) = V / 4
    v = L(2) / 2
    # every object touched once: the comparisons' gains are c_i / 2
    gain = expected_information(PROBS, [1, 1, 1, 1, 1])
    np.testing.assert_allclose(gain, [v / 4, 0.0, c2 / 2, c2 / 2, 0.0], atol=1e-12)
    assert gain.round(4).tolist() == [0.0866, 0.0, 0.0866, 0.0866, 0.0]
    assert sum(gain[1:]) * 2 == pytest.approx(
        -(0.5 * L(0.5) + 2 * 0.25 * L(0.25)) - L(2))  # BALD's I(M; m)
    # platform 2 touched twice more (n = 3): c_2 / 4; the reference touched twice (n_0 = 2,
    # still the same 2 copies here): V / (2 * 3)
    np.testing.assert_allclose(expected_information(PROBS, [2, 1, 3, 1, 1]),
                               [v / 6, 0.0, c2 / 4, c2 / 2, 0.0], atol=1e-12)


def test_once_never_touches_the_reference_and_choose_does_when_it_gains_most():
    # the gains above: reference 0.0866 = platform 2 = platform 3: a tie goes to platform 2
    assert ExpectedInformation().select(PROBS, [1, 1, 1, 1, 1]) == 2
    assert ExpectedInformation(reference="choose").select(PROBS, [1, 1, 1, 1, 1]) == 2
    # platforms 2 and 3 touched twice: their gains halve to 0.0578 (c2 / 3), the reference's
    # stays 0.0866: choose touches it, once does not
    assert ExpectedInformation(reference="choose").select(PROBS, [1, 1, 2, 2, 1]) == 0
    assert ExpectedInformation().select(PROBS, [1, 1, 2, 2, 1]) == 2


def test_without_counts_it_counts_its_own_touches():
    strategy = ExpectedInformation(reference="choose")
    strategy.reset(seed=0)
    # every object once: gains (0.0866, 0, 0.0866, 0.0866, 0): platform 2 (tie, lowest)
    assert strategy.select(PROBS) == 2
    # platform 2 twice: c2 / 3 = 0.0578 < 0.0866: platform 3
    assert strategy.select(PROBS) == 3
    # both twice: the reference (0.0866 > 0.0578)
    assert strategy.select(PROBS) == 0
    # a new trial starts from the initial phase's counts
    strategy.reset(seed=0)
    assert strategy.select(PROBS) == 2


def test_agreeing_masks_and_copies_gain_nothing():
    sure = np.tile([0.7, 0.1, 0.1, 0.1], (3, 4, 1))  # 3 masks, 4 copies, all alike
    np.testing.assert_allclose(expected_information(sure, [1] * 5), 0.0, atol=1e-15)
    # a tie at zero is a comparison, never the reference
    assert ExpectedInformation(reference="choose").select(sure, [1] * 5) == 1


def test_the_parameter_and_its_label():
    assert make_strategy("eig").chooses_reference is False
    assert make_strategy({"name": "eig", "reference": "choose"}).chooses_reference is True
    assert StrategySpec.model_validate({"name": "eig", "reference": "once"}) == "eig"
    assert make_strategy("eig").label == "eig"  # the default keeps the plain label
    assert make_strategy({"name": "eig", "reference": "choose"}).label.startswith("eigp")
    # the paper's strategies have no such parameter: their records are unchanged
    assert make_strategy("variance").chooses_reference is False
    with pytest.raises(TartError, match="reference: Input should be 'once' or 'choose'"):
        make_strategy({"name": "eig", "reference": "always"})


def test_bad_counts_are_refused():
    with pytest.raises(ValueError, match="touches must be 5 counts"):
        expected_information(PROBS, [1, 1, 1, 1])
    with pytest.raises(ValueError, match="each >= 1"):
        expected_information(PROBS, [0, 1, 1, 1, 1])


def test_with_one_view_the_reference_is_valued_by_what_remains_given_the_model():
    # a learner whose draws are models and whose one view combines every reference touch
    # (plda): the draws agree on the fabrics but each is unsure of the reference,
    # H(p_m) = H(0.6, 0.4) for both; nothing for a comparison touch to learn
    unsure = np.array([[[0.6, 0.4, 0.0, 0.0]], [[0.6, 0.4, 0.0, 0.0]]])
    h = -(0.6 * L(0.6) + 0.4 * L(0.4))
    np.testing.assert_allclose(expected_information(unsure, [1] * 5), [h / 2, 0, 0, 0, 0],
                               atol=1e-12)
    np.testing.assert_allclose(expected_information(unsure, [3, 1, 1, 1, 1])[0], h / 4)
    assert ExpectedInformation(reference="choose").select(unsure, [1] * 5) == 0
    assert ExpectedInformation().select(unsure, [1] * 5) == 1  # once: never the reference
