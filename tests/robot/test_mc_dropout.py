"""The trunk-once MC-dropout path equals the naive loop of T full forward passes."""

from __future__ import annotations

import numpy as np
import torch
from scipy import stats

from robot.model.inception import build_model
from robot.model.mc_dropout import mc_dropout, mc_predict, mc_predict_naive


def small_net(**options):
    torch.manual_seed(0)
    return build_model("inception-s", **{"dropout": 0.25, **options})


def test_fast_path_draws_the_same_masks_as_the_naive_loop():
    net = small_net()
    x = torch.randn(3, 3, 75, 75)
    fast = mc_predict(net, x, samples=20, generator=torch.Generator().manual_seed(11))
    naive = mc_predict_naive(net, x, samples=20, generator=torch.Generator().manual_seed(11))
    assert fast.shape == (20, 3, 4)
    # equal up to float summation order (other masks would differ by ~0.1)
    torch.testing.assert_close(fast, naive, rtol=1e-3, atol=1e-4)
    assert fast.std(0).max() > 0  # the samples do differ: dropout is on


def test_fast_path_equals_naive_in_distribution_with_two_dropout_points():
    # dropout after Mixed_5b as well: the masks are drawn in another order, so the
    # samples differ one by one, but their distribution must be the same
    net = small_net(dropout_after=("Mixed_5b", "avgpool"))
    with torch.no_grad():
        for m in net.modules():  # tame the random-init activations
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_var.fill_(50.0)
    x = torch.randn(1, 3, 75, 75)
    fast = mc_predict(net, x, samples=400, generator=torch.Generator().manual_seed(1))
    naive = mc_predict_naive(net, x, samples=400, generator=torch.Generator().manual_seed(2))
    for platform in range(4):
        a, b = fast[:, 0, platform].numpy(), naive[:, 0, platform].numpy()
        assert stats.ks_2samp(a, b).pvalue > 0.001
        assert abs(a.mean() - b.mean()) < 4 * np.sqrt(a.var() / 400 + b.var() / 400) + 1e-6


def test_context_manager_restores_modes_and_generators():
    net = small_net().train()
    own = torch.Generator()
    net.dropouts["avgpool"].generator = own
    with mc_dropout(net, torch.Generator()):
        assert not net.training and not net.Mixed_5b.branch1x1.bn.training
        assert net.dropouts["avgpool"].training
    assert net.training and net.Mixed_5b.branch1x1.bn.training
    assert net.dropouts["avgpool"].generator is own
