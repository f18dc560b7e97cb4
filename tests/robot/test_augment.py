"""Pretraining augmentations: each piece against values worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from robot.training.augment import blur, dead_patch, gelsight_views, lighting, pressure


def test_pressure_scales_the_signal_about_the_no_contact_level():
    views = torch.full((2, 3, 4, 4), 1.0)
    out = pressure(views, np.array([2.0, 0.5]), torch.zeros(2, 3, 1, 1))
    assert torch.allclose(out[0], torch.full((3, 4, 4), 2.0))
    assert torch.allclose(out[1], torch.full((3, 4, 4), 0.5))
    # about a raw view's level 0.5: 0.5 + 2 (1 - 0.5) = 1.5, and the level itself stays
    centre = torch.full((2, 3, 1, 1), 0.5)
    out = pressure(views, np.array([2.0, 2.0]), centre)
    assert torch.allclose(out, torch.full_like(views, 1.5))
    assert torch.allclose(pressure(centre.expand(2, 3, 4, 4), np.array([3.0, 0.2]), centre),
                          centre.expand(2, 3, 4, 4))


def test_lighting_gains_each_channel_and_ramps_across_the_gel():
    ones = torch.ones(1, 3, 3, 3)
    out = lighting(ones, np.array([[2.0, 3.0, 4.0]]), np.zeros((1, 2)))
    assert [float(out[0, c].mean()) for c in range(3)] == [2.0, 3.0, 4.0]
    # a ramp 0.1 u across the columns: -0.1, 0, +0.1 on a black view, the same on every row
    out = lighting(torch.zeros(1, 3, 3, 3), np.ones((1, 3)), np.array([[0.1, 0.0]]))
    assert torch.allclose(out[0, 1], torch.tensor([[-0.1, 0.0, 0.1]] * 3))
    out = lighting(torch.zeros(1, 3, 3, 3), np.ones((1, 3)), np.array([[0.0, 0.2]]))
    assert torch.allclose(out[0, 2], torch.tensor([[-0.2] * 3, [0.0] * 3, [0.2] * 3]))


def test_blur_keeps_a_uniform_view_and_spreads_a_point_symmetrically():
    uniform = torch.full((1, 3, 9, 9), 0.7)
    assert torch.allclose(blur(uniform, np.array([1.0])), uniform, atol=1e-6)
    point = torch.zeros(1, 1, 11, 11)
    point[0, 0, 5, 5] = 1.0
    assert torch.equal(blur(point, np.array([0.0])), point)  # sigma 0 leaves the view alone
    spread = blur(point, np.array([1.0]))[0, 0]
    # away from the borders the kernel sums to one: the point's mass is kept
    assert abs(float(spread.sum()) - 1.0) < 1e-5
    # separable Gaussian of sigma 1, taps e^(-k^2/2) over k = -3..3 normalised:
    taps = np.exp(-0.5 * np.arange(-3, 4) ** 2)
    taps /= taps.sum()
    assert abs(float(spread[5, 5]) - taps[3] ** 2) < 1e-6
    assert abs(float(spread[5, 6]) - taps[3] * taps[4]) < 1e-6
    assert torch.allclose(spread, spread.T) and torch.allclose(spread, spread.flip(0))


def test_a_dead_patch_fills_exactly_the_disc_with_the_no_contact_level():
    views = torch.ones(2, 3, 16, 16)
    fill = torch.zeros(2, 3, 1, 1)
    out = dead_patch(views, np.array([[8.0, 8.0], [8.0, 8.0]]), 2.0, fill,
                     np.array([True, False]))
    # integer points within distance 2 of the centre: 1 + 4 + 4 + 4 = 13 per channel
    assert int((out[0] == 0).sum()) == 3 * 13
    assert bool((out[0, :, 8, 6] == 0).all()) and bool((out[0, :, 6, 6] == 1).all())
    assert torch.equal(out[1], views[1])  # a view not drawn keeps every pixel


def test_the_views_are_drawn_from_the_generator_alone():
    views = torch.randn(6, 3, 24, 32, generator=torch.Generator().manual_seed(1))
    a = gelsight_views(views, np.random.default_rng(5), background=True)
    b = gelsight_views(views, np.random.default_rng(5), background=True)
    c = gelsight_views(views, np.random.default_rng(6), background=True)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)
    assert a.shape == views.shape and torch.isfinite(a).all()
    # augmentations of this size keep a view close to itself: the relative change is
    # well under the view's own spread (a pressure of 1.3 alone moves it by 30 %)
    change = float((a - views).norm() / views.norm())
    assert 0.01 < change < 0.6, change


def test_without_augment_pretraining_draws_nothing_more():
    from robot.training.pretrain import PretrainSettings, pretrain
    from tests.robot.test_pretrain import grating_touchset

    touches = grating_touchset(per_fabric=2)
    torch.set_num_threads(1)
    plain = PretrainSettings(steps=2, batch_fabrics=3, input_size=(48, 64), seed=1)
    assert plain.augment == ()
    a = pretrain(touches, plain).net.state_dict()
    b = pretrain(touches, plain).net.state_dict()
    augmented = PretrainSettings(**{**plain.model_dump(), "augment": True})
    c = pretrain(touches, augmented).net.state_dict()
    name = "Mixed_6e.branch1x1.conv.weight"
    assert torch.equal(a[name], b[name])
    assert not torch.equal(a[name], c[name])  # the augmented views teach something else


def test_kinds_choose_the_pieces_and_every_choice_draws_the_same_numbers():
    views = torch.randn(4, 3, 16, 16, generator=torch.Generator().manual_seed(2))
    assert torch.equal(gelsight_views(views, np.random.default_rng(3), background=True,
                                      kinds=()), views)
    # pressure alone: the first four numbers drawn are the log-scales, U(-log 1.3, log 1.3)
    scale = np.exp(np.random.default_rng(3).uniform(-np.log(1.3), np.log(1.3), 4))
    out = gelsight_views(views, np.random.default_rng(3), background=True, kinds=("pressure",))
    assert torch.allclose(out, views * torch.tensor(scale, dtype=torch.float32).view(-1, 1, 1, 1))
    # lighting and wear see the same gains and patches whether pressure is applied or not
    rng = np.random.default_rng(3)
    rng.uniform(size=4)  # the scales
    gain, ramp = rng.uniform(0.9, 1.1, (4, 3)), rng.uniform(-0.05, 0.05, (4, 2))
    out = gelsight_views(views, np.random.default_rng(3), background=True, kinds=("lighting",))
    assert torch.allclose(out, lighting(views, gain, ramp), atol=1e-6)
    with pytest.raises(ValueError, match=r"\['gel'\]: not among pressure, lighting, wear"):
        gelsight_views(views, np.random.default_rng(3), background=True, kinds=("gel",))


def test_the_settings_read_true_a_comma_list_or_nothing():
    from robot.training.settings import PretrainSettings

    assert PretrainSettings(augment=True).augment == ("pressure", "lighting", "wear")
    assert PretrainSettings(augment="lighting, wear").augment == ("lighting", "wear")
    assert PretrainSettings(augment="").augment == () == PretrainSettings().augment
    with pytest.raises(ValueError, match="'pressure', 'lighting' or 'wear'"):
        PretrainSettings(augment="pressure,gel")


def test_a_bad_augment_option_is_one_line(tmp_path, capsys):
    from tart.cli import main

    code = main(["robot", "pretrain", "--out", str(tmp_path / "t.pt"), "--augment", "gel",
                 "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--augment" in err and "gel" in err and "\n" not in err, err
    assert not (tmp_path / "t.pt").exists()
