"""Strategy scores on hand-made probability arrays, checked against the formulas by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocols import TartError
from robot.strategies import (
    STRATEGIES,
    Strategy,
    StrategySpec,
    default_strategies,
    make_strategy,
    mean_entropy,
    register_strategy,
    strategy_names,
)
from robot.strategies.entropy import Entropy
from robot.strategies.random_choice import RandomChoice
from robot.strategies.toptwo import TopTwo
from robot.strategies.variance import Variance
from robot.strategies.yoto import YOTO

# two dropout masks, one reference copy, four platforms
TWO_MASKS = np.array([[[0.6, 0.2, 0.1, 0.1]],
                      [[0.2, 0.15, 0.55, 0.1]]])


def test_variance_is_mean_over_copies_of_the_variance_over_masks():
    # population variance of two values a, b is ((a - b) / 2) ** 2:
    # platform 1: 0.6, 0.2 -> 0.04; 2: 0.2, 0.15 -> 0.000625; 3: 0.1, 0.55 -> 0.050625
    np.testing.assert_allclose(Variance().score(TWO_MASKS), [0.04, 0.000625, 0.050625, 0.0])
    assert Variance().select(TWO_MASKS) == 3
    # a second copy where platform 1 varies a lot: (0.04 + 0.16) / 2 = 0.1 beats
    # platform 3's (0.050625 + 0) / 2
    two_copies = np.concatenate([TWO_MASKS, [[[0.8, 0.1, 0.05, 0.05]], [[0.0, 0.9, 0.05, 0.05]]]],
                                axis=1)
    score = Variance().score(two_copies)
    assert score[0] == pytest.approx(0.1)
    assert score[2] == pytest.approx(0.050625 / 2)
    assert Variance().select(two_copies) == 1


def test_entropy_is_the_expected_contribution_to_the_entropy():
    score = Entropy().score(TWO_MASKS)
    by_hand = [(-0.6 * math.log(0.6) - 0.2 * math.log(0.2)) / 2,      # 0.3142
               (-0.2 * math.log(0.2) - 0.15 * math.log(0.15)) / 2,    # 0.3032
               (-0.1 * math.log(0.1) - 0.55 * math.log(0.55)) / 2,    # 0.2795
               -0.1 * math.log(0.1)]                                  # 0.2303
    np.testing.assert_allclose(score, by_hand)
    assert Entropy().select(TWO_MASKS) == 1  # where Variance picks 3


def test_entropy_treats_zero_probability_as_zero():
    probs = np.array([[[1.0, 0.0, 0.0, 0.0]]])
    np.testing.assert_array_equal(Entropy().score(probs), [0.0, 0.0, 0.0, 0.0])
    assert mean_entropy(probs) == 0.0
    assert mean_entropy(np.full((3, 2, 4), 0.25)) == pytest.approx(math.log(4))


def test_random_is_uniform_and_seeded():
    strategy = RandomChoice()
    strategy.reset(seed=5)
    picks = [strategy.select(TWO_MASKS) for _ in range(4000)]
    counts = np.bincount(picks, minlength=5)[1:]
    assert counts.min() > 900  # expected 1000 each
    strategy.reset(seed=5)
    assert [strategy.select(TWO_MASKS) for _ in range(4000)] == picks


def test_yoto_never_touches():
    assert YOTO.touches is False


def test_top_two_selection_probabilities_by_hand():
    # 4 masks, 1 copy: argmaxes 1, 1, 1, 3 -> leader = (0.75, 0, 0.25, 0)
    probs = np.array([[[0.7, 0.1, 0.1, 0.1]]] * 3 + [[[0.2, 0.1, 0.6, 0.1]]])
    # P(1) = 0.5 * 0.75 + 0.5 * (0.25 * 0.75 / 0.75) = 0.5
    # P(3) = 0.5 * 0.25 + 0.5 * (0.75 * 0.25 / 0.25) = 0.5
    np.testing.assert_allclose(TopTwo(beta=0.5).score(probs), [0.5, 0.0, 0.5, 0.0])
    # all masks agree on 1: the challenger is the runner-up by mean probability (3)
    agree = np.array([[[0.6, 0.1, 0.2, 0.1]], [[0.5, 0.1, 0.3, 0.1]]])
    np.testing.assert_allclose(TopTwo(beta=0.5).score(agree), [0.5, 0.0, 0.5, 0.0])


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match=r"\[n_mc, n_ref, n_platforms\]"):
        Variance().score(np.zeros((3, 4)))


def test_top_two_beta_weighs_the_leader():
    probs = np.array([[[0.7, 0.1, 0.1, 0.1]]] * 3 + [[[0.2, 0.1, 0.6, 0.1]]])
    # leader = (0.75, 0, 0.25, 0); challenger given leader 1: platform 3 (0.25 / 0.25 = 1),
    # given leader 3: platform 1 -> challenger = 0.75 * e3 + 0.25 * e1 = (0.25, 0, 0.75, 0)
    # beta 0.8: 0.8 * (0.75, 0, 0.25, 0) + 0.2 * (0.25, 0, 0.75, 0) = (0.65, 0, 0.35, 0)
    np.testing.assert_allclose(make_strategy({"name": "toptwo", "beta": 0.8}).score(probs),
                               [0.65, 0.0, 0.35, 0.0])
    assert TopTwo(beta=0.8).beta == 0.8 and TopTwo().beta == 0.5


def test_the_registry_holds_one_module_per_strategy_in_report_order():
    import pkgutil

    import robot.strategies

    modules = sorted(m.name for m in pkgutil.iter_modules(robot.strategies.__path__))
    assert {"base", "entropy", "information", "random_choice", "toptwo", "variance",
            "yoto"} <= set(modules)
    # the paper's four in its order (Table I), then this suite's TopTwo and EIG (a strategy
    # added later comes after them)
    assert strategy_names()[:6] == ("variance", "entropy", "random", "yoto", "toptwo", "eig")
    assert default_strategies() == ["variance", "entropy", "random", "yoto"]
    assert {name: cls.__module__.rpartition(".")[2] for name, cls in STRATEGIES.items()
            if name in strategy_names()[:6]} == {
        "variance": "variance", "entropy": "entropy", "random": "random_choice",
        "yoto": "yoto", "toptwo": "toptwo", "eig": "information"}


def test_a_spec_keeps_only_parameters_that_differ_from_the_defaults():
    default = StrategySpec.model_validate("toptwo")
    assert StrategySpec.model_validate({"name": "toptwo", "beta": 0.5}) == default
    assert default.label == "toptwo" and default.model_dump() == "toptwo"
    tuned = StrategySpec.model_validate({"name": "toptwo", "beta": 0.6})
    assert tuned.params == {"beta": 0.6} and tuned.model_dump() == {"name": "toptwo", "beta": 0.6}
    # the label: the name, "p", then six hex digits of sha256('{"beta":0.6}')
    import hashlib

    assert tuned.label == "toptwop" + hashlib.sha256(b'{"beta":0.6}').hexdigest()[:6]
    assert StrategySpec.model_validate({"name": "toptwo", "beta": 0.7}).label != tuned.label
    assert StrategySpec.model_validate(tuned.model_dump()) == tuned  # round trip
    # a strategy knows its own label: the spec's
    assert make_strategy(tuned).label == tuned.label and TopTwo(beta=0.5).label == "toptwo"


@pytest.mark.parametrize("spec,message", [
    ("greedy", "unknown strategy 'greedy' (one of variance, entropy, random, yoto, toptwo, "
                "eig"),
    ({"name": "toptwo", "beta": 1.5}, "beta: Input should be less than or equal to 1"),
    ({"name": "toptwo", "gamma": 1}, "gamma: Extra inputs are not permitted"),
    ({"name": "variance", "beta": 0.5}, "beta: Extra inputs are not permitted"),
    ({"beta": 0.5}, "a strategy mapping needs 'name'"),
])
def test_bad_specs_are_one_line(spec, message):
    with pytest.raises(TartError) as info:
        make_strategy(spec)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_register_strategy_refuses_bad_and_taken_names():
    class Shouting(Strategy):
        name = "Loud"

        def score(self, probs):
            return np.zeros(4)

    with pytest.raises(TartError, match="lower-case letters and digits"):
        register_strategy(Shouting)

    class Impostor(Shouting):
        name = "variance"

    with pytest.raises(TartError, match="registered twice"):
        register_strategy(Impostor)
    assert STRATEGIES["variance"] is Variance


def test_balanced_keeps_the_comparisons_touch_counts_within_one_and_ties_at_random():
    from robot.strategies.balanced import Balanced

    rng = np.random.default_rng(0)
    sequences = []
    for seed in (1, 1, 2):
        strategy = Balanced()
        strategy.reset(seed=seed)
        chosen = []
        for _ in range(11):  # a budget of 15: the reference, one of each, then 10 more
            chosen.append(strategy.select(rng.dirichlet(np.ones(4), size=(3, 1))))
            counts = [1 + chosen.count(j) for j in (1, 2, 3, 4)]
            assert max(counts) - min(counts) <= 1, chosen
        assert strategy.counts() == counts
        sequences.append(chosen)
    assert sequences[0] == sequences[1] and sequences[0] != sequences[2]
    strategy.reset(seed=1)  # a new trial starts from the initial touches again
    assert strategy.counts() == [1, 1, 1, 1]
