"""The packaged trunk: found by name, intact, the default, and it learns."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from robot.execution.driver import resolve_settings
from robot.model.inception import ModelError
from robot.model.learner import Learner, LearnerSettings
from robot.model.trunks import TRUNK_DIR, is_packaged_trunk, packaged_trunks, trunk_path
from robot.runs.run_protocol import RobotRunProtocol


def test_tactile_v1_is_packaged_small_and_matches_its_card():
    path = trunk_path("tactile-v1")
    assert path == TRUNK_DIR / "tactile-v1.pt" and path.is_file()
    card = json.loads(path.with_suffix(".json").read_text())
    data = path.read_bytes()
    assert hashlib.sha256(data).hexdigest() == card["sha256"]
    assert len(data) == card["bytes"] <= 20e6
    assert card["format"] == "tart-trunk-1" and card["model"] == "inception-s"
    # trained on every family, none left out, and says how to be made again
    assert card["families"] == ["knit", "mesh", "nonwoven", "pile", "woven"]
    assert card["excluded_families"] == []
    assert card["command"].startswith("tart robot pretrain")


def test_a_name_is_a_packaged_trunk_and_a_path_stays_a_path(tmp_path):
    assert "tactile-v1" in packaged_trunks()
    assert is_packaged_trunk("tactile-v1")
    assert not is_packaged_trunk("lab/tactile-v1")  # a path, even with that file name
    assert trunk_path("trunks/mine.pt") == Path("trunks/mine.pt")
    spec = RobotRunProtocol(kind="robot-run", name="x", layouts={"random": {"trials": 1}},
                            model={"weights": "tactile-v1"})
    assert resolve_settings(spec, tmp_path).weights == "tactile-v1"  # not made a path
    mine = RobotRunProtocol(kind="robot-run", name="x", layouts={"random": {"trials": 1}},
                            model={"weights": "mine.pt"})
    assert resolve_settings(mine, tmp_path).weights == str(tmp_path / "mine.pt")


def test_an_unknown_trunk_name_is_an_error_listing_the_packaged_ones():
    with pytest.raises(ModelError, match=r"tactile-v9: no such trunk weights file "
                                         r"\(packaged trunks: .*tactile-v1"):
        Learner(LearnerSettings(weights="tactile-v9"), seed=0)


def test_the_default_model_is_the_packaged_trunk_and_the_paper_regime_is_not():
    assert LearnerSettings().weights == "tactile-v1"
    assert LearnerSettings(train_layers="all").weights is None
    # Inception-v3 needs 75x75, so it is asked for at an input it takes
    assert LearnerSettings(name="inception-ri", input_size=(96, 128)).weights is None
    assert LearnerSettings(weights=None).weights is None


@pytest.mark.slow
@pytest.mark.sim
def test_the_default_learner_tells_unseen_fabrics_apart():
    # The default settings (tactile-v1, frozen; head trained) play YOTO on four fabrics of
    # four families, drawn with a seed the trunk's pretraining never used; each fabric is
    # the reference twice (the match on two platforms). A constant answer scores 2 / 8 and
    # guessing scores 7 or more with probability 0.0004.
    from robot.core.seeds import trial_seeds
    from robot.fabrics.sampler import random_catalogue
    from robot.runs.trial import Layout, run_trial
    from robot.sensors.synthetic import SyntheticSensor
    from robot.strategies import make_strategy

    catalogue = random_catalogue(["woven", "jersey", "velvet", "felt"], 1, seed=7)
    fabrics = tuple(catalogue)
    sensor = SyntheticSensor(catalogue, use_cache=False)
    correct = 0
    for trial in range(1, 9):
        match = (trial - 1) % 4 + 1
        order = fabrics[trial % 4:] + fabrics[:trial % 4]
        layout = Layout(trial, order[match - 1], order, match)
        outcome = run_trial(layout, strategy=make_strategy("yoto"), budgets=[5],
                            settings=LearnerSettings(), sensor=sensor,
                            seeds=trial_seeds(0, 0, None, trial), agents=["t"])[0]
        correct += outcome.trial.correct
    assert correct >= 7, correct
