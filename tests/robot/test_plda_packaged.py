"""The packaged trunk's fabric prior: made for that trunk, by its command, and it learns."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robot.model.learner import LearnerSettings
from robot.model.plda import FabricPrior
from robot.model.trunks import prior_path, trunk_path


def test_the_packaged_prior_is_the_packaged_trunks_with_the_learners_recipe():
    prior = FabricPrior.load(prior_path("tactile-v1"))
    trunk_card = json.loads(trunk_path("tactile-v1").with_suffix(".json").read_text())
    card = prior.card
    assert card["trunk_sha256"] == trunk_card["sha256"]
    settings = LearnerSettings(name="plda")
    assert settings.weights == "tactile-v1"  # plda's default trunk is the packaged one
    assert (card["rotations"], card["input_size"], card["background"]) == (
        settings.rotations, list(settings.input_size), True)
    # learned from every family, none of the trunk's own pretraining fabrics (seed 0)
    assert card["families"] == ["knit", "mesh", "nonwoven", "pile", "woven"]
    assert card["excluded_families"] == [] and card["seed"] != 0
    assert card["command"].startswith("tart robot prior --trunk tactile-v1")
    assert 1 <= prior.dims <= 64 and np.all(np.diff(prior.between) <= 0)  # largest first
    assert set(card["selection"]["tried"]) == {"dims", "shrinkage", "nu", "spread"}


@pytest.mark.parametrize(("name", "cls"), [
    ("plda", "robot.model.plda:PldaLearner"),
    ("plda-adaptive", "robot.model.plda_adaptive:AdaptivePldaLearner"),
    ("plda-tempered", "robot.model.plda_tempered:TemperedPldaLearner")])
def test_each_plda_model_is_a_trials_learner_on_the_packaged_trunk_and_prior(name, cls):
    from importlib import import_module

    from robot.model.learner import make_learner

    settings = LearnerSettings(name=name, mc_samples=8)
    assert settings.weights == "tactile-v1"
    rng = np.random.default_rng(0)
    frame = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    learner = make_learner(settings, seed=0, background=lambda: frame)
    module, _, attribute = cls.partition(":")
    assert type(learner) is getattr(import_module(module), attribute)
    for platform in (0, 1, 2, 3, 4, 1, 2):  # 2 touches of comparisons 1 and 2
        learner.observe(platform, rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    posterior = learner.posterior()
    draws = learner.predict()
    assert posterior.shape == (4,) and np.isclose(posterior.sum(), 1.0)
    assert draws.shape == (8, 1, 4) and np.allclose(draws.sum(axis=2), 1.0)
    # the draws' mean is the posterior: exactly for plda-tempered (rescaled), up to the
    # draws' noise for the others (8 draws)
    assert np.abs(draws.mean(axis=(0, 1)) - posterior).max() < (1e-8 if name == "plda-tempered"
                                                                 else 0.5)


def test_plda_trains_no_layer_and_needs_a_trunk():
    with pytest.raises(ValueError, match="model plda trains no layer"):
        LearnerSettings(name="plda", train_layers="all")


@pytest.mark.slow
@pytest.mark.sim
def test_the_plda_learner_tells_unseen_fabrics_apart():
    # tests/robot/test_trunks.py's trial for the MC-dropout default, with plda: YOTO on
    # four fabrics of four families drawn with a seed neither the trunk's pretraining (0) nor
    # the prior's (3) used, each the reference twice. Guessing scores 7 or more of 8 with
    # probability 0.0004.
    from robot.core.seeds import trial_seeds
    from robot.fabrics.sampler import random_catalogue
    from robot.runs.trial import Layout, run_trial
    from robot.sensors.synthetic import SyntheticSensor
    from robot.strategies import make_strategy

    catalogue = random_catalogue(["woven", "jersey", "velvet", "felt"], 1, seed=7)
    fabrics = tuple(catalogue)
    sensor = SyntheticSensor(catalogue, use_cache=False)
    correct, confidence = 0, []
    for trial in range(1, 9):
        match = (trial - 1) % 4 + 1
        order = fabrics[trial % 4:] + fabrics[:trial % 4]
        layout = Layout(trial, order[match - 1], order, match)
        outcome = run_trial(layout, strategy=make_strategy("yoto"), budgets=[5],
                            settings=LearnerSettings(name="plda"), sensor=sensor,
                            seeds=trial_seeds(0, 0, None, trial), agents=["t"])[0]
        correct += outcome.trial.correct
        final = outcome.rounds[-1]
        confidence.append(max(final.p_1, final.p_2, final.p_3, final.p_4))
    assert correct >= 7, correct
    assert all(0.25 <= c <= 1.0 for c in confidence)
