"""Rotate-then-crop augmentation and the learner's update/prediction contract."""

from __future__ import annotations

import numpy as np
import torch

from robot.learner import Learner, LearnerSettings, rotated_crops

TINY = LearnerSettings(input_size=(48, 64), rotations=3, reference_copies=4, mc_samples=6,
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
