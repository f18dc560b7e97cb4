"""MC dropout done fast: the deterministic trunk once, only the stochastic head T times.

Monte-Carlo dropout (Gal & Ghahramani 2016) estimates the predictive
distribution by running a network with its dropout layers on, T times. In a
network whose first dropout layer comes late (Inception-S with dropout before
``fc``: everything up to the pooled 768 features is deterministic), T full
forward passes recompute the same trunk T times. :func:`mc_predict` runs
:meth:`~robot.model.inception.InceptionNet.features` once and feeds the features,
repeated T times in one batch, to :meth:`~robot.model.inception.InceptionNet.stochastic`.
The two are equal in distribution, and with the same seeded generator they
draw the same dropout masks (``tests/robot/test_mc_dropout.py``).
``benchmarks/bench_mc_dropout.py`` measures the speed-up.

:func:`mc_dropout` is the context manager (as in baal's ``MCDropoutModule``)
that switches on only the dropout layers, keeps batch norm in inference mode,
and restores every module's mode on exit.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch
from torch import Tensor, nn

from robot.model.inception import InceptionNet, MCDropout
from robot.model.registry import DEFAULT_MC_SAMPLES

__all__ = ["mc_dropout", "mc_predict", "mc_predict_naive", "stochastic_head"]


@contextmanager
def mc_dropout(model: nn.Module, generator: torch.Generator | None = None) -> Iterator[nn.Module]:
    """Put ``model`` in MC-dropout mode: inference mode except the :class:`MCDropout` layers.

    Parameters
    ----------
    model
        Any module holding :class:`~robot.model.inception.MCDropout` layers.
    generator
        If given, the dropout layers draw their masks from it while inside.

    Examples
    --------
    >>> from robot.model.inception import build_model
    >>> net = build_model("inception-s", dropout=0.25).train()
    >>> with mc_dropout(net):
    ...     net.training, net.dropouts["avgpool"].training
    (False, True)
    >>> net.training
    True
    """
    modes = {m: m.training for m in model.modules()}
    generators = {m: m.generator for m in model.modules() if isinstance(m, MCDropout)}
    try:
        model.eval()
        for m in generators:
            m.train()
            if generator is not None:
                m.generator = generator
        yield model
    finally:
        for m, mode in modes.items():
            m.training = mode
        for m, gen in generators.items():
            m.generator = gen


def stochastic_head(model: InceptionNet, features: Tensor, samples: int,
                    generator: torch.Generator | None = None,
                    chunk: int = 4096) -> Tensor:
    """Softmax of the stochastic part for ``samples`` masks of each feature row.

    Parameters
    ----------
    model
        The network (its :meth:`~robot.model.inception.InceptionNet.stochastic` part is used).
    features
        ``[batch, ...]``, the output of ``model.features``.
    samples
        T, the number of dropout masks per row.
    generator
        Source of the masks (seeded for reproducible samples).
    chunk
        Rows per call of the head (bounds the memory of big stochastic parts).

    Returns
    -------
    Tensor
        ``[samples, batch, classes]`` probabilities; sample ``t`` is what the
        ``t``-th of T naive forward passes would give.
    """
    batch = features.shape[0]
    repeated = features.unsqueeze(0).expand(samples, *features.shape).reshape(
        samples * batch, *features.shape[1:])
    outputs = []
    with torch.no_grad(), mc_dropout(model, generator):
        for start in range(0, repeated.shape[0], chunk):
            outputs.append(torch.softmax(model.stochastic(repeated[start:start + chunk]), -1))
    return torch.cat(outputs).reshape(samples, batch, -1)


def mc_predict(model: InceptionNet, x: Tensor, samples: int = DEFAULT_MC_SAMPLES,
               generator: torch.Generator | None = None) -> Tensor:
    """MC-dropout probabilities, trunk once: ``[batch, 3, H, W]`` → ``[samples, batch, classes]``.

    Examples
    --------
    >>> from robot.model.inception import build_model
    >>> net = build_model("inception-s", dropout=0.25)
    >>> mc_predict(net, torch.zeros(3, 3, 75, 75), samples=5).shape
    torch.Size([5, 3, 4])
    """
    with torch.no_grad(), mc_dropout(model):
        features = model.features(x)
    return stochastic_head(model, features, samples, generator)


def mc_predict_naive(model: InceptionNet, x: Tensor, samples: int = DEFAULT_MC_SAMPLES,
                     generator: torch.Generator | None = None) -> Tensor:
    """The reference implementation: ``samples`` full forward passes with dropout on.

    Same output shape and, for the same generator state, the same masks as
    :func:`mc_predict`. Used by the benchmark and the tests.
    """
    with torch.no_grad(), mc_dropout(model, generator):
        return torch.stack([torch.softmax(model(x), -1) for _ in range(samples)])
