"""The model registry: a model added from one file, what the built-in kinds need, the defaults."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from pydantic import ValidationError
from torch import Tensor, nn

from robot.model.inception import MCDropout
from robot.model.learner import Learner, LearnerSettings
from robot.model.registry import (
    DEFAULT_INPUT_SIZE,
    BuiltModel,
    ModelError,
    ModelSpec,
    model_names,
    model_spec,
    register_model,
    unregister_model,
)

# --------------------------------------------------------------------------- a toy model


class ChannelStats(nn.Module):
    """Per-channel mean and standard deviation of the image: 6 features, no training."""

    stages = ("stats", "avgpool")

    def __init__(self, num_classes: int, dropout: float) -> None:
        super().__init__()
        self.norm = nn.BatchNorm2d(6)
        self.dropouts = nn.ModuleDict({"avgpool": MCDropout(dropout)})
        self.fc = nn.Linear(6, num_classes)

    @property
    def split(self) -> int:
        return len(self.stages)

    def features(self, x: Tensor) -> Tensor:
        stats = torch.cat([x.mean(dim=(2, 3)), x.std(dim=(2, 3))], dim=1)
        return self.norm(stats[:, :, None, None]).flatten(1)

    def stochastic(self, h: Tensor) -> Tensor:
        return self.fc(self.dropouts["avgpool"](h))

    def forward(self, x: Tensor) -> Tensor:
        return self.stochastic(self.features(x))


CALLS: list[dict] = []


def build_channel_stats(spec: ModelSpec, *, num_classes: int, dropout: float,
                        dropout_after: tuple[str, ...], weights: str | Path | None) -> BuiltModel:
    CALLS.append({"name": spec.name, "num_classes": num_classes, "dropout": dropout,
                  "weights": weights})
    return BuiltModel(ChannelStats(num_classes, dropout))


@pytest.fixture
def toy():
    spec = register_model(ModelSpec("toy-stats", build_channel_stats, summary="channel stats",
                                    family="toy", min_input=(64, 64)))
    CALLS.clear()
    yield spec
    unregister_model("toy-stats")


def grey(level: int, rng: np.random.Generator) -> np.ndarray:
    """A 240 x 320 image of one grey level with a little noise."""
    image = np.clip(level + rng.normal(0, 3, (240, 320, 1)), 0, 255).astype(np.uint8)
    return np.repeat(image, 3, axis=2)


LEVELS = (40, 100, 160, 220)  # four 'fabrics' told apart by brightness alone


def test_a_model_registered_from_a_test_file_is_built_and_trained_by_a_learner(toy):
    assert "toy-stats" in model_names("learner") and "toy-stats" in model_names("classify")
    settings = LearnerSettings(name="toy-stats", input_size=(64, 80), rotations=2,
                               reference_copies=3, mc_samples=4, epochs_initial=30,
                               epochs_per_round=5)
    assert settings.weights is None  # the toy declares no head weights
    for match in (1, 4):
        rng = np.random.default_rng(match)
        learner = Learner(settings, seed=match)
        assert isinstance(learner.net, ChannelStats)
        learner.observe(0, grey(LEVELS[match - 1], rng))
        for platform in range(1, 5):
            learner.observe(platform, grey(LEVELS[platform - 1], rng))
        learner.update(settings.epochs_initial)  # round 0: after the initial touches
        fc = learner.net.fc.weight.clone()
        learner.observe(2, grey(LEVELS[1], rng))  # round 1: one more touch, more epochs
        learner.update(settings.epochs_per_round)
        assert not torch.equal(fc, learner.net.fc.weight)  # the head trained on
        probs = learner.predict()
        assert probs.shape == (4, 3, 4)  # mc samples x reference copies x platforms
        np.testing.assert_allclose(probs.sum(-1), 1.0, rtol=1e-5)
        assert int(np.argmax(probs.mean(axis=(0, 1)))) + 1 == match
    # the builder got the learner's settings: 4 platforms, its dropout, no weights
    assert CALLS[0] == {"name": "toy-stats", "num_classes": 4, "dropout": 0.25, "weights": None}


def test_a_registered_model_is_offered_to_classify_and_checked_for_its_input(toy):
    from robot.training.settings import ClassifyOptions

    options = ClassifyOptions(out="data", models="inception-s,toy-stats")
    assert options.models == ("inception-s", "toy-stats")
    assert options.settings.input_size == DEFAULT_INPUT_SIZE  # 72 x 96 fits both
    # refused with the learner's settings, before a learner or a trial exists
    with pytest.raises(ValidationError, match=r"input_size 48x64: toy-stats \(toy\) needs at "
                                              r"least 64x64"):
        LearnerSettings(name="toy-stats", input_size=(48, 64))
    with pytest.raises(ValidationError, match=r"48x64: toy-stats \(toy\) needs at least 64x64"):
        ClassifyOptions(out="data", models="toy-stats", input_size="48x64")


def test_a_name_is_registered_once_and_unregistered_names_are_refused(toy):
    with pytest.raises(ModelError, match="'toy-stats' is already registered"):
        register_model(ModelSpec("toy-stats", build_channel_stats))
    unregister_model("toy-stats")
    with pytest.raises(ValidationError, match="unknown model 'toy-stats'"):
        LearnerSettings(name="toy-stats")
    register_model(toy)  # the fixture removes it again


def test_the_toy_registration_is_gone_after_its_test():
    assert "toy-stats" not in model_names()


def test_the_built_in_kinds_and_what_they_need():
    # the learner's models and the experiment's, in registration order (the experiment's
    # seeds use a model's place in its list, so the built-ins keep theirs)
    assert model_names("learner") == ("inception-s", "inception-ri", "inception-pt",
                                      "filterbank", "plda", "plda-adaptive", "plda-tempered")
    assert model_names("classify") == ("inception-s", "inception-ri", "inception-pt",
                                       "inception-tactile")
    pt, tactile, ri = (model_spec(n) for n in ("inception-pt", "inception-tactile",
                                               "inception-ri"))
    assert (pt.weights, pt.weights_required, pt.min_input) == ("imagenet", True, (75, 75))
    assert (tactile.weights, tactile.weights_required) == ("trunk", True)
    assert model_spec("inception-s").head_weights == "tactile-v1"
    plda = model_spec("plda")  # its own learner, on the packaged trunk, never in classify
    assert (plda.weights, plda.weights_required, plda.head_weights) == ("trunk", True,
                                                                        "tactile-v1")
    assert plda.learner_class().__name__ == "PldaLearner" and "classify" not in plda.uses
    assert model_spec("inception-s").learner_class() is None  # the MC-dropout learner
    with pytest.raises(ModelError, match="inception-pt needs a local ImageNet weights file"):
        pt.check_weights(None)
    with pytest.raises(ModelError, match="the inception-ri model takes no weights file"):
        ri.check_weights("v3.pth")
    ri.check_input((75, 75))  # the smallest Inception-v3 input passes ...
    with pytest.raises(ModelError, match=r"inception-ri \(Inception-v3\) needs at least 75x75"):
        ri.check_input((74, 200))  # ... one row fewer does not
    with pytest.raises(ModelError, match=r"unknown model 'filterbank' \(one of inception-s, "
                                         r"inception-ri, inception-pt, inception-tactile\)"):
        model_spec("filterbank", "classify")


def test_the_default_input_size_is_declared_once():
    from robot.training.settings import ClassifySettings, PretrainSettings

    assert DEFAULT_INPUT_SIZE == (72, 96)
    assert (LearnerSettings().input_size == PretrainSettings().input_size
            == ClassifySettings().input_size == DEFAULT_INPUT_SIZE)
    root = Path(__file__).resolve().parents[2] / "robot"
    code = [line for folder in ("model", "training", "cli") for p in (root / folder).rglob("*.py")
            for line in p.read_text().splitlines()
            if not line.strip().startswith((">>>", "...", "(", "#"))]
    assert sum("(72, 96)" in line for line in code) == 1  # the registry's declaration alone
