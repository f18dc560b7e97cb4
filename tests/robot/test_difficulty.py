"""The difficulty measures, on feature sets whose answers are known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from robot.survey.difficulty import difficulty_from_features, hardest_subset, texture_features


def _clusters(spread: float, n_fabrics=6, touches=8, dim=5, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.normal(0, 1, (n_fabrics, dim)) * 10
    rows = np.repeat(centres, touches, axis=0) + rng.normal(0, spread, (n_fabrics * touches, dim))
    labels = np.repeat([f"F{i}" for i in range(n_fabrics)], touches)
    return rows, labels


def test_separated_fabrics_are_trivial():
    result = difficulty_from_features(*_clusters(0.01), trials=500)
    assert result.nn_accuracy == 1.0
    assert result.probe_accuracy == 1.0
    assert result.afc_accuracy == 1.0
    assert result.same_different_auc == 1.0
    assert result.pair_confusion.max() == 0.0


def test_indistinguishable_fabrics_are_at_chance():
    rng = np.random.default_rng(1)
    rows = rng.normal(size=(6 * 30, 4))  # labels carry no information
    labels = np.repeat([f"F{i}" for i in range(6)], 30)
    result = difficulty_from_features(rows, labels, trials=4000)
    # chance: 1/6 for 1-NN, 1/4 for the 4AFC (binomial SD ~0.007 at 4000 trials)
    assert abs(result.nn_accuracy - 1 / 6) < 0.08
    assert abs(result.afc_accuracy - 0.25) < 0.03
    assert abs(result.same_different_auc - 0.5) < 0.05
    assert abs(result.pair_confusion[~np.eye(6, dtype=bool)].mean() - 0.5) < 0.05


def test_one_confusable_pair_is_found():
    rows, labels = _clusters(0.5)
    rows[labels == "F3"] = rows[labels == "F1"] + np.random.default_rng(2).normal(
        0, 0.5, rows[labels == "F1"].shape)
    result = difficulty_from_features(rows, labels, k=2)
    assert result.hardest_pairs(1)[0][:2] == ("F1", "F3")
    assert sorted(result.hardest) == ["F1", "F3"]
    assert 0.3 < result.pair_confusion[1, 3] <= 0.7


def test_hardest_subset_by_hand():
    c = np.zeros((4, 4))
    c[0, 2] = c[2, 0] = 0.5   # the worst pair
    c[3, 0] = c[0, 3] = 0.2
    c[3, 2] = c[2, 3] = 0.2   # 3 is confused with both of them
    c[1, 0] = c[0, 1] = 0.3   # 1 only with 0
    assert hardest_subset(c, 3) == [0, 2, 3]
    assert hardest_subset(c, 9) == [0, 1, 2, 3]


def test_difficulty_needs_three_touches():
    with pytest.raises(ValueError, match="3 touches"):
        difficulty_from_features(np.zeros((4, 2)), ["A", "A", "B", "B"])


def test_texture_features_are_rotation_tolerant():
    """Rotating an image by 90 degrees barely moves its features; another texture does."""
    pytest.importorskip("skimage")
    rng = np.random.default_rng(0)
    yy, xx = np.mgrid[0:240, 0:320]
    stripes = 128 + 60 * np.sin(2 * np.pi * (xx + yy) / 9.0)
    image = np.repeat(stripes[..., None], 3, axis=2)
    image = np.clip(image + rng.normal(0, 3, image.shape), 0, 255).astype(np.uint8)
    fine = np.repeat((128 + 60 * np.sin(2 * np.pi * xx / 3.1))[..., None], 3, axis=2)
    fine = np.clip(fine + rng.normal(0, 3, fine.shape), 0, 255).astype(np.uint8)
    rotated = np.ascontiguousarray(np.rot90(image))[:240, :320]
    rotated = np.pad(rotated, ((0, 0), (0, 320 - rotated.shape[1]), (0, 0)), mode="reflect")
    f, r, g = texture_features(image), texture_features(rotated), texture_features(fine)
    assert np.linalg.norm(f - r) < 0.5 * np.linalg.norm(f - g)
