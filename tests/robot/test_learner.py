"""Rotate-then-crop augmentation and the learner's update/prediction contract."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from robot.model.inception import ModelError
from robot.model.learner import Learner, LearnerSettings, rotated_crops

TINY = LearnerSettings(weights=None,  # the random trunk: these tests are of the mechanics
                       input_size=(48, 64), rotations=3, reference_copies=4, mc_samples=6,
                       epochs_initial=2, epochs_per_round=1)


def test_rotations_leave_no_black_corners():
    # an all-white image: any sample from outside it would pull a pixel below 1
    image = torch.ones(3, 240, 320)
    out = rotated_crops(image, np.linspace(0, 360, 37), (72, 96))
    assert out.shape == (37, 3, 72, 96)
    assert torch.all(out > 0.999)


def test_zero_angle_is_the_centre_crop():
    # 240 x 320 image: the 3:4 crop whose diagonal is 240 is 144 x 192, centred
    image = torch.arange(240 * 320, dtype=torch.float32).reshape(1, 240, 320).repeat(3, 1, 1)
    out = rotated_crops(image, np.array([0.0]), (144, 192))[0, 0]
    torch.testing.assert_close(out, image[0, 48:192, 64:256])


def test_learner_predicts_reference_copies_with_mc_samples():
    rng = np.random.default_rng(0)
    learner = Learner(TINY, seed=3)
    for platform in range(5):
        learner.observe(platform, rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    learner.update(2)
    probs = learner.predict()
    assert probs.shape == (6, 4, 4)
    np.testing.assert_allclose(probs.sum(-1), 1.0, rtol=1e-5)


def test_same_seed_same_predictions():
    rng = np.random.default_rng(1)
    images = [rng.integers(0, 255, (240, 320, 3), dtype=np.uint8) for _ in range(5)]
    out = []
    for _ in range(2):
        learner = Learner(TINY, seed=9)
        for platform, image in enumerate(images):
            learner.observe(platform, image)
        learner.update(2)
        out.append(learner.predict())
    np.testing.assert_array_equal(out[0], out[1])


def test_pretrained_trunk_keeps_its_batch_norm_statistics(tmp_path):
    from robot.model.inception import build_model

    donor = build_model("inception-ri", dropout=0.25, num_classes=1000)
    with torch.no_grad():
        donor.Conv2d_1a_3x3.bn.running_mean.fill_(0.5)
    path = tmp_path / "v3.pth"
    torch.save(donor.state_dict(), path)
    settings = LearnerSettings(name="inception-pt", weights=str(path), input_size=(75, 100),
                               rotations=2, reference_copies=2, mc_samples=3)
    learner = Learner(settings, seed=0)
    rng = np.random.default_rng(0)
    for platform in range(5):
        learner.observe(platform, rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    learner.update(1)
    assert torch.all(learner.net.Conv2d_1a_3x3.bn.running_mean == 0.5)


FREQUENCIES = (0.05, 0.08, 0.11, 0.14)  # cycles per pixel: four easily told apart gratings


def grating(frequency, rng):
    """A 240 x 320 grating at a random angle with pixel noise (a separable 'fabric')."""
    rows, cols = np.mgrid[0:240, 0:320]
    angle = rng.uniform(0, 2 * np.pi)
    wave = np.sin(frequency * (np.cos(angle) * cols + np.sin(angle) * rows))
    grey = np.clip(127 + 100 * (wave + rng.normal(0, 0.2, wave.shape)), 0, 255).astype(np.uint8)
    return np.repeat(grey[:, :, None], 3, axis=2)


# The filter bank's wavelengths end at 10.5 px of the 72 x 96 input (about 21 px of the
# sensor image), so it gets gratings inside that band: 2 pi / f = 9-25 px of the image.
FINE = (0.25, 0.35, 0.5, 0.7)


def grating_trial(settings: LearnerSettings, match: int,
                  frequencies: tuple[float, ...] = FREQUENCIES) -> np.ndarray:
    """The match posterior after the initial touches: four gratings on platforms 1-4, the
    reference the ``match``-th (seeded by ``match``)."""
    rng = np.random.default_rng(match)
    learner = Learner(settings, seed=match)
    learner.observe(0, grating(frequencies[match - 1], rng))
    for platform in range(1, 5):
        learner.observe(platform, grating(frequencies[platform - 1], rng))
    learner.update(settings.epochs_initial)
    return learner.predict().mean(axis=(0, 1))


@pytest.mark.parametrize(("train_layers", "name", "frequencies"),
                         [("head", "inception-s", FREQUENCIES),
                          pytest.param("all", "inception-s", FREQUENCIES, marks=pytest.mark.slow),
                          ("head", "filterbank", FINE)])
def test_both_regimes_learn_a_separable_trial_after_the_initial_touches(train_layers, name,
                                                                        frequencies):
    # The paper's update (10 rotations, 10 epochs, 10 reference copies) on four gratings;
    # the match moves over all four platforms, so a constant answer fails three of them.
    # Before the batch-norm fix, 'all' answered platform 1 with p = 1.00 on every trial.
    settings = LearnerSettings(name=name, train_layers=train_layers, mc_samples=20, weights=None)
    posteriors = [grating_trial(settings, match, frequencies) for match in (1, 2, 3, 4)]
    answers = [int(np.argmax(p)) + 1 for p in posteriors]
    shown = np.round(posteriors, 2).tolist()
    right = sum(a == m for a, m in zip(answers, (1, 2, 3, 4), strict=True))
    if train_layers == "all":
        # every layer trained on five images: one of the four trials lands within a few
        # points of its neighbour grating, and which side depends on the summation order
        # (platform 3 at 0.51 against the match's 0.47 with two torch threads, the match
        # with one), so three of four and no single answer for all
        assert right >= 3 and len(set(answers)) >= 3, (answers, shown)
    else:
        assert right == 4, (answers, shown)
        assert all(p[m - 1] > 0.5 for p, m in zip(posteriors, (1, 2, 3, 4), strict=True)), shown


def test_the_filterbank_model_takes_no_weights_file():
    with pytest.raises(ModelError, match="filterbank model takes no weights"):
        Learner(LearnerSettings(name="filterbank", weights="trunk.pt"), seed=0)


@pytest.mark.slow
def test_running_batch_norm_statistics_collapse_in_all_mode():
    # The reason for the fix, kept as a regression check of the diagnosis: PyTorch's
    # momentum-0.1 running statistics give the same platform whatever the match, where the
    # fix (statistics recalibrated on the current weights) tells the two trials apart.
    # Three epochs show it as the paper's ten do (measured: running [1, 1, 1, 1] and
    # recalibrate [1, 2, 3, 4] over the four matches at both, one thread), at a third of the
    # time.
    def answers(batch_norm: str) -> list[int]:
        settings = LearnerSettings(train_layers="all", batch_norm=batch_norm, mc_samples=5,
                                   epochs_initial=3)
        return [int(np.argmax(grating_trial(settings, match))) + 1 for match in (1, 3)]

    collapsed = answers("running")
    assert collapsed[0] == collapsed[1], collapsed
    assert answers("recalibrate") == [1, 3]
