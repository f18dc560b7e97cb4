"""Inception-v3 and Inception-S with MC dropout, written out block by block.

torchvision does not install beside this torch, so the blocks are written here
with torchvision's ``inception_v3`` module names, so that a state dict saved
from torchvision (ImageNet weights) loads into :func:`build_model` unchanged:
``Conv2d_1a_3x3.conv.weight`` is ``[32, 3, 3, 3]``, ``Mixed_5b.branch1x1.conv.weight``
is ``[64, 192, 1, 1]``, ``fc.weight`` is ``[num_classes, 2048]`` and so on
(Szegedy et al. 2016, "Rethinking the Inception Architecture", table 1).

The three models of the paper (section III-A):

- ``inception-ri``: Inception-v3, random initialisation;
- ``inception-pt``: Inception-v3 with ImageNet weights read from a local file
  (:func:`load_pretrained`; nothing is downloaded);
- ``inception-s``: Inception-v3 without the layers after the first InceptionA
  block (``Mixed_5b``) and before the last InceptionC block (``Mixed_6e``); the
  kept ``Mixed_6e`` takes ``Mixed_5b``'s 256 channels as input.

Dropout is added at named points (``dropout_after``; a stage name, or
``"avgpool"`` for the classic place before ``fc``). Everything before the first
dropout point is deterministic: :meth:`InceptionNet.features` runs it, and
:meth:`InceptionNet.stochastic` runs the rest. :mod:`robot.model.mc_dropout` uses the
split to run the deterministic trunk once and sample only the stochastic head.

Examples
--------
>>> import torch
>>> net = build_model("inception-s", dropout=0.25, num_classes=4).eval()
>>> net(torch.zeros(2, 3, 75, 75)).shape
torch.Size([2, 4])
>>> tuple(net.state_dict()["Mixed_6e.branch1x1.conv.weight"].shape)
(192, 256, 1, 1)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import torch
import torch.nn.functional as F  # noqa: N812 - the usual name
from torch import Tensor, nn

from robot.core.pickle_scan import weights_only_refusal
from robot.model.registry import (
    DEFAULT_DROPOUT_AFTER,
    BuiltModel,
    ModelError,
    ModelSpec,
)
from robot.model.registry import build as build_registered

__all__ = [
    "BasicConv2d",
    "InceptionA",
    "InceptionAux",
    "InceptionB",
    "InceptionC",
    "InceptionD",
    "InceptionE",
    "InceptionNet",
    "MCDropout",
    "ModelError",
    "build_inception",
    "build_model",
    "load_pretrained",
]

# --------------------------------------------------------------------------- blocks


class BasicConv2d(nn.Module):
    """Convolution without bias, batch norm (eps 0.001), ReLU."""

    def __init__(self, in_channels: int, out_channels: int, **kwargs: object) -> None:
        super().__init__()
        self.conv = nn.Conv2d(in_channels, out_channels, bias=False, **kwargs)
        self.bn = nn.BatchNorm2d(out_channels, eps=0.001)

    def forward(self, x: Tensor) -> Tensor:
        return F.relu(self.bn(self.conv(x)))


def _chain(x: Tensor, *layers: nn.Module) -> Tensor:
    for layer in layers:
        x = layer(x)
    return x


class InceptionA(nn.Module):
    """35×35 block: 1×1, 5×5, double 3×3 and pooled branches (64+64+96+pool_features)."""

    def __init__(self, in_channels: int, pool_features: int) -> None:
        super().__init__()
        self.branch1x1 = BasicConv2d(in_channels, 64, kernel_size=1)
        self.branch5x5_1 = BasicConv2d(in_channels, 48, kernel_size=1)
        self.branch5x5_2 = BasicConv2d(48, 64, kernel_size=5, padding=2)
        self.branch3x3dbl_1 = BasicConv2d(in_channels, 64, kernel_size=1)
        self.branch3x3dbl_2 = BasicConv2d(64, 96, kernel_size=3, padding=1)
        self.branch3x3dbl_3 = BasicConv2d(96, 96, kernel_size=3, padding=1)
        self.branch_pool = BasicConv2d(in_channels, pool_features, kernel_size=1)

    def forward(self, x: Tensor) -> Tensor:
        pooled = F.avg_pool2d(x, kernel_size=3, stride=1, padding=1)
        return torch.cat([
            self.branch1x1(x),
            _chain(x, self.branch5x5_1, self.branch5x5_2),
            _chain(x, self.branch3x3dbl_1, self.branch3x3dbl_2, self.branch3x3dbl_3),
            self.branch_pool(pooled),
        ], 1)


class InceptionB(nn.Module):
    """Grid reduction 35→17: strided 3×3, strided double 3×3, max pool (384+96+in)."""

    def __init__(self, in_channels: int) -> None:
        super().__init__()
        self.branch3x3 = BasicConv2d(in_channels, 384, kernel_size=3, stride=2)
        self.branch3x3dbl_1 = BasicConv2d(in_channels, 64, kernel_size=1)
        self.branch3x3dbl_2 = BasicConv2d(64, 96, kernel_size=3, padding=1)
        self.branch3x3dbl_3 = BasicConv2d(96, 96, kernel_size=3, stride=2)

    def forward(self, x: Tensor) -> Tensor:
        return torch.cat([
            self.branch3x3(x),
            _chain(x, self.branch3x3dbl_1, self.branch3x3dbl_2, self.branch3x3dbl_3),
            F.max_pool2d(x, kernel_size=3, stride=2),
        ], 1)


class InceptionC(nn.Module):
    """17×17 block with factorised 7×7 convolutions (4 × 192 = 768 channels out)."""

    def __init__(self, in_channels: int, channels_7x7: int) -> None:
        super().__init__()
        c7 = channels_7x7
        row, col = {"kernel_size": (1, 7), "padding": (0, 3)}, {"kernel_size": (7, 1),
                                                                "padding": (3, 0)}
        self.branch1x1 = BasicConv2d(in_channels, 192, kernel_size=1)
        self.branch7x7_1 = BasicConv2d(in_channels, c7, kernel_size=1)
        self.branch7x7_2 = BasicConv2d(c7, c7, **row)
        self.branch7x7_3 = BasicConv2d(c7, 192, **col)
        self.branch7x7dbl_1 = BasicConv2d(in_channels, c7, kernel_size=1)
        self.branch7x7dbl_2 = BasicConv2d(c7, c7, **col)
        self.branch7x7dbl_3 = BasicConv2d(c7, c7, **row)
        self.branch7x7dbl_4 = BasicConv2d(c7, c7, **col)
        self.branch7x7dbl_5 = BasicConv2d(c7, 192, **row)
        self.branch_pool = BasicConv2d(in_channels, 192, kernel_size=1)

    def forward(self, x: Tensor) -> Tensor:
        pooled = F.avg_pool2d(x, kernel_size=3, stride=1, padding=1)
        return torch.cat([
            self.branch1x1(x),
            _chain(x, self.branch7x7_1, self.branch7x7_2, self.branch7x7_3),
            _chain(x, self.branch7x7dbl_1, self.branch7x7dbl_2, self.branch7x7dbl_3,
                   self.branch7x7dbl_4, self.branch7x7dbl_5),
            self.branch_pool(pooled),
        ], 1)


class InceptionD(nn.Module):
    """Grid reduction 17→8 (320 + 192 + in channels)."""

    def __init__(self, in_channels: int) -> None:
        super().__init__()
        self.branch3x3_1 = BasicConv2d(in_channels, 192, kernel_size=1)
        self.branch3x3_2 = BasicConv2d(192, 320, kernel_size=3, stride=2)
        self.branch7x7x3_1 = BasicConv2d(in_channels, 192, kernel_size=1)
        self.branch7x7x3_2 = BasicConv2d(192, 192, kernel_size=(1, 7), padding=(0, 3))
        self.branch7x7x3_3 = BasicConv2d(192, 192, kernel_size=(7, 1), padding=(3, 0))
        self.branch7x7x3_4 = BasicConv2d(192, 192, kernel_size=3, stride=2)

    def forward(self, x: Tensor) -> Tensor:
        return torch.cat([
            _chain(x, self.branch3x3_1, self.branch3x3_2),
            _chain(x, self.branch7x7x3_1, self.branch7x7x3_2, self.branch7x7x3_3,
                   self.branch7x7x3_4),
            F.max_pool2d(x, kernel_size=3, stride=2),
        ], 1)


class InceptionE(nn.Module):
    """8×8 block with expanded 1×3 / 3×1 filter banks (320+768+768+192 = 2048 out)."""

    def __init__(self, in_channels: int) -> None:
        super().__init__()
        self.branch1x1 = BasicConv2d(in_channels, 320, kernel_size=1)
        self.branch3x3_1 = BasicConv2d(in_channels, 384, kernel_size=1)
        self.branch3x3_2a = BasicConv2d(384, 384, kernel_size=(1, 3), padding=(0, 1))
        self.branch3x3_2b = BasicConv2d(384, 384, kernel_size=(3, 1), padding=(1, 0))
        self.branch3x3dbl_1 = BasicConv2d(in_channels, 448, kernel_size=1)
        self.branch3x3dbl_2 = BasicConv2d(448, 384, kernel_size=3, padding=1)
        self.branch3x3dbl_3a = BasicConv2d(384, 384, kernel_size=(1, 3), padding=(0, 1))
        self.branch3x3dbl_3b = BasicConv2d(384, 384, kernel_size=(3, 1), padding=(1, 0))
        self.branch_pool = BasicConv2d(in_channels, 192, kernel_size=1)

    def forward(self, x: Tensor) -> Tensor:
        b3 = self.branch3x3_1(x)
        d3 = self.branch3x3dbl_2(self.branch3x3dbl_1(x))
        pooled = F.avg_pool2d(x, kernel_size=3, stride=1, padding=1)
        return torch.cat([
            self.branch1x1(x),
            self.branch3x3_2a(b3), self.branch3x3_2b(b3),
            self.branch3x3dbl_3a(d3), self.branch3x3dbl_3b(d3),
            self.branch_pool(pooled),
        ], 1)


class InceptionAux(nn.Module):
    """Auxiliary classifier on the 17×17 grid (only used while training, if enabled)."""

    def __init__(self, in_channels: int, num_classes: int) -> None:
        super().__init__()
        self.conv0 = BasicConv2d(in_channels, 128, kernel_size=1)
        self.conv1 = BasicConv2d(128, 768, kernel_size=5)
        self.conv1.stddev = 0.01  # type: ignore[assignment]
        self.fc = nn.Linear(768, num_classes)
        self.fc.stddev = 0.001  # type: ignore[assignment]

    def forward(self, x: Tensor) -> Tensor:
        x = F.avg_pool2d(x, kernel_size=5, stride=3)
        x = self.conv1(self.conv0(x))
        return self.fc(torch.flatten(F.adaptive_avg_pool2d(x, 1), 1))


# --------------------------------------------------------------------------- dropout


def check_dropout_rate(p: float) -> None:
    """The one check of a dropout rate: ``0 <= p < 1`` (``ValueError`` otherwise).

    Examples
    --------
    >>> check_dropout_rate(0.25)
    """
    if not 0.0 <= p < 1.0:
        raise ValueError(f"dropout rate must be in [0, 1), got {p}")


class MCDropout(nn.Module):
    """Dropout whose masks come from an explicit generator.

    Active while the module is in training mode (``model.train()``, or
    :func:`robot.model.mc_dropout.mc_dropout` which switches on only these modules).
    The mask is ``rand(shape, generator) >= p``, scaled by ``1 / (1 - p)``, so
    a seeded generator makes MC samples reproducible, and drawing T masks at
    once for a batch repeated T times consumes the generator exactly like T
    single draws (see ``tests/robot/test_mc_dropout.py``).
    """

    def __init__(self, p: float) -> None:
        super().__init__()
        try:
            check_dropout_rate(p)
        except ValueError as exc:
            raise ModelError(str(exc)) from None
        self.p = float(p)
        self.generator: torch.Generator | None = None

    def forward(self, x: Tensor) -> Tensor:
        if not self.training or self.p == 0.0:
            return x
        keep = torch.rand(x.shape, generator=self.generator, dtype=x.dtype,
                          device=x.device) >= self.p
        return x * keep / (1.0 - self.p)

    def extra_repr(self) -> str:
        return f"p={self.p}"


# --------------------------------------------------------------------------- networks

_V3_STAGES = (
    "Conv2d_1a_3x3", "Conv2d_2a_3x3", "Conv2d_2b_3x3", "maxpool1", "Conv2d_3b_1x1",
    "Conv2d_4a_3x3", "maxpool2", "Mixed_5b", "Mixed_5c", "Mixed_5d", "Mixed_6a", "Mixed_6b",
    "Mixed_6c", "Mixed_6d", "Mixed_6e", "Mixed_7a", "Mixed_7b", "Mixed_7c", "avgpool",
)
_S_STAGES = (
    "Conv2d_1a_3x3", "Conv2d_2a_3x3", "Conv2d_2b_3x3", "maxpool1", "Conv2d_3b_1x1",
    "Conv2d_4a_3x3", "maxpool2", "Mixed_5b", "Mixed_6e", "avgpool",
)


class InceptionNet(nn.Module):
    """Inception-v3 (``variant="v3"``) or Inception-S (``variant="s"``) with MC dropout.

    Parameters
    ----------
    variant
        ``"v3"`` (the full network) or ``"s"`` (stem, ``Mixed_5b``, ``Mixed_6e``).
    num_classes
        Outputs of ``fc`` (4 platforms in a trial; 1000 for ImageNet weights).
    dropout
        Rate of every dropout layer.
    dropout_after
        Stage names after which a dropout layer is applied; ``"avgpool"`` is
        the place before ``fc``. Must be stages of the variant.
    aux_logits
        Build torchvision's ``AuxLogits`` head (v3 only; its output is not used
        by the trial loop, but ImageNet files hold its weights).
    """

    def __init__(self, variant: str = "s", num_classes: int = 4, *, dropout: float,
                 dropout_after: Sequence[str] = DEFAULT_DROPOUT_AFTER,
                 aux_logits: bool = False) -> None:
        super().__init__()
        if variant not in ("v3", "s"):
            raise ModelError(f"unknown Inception variant {variant!r} (v3 or s)")
        stages = _V3_STAGES if variant == "v3" else _S_STAGES
        unknown = [s for s in dropout_after if s not in stages]
        if unknown:
            raise ModelError(f"dropout_after: {', '.join(unknown)} not a stage of "
                             f"inception-{variant} ({', '.join(stages)})")
        self.variant = variant
        self.stages = stages
        self.Conv2d_1a_3x3 = BasicConv2d(3, 32, kernel_size=3, stride=2)
        self.Conv2d_2a_3x3 = BasicConv2d(32, 32, kernel_size=3)
        self.Conv2d_2b_3x3 = BasicConv2d(32, 64, kernel_size=3, padding=1)
        self.maxpool1 = nn.MaxPool2d(kernel_size=3, stride=2)
        self.Conv2d_3b_1x1 = BasicConv2d(64, 80, kernel_size=1)
        self.Conv2d_4a_3x3 = BasicConv2d(80, 192, kernel_size=3)
        self.maxpool2 = nn.MaxPool2d(kernel_size=3, stride=2)
        self.Mixed_5b = InceptionA(192, pool_features=32)
        if variant == "v3":
            self.Mixed_5c = InceptionA(256, pool_features=64)
            self.Mixed_5d = InceptionA(288, pool_features=64)
            self.Mixed_6a = InceptionB(288)
            self.Mixed_6b = InceptionC(768, channels_7x7=128)
            self.Mixed_6c = InceptionC(768, channels_7x7=160)
            self.Mixed_6d = InceptionC(768, channels_7x7=160)
            self.Mixed_6e = InceptionC(768, channels_7x7=192)
            self.AuxLogits = InceptionAux(768, num_classes) if aux_logits else None
            self.Mixed_7a = InceptionD(768)
            self.Mixed_7b = InceptionE(1280)
            self.Mixed_7c = InceptionE(2048)
            width = 2048
        else:
            self.Mixed_6e = InceptionC(256, channels_7x7=192)  # input adapted to Mixed_5b
            self.AuxLogits = None
            width = 768
        self.avgpool = nn.AdaptiveAvgPool2d((1, 1))
        self.dropouts = nn.ModuleDict({s: MCDropout(dropout) for s in dropout_after})
        self.fc = nn.Linear(width, num_classes)
        self.num_features = width
        self._init_weights()

    def _init_weights(self) -> None:
        # torchvision's init: truncated normal (sd 0.1, or the module's stddev), BN = identity
        for m in self.modules():
            if isinstance(m, (nn.Conv2d, nn.Linear)):
                sd = float(getattr(m, "stddev", 0.1))
                nn.init.trunc_normal_(m.weight, mean=0.0, std=sd, a=-2, b=2)
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)

    @property
    def split(self) -> int:
        """Number of stages before the first dropout point (all stages if none)."""
        for i, name in enumerate(self.stages):
            if name in self.dropouts:
                return i + 1
        return len(self.stages)

    def features(self, x: Tensor) -> Tensor:
        """The deterministic part: stages up to the first dropout point (not the dropout).

        ``x``: ``[batch, 3, H, W]`` → ``[batch, ...]`` (pooled stages are flattened).
        """
        split = self.split
        for name in self.stages[:split]:  # no dropout point before the split
            x = getattr(self, name)(x)
        return torch.flatten(x, 1) if self.stages[split - 1] == "avgpool" else x

    def stochastic(self, h: Tensor) -> Tensor:
        """The rest: first dropout, later stages, ``fc``: ``[batch, ...]`` → ``[batch, C]``."""
        split = self.split
        if self.stages[split - 1] in self.dropouts:
            h = self.dropouts[self.stages[split - 1]](h)
        for name in self.stages[split:]:
            h = getattr(self, name)(h)
            if name in self.dropouts:
                h = self.dropouts[name](h)
        return self.fc(torch.flatten(h, 1))

    def forward(self, x: Tensor) -> Tensor:
        return self.stochastic(self.features(x))


def build_model(name: str = "inception-s", num_classes: int = 4, *, dropout: float,
                dropout_after: Sequence[str] = DEFAULT_DROPOUT_AFTER,
                weights: str | Path | None = None) -> InceptionNet:
    """The network of a registered model (:mod:`robot.model.registry`), weights loaded.

    Parameters
    ----------
    name
        A registered model: ``inception-s``, ``inception-ri``, ``inception-pt`` ...
    num_classes
        Outputs (4 platforms).
    dropout, dropout_after
        Dropout rate and placement (see :class:`InceptionNet`).
    weights
        For ``inception-pt``: the local file of torchvision ``inception_v3``
        ImageNet weights (a state dict saved with ``torch.save``), required; for
        ``inception-s``: a trunk file (:func:`robot.model.trunk_file.load_trunk`),
        optional; refused by models that take none.

    Returns
    -------
    InceptionNet
        In training mode, on the CPU. ``inception-pt`` gets every ImageNet
        weight except ``fc`` (replaced for ``num_classes`` outputs).

    Examples
    --------
    >>> build_model("inception-ri", dropout=0.25).fc.in_features
    2048
    """
    return build_registered(name, num_classes=num_classes, dropout=dropout,
                            dropout_after=tuple(dropout_after), weights=weights).net


def build_inception(spec: ModelSpec, *, num_classes: int, dropout: float,
                    dropout_after: tuple[str, ...],
                    weights: str | Path | None) -> BuiltModel:
    """The registry's builder of the Inception-v3 kinds (:mod:`robot.model.registry`):
    Inception-v3, with the ImageNet ``weights`` loaded if given (:func:`load_pretrained`).
    (Inception-S and its trunks: :func:`robot.model.trunk_file.build_with_trunk`.)"""
    net = InceptionNet("v3", num_classes=num_classes, dropout=dropout,
                       dropout_after=dropout_after)
    if weights is not None:
        load_pretrained(net, weights)
    return BuiltModel(net)


def load_pretrained(net: InceptionNet, path: str | Path) -> InceptionNet:
    """Load torchvision ``inception_v3`` weights from a local file into ``net`` (not ``fc``).

    The file is a state dict (``torch.save(model.state_dict(), path)``) with
    torchvision's parameter names; ``AuxLogits.*`` entries are ignored, as is
    ``fc`` when its shape differs (a 1000-class ImageNet head for a 4-class
    task). Any other missing, unexpected or mis-shaped entry is an error that
    names it.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such weights file (inception-pt loads ImageNet weights "
                         "from a local file; nothing is downloaded)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise ModelError(f"{path}: not a readable torch state dict "
                         f"({weights_only_refusal(exc)})") from None
    if isinstance(state, dict) and "state_dict" in state and isinstance(state["state_dict"], dict):
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise ModelError(f"{path}: expected a state dict (name -> tensor)")
    own = net.state_dict()
    state = {k: v for k, v in state.items() if not k.startswith("AuxLogits.")}
    faults = []
    missing = sorted(k for k in own if k not in state and not k.startswith("fc."))
    unexpected = sorted(k for k in state if k not in own)
    if missing:
        faults.append(f"missing {len(missing)} parameter(s), e.g. {', '.join(missing[:3])}")
    if unexpected:
        faults.append(f"unexpected {len(unexpected)} parameter(s), e.g. "
                      f"{', '.join(unexpected[:3])}")
    for key, value in state.items():
        if key in own and not key.startswith("fc.") and tuple(value.shape) != tuple(
                own[key].shape):
            faults.append(f"{key}: shape {list(value.shape)}, expected {list(own[key].shape)}")
    if faults:
        raise ModelError(f"{path}: not torchvision inception_v3 weights: " + "; ".join(faults[:5]))
    keep = {k: v for k, v in state.items()
            if not (k.startswith("fc.") and tuple(v.shape) != tuple(own[k].shape))}
    net.load_state_dict(keep, strict=False)
    return net
