"""A fixed texture filter bank: a trunk that needs no training.

:class:`FilterBankNet` turns a tactile image into rotation-tolerant texture
statistics with fixed filters, in the spirit of Portilla & Simoncelli's texture
statistics and scattering transforms (Bruna & Mallat 2013):

1. the grey image (mean of the three channels);
2. complex Gabor filters at :data:`SCALES` wavelengths and :data:`ORIENTATIONS`
   orientations; their energy (modulus), log-compressed, where the filter lies wholly
   inside the image (a padded border would add edges that turn with the image);
3. per channel, the spatial mean and standard deviation of that energy;
4. rotation tolerance: for each scale and statistic, the magnitude of the discrete
   Fourier transform over the orientations (a rotation of the fabric cyclically
   shifts its orientation profile, which leaves the magnitude unchanged).

It has the interface the learner uses of :class:`~robot.model.inception.InceptionNet`
(``stages``, ``split``, ``dropouts``, :meth:`features`, :meth:`stochastic`,
``fc``), so a trial trains an MC-dropout head on it exactly as on a CNN trunk. A
batch-norm layer standardises the statistics; its statistics are set from the
trial's own touches (the head mode's calibration).

Examples
--------
>>> import torch
>>> net = FilterBankNet(dropout=0.25).eval()
>>> net.features(torch.zeros(2, 3, 72, 96)).shape
torch.Size([2, 40])
"""

from __future__ import annotations

import math
from pathlib import Path

import torch
import torch.nn.functional as F  # noqa: N812 - the usual name
from torch import Tensor, nn

from robot.model.inception import MCDropout
from robot.model.registry import BuiltModel, ModelSpec

__all__ = ["ORIENTATIONS", "SCALES", "FilterBankNet", "build_filterbank", "gabor_bank"]

SCALES = (2.5, 4.0, 6.5, 10.5)
"""Wavelengths (pixels of the learner's input) of the Gabor filters."""
ORIENTATIONS = 8
"""Orientations per scale, over 0-180 degrees."""


def gabor_bank(scales: tuple[float, ...] = SCALES, orientations: int = ORIENTATIONS
               ) -> tuple[Tensor, Tensor]:
    """Real and imaginary parts of zero-mean complex Gabor filters, one per (scale,
    orientation): two tensors ``[len(scales) * orientations, 1, k, k]`` (k odd, the
    largest wavelength's support), each filter of unit L2 norm."""
    size = int(2 * math.ceil(max(scales)) + 1)
    half = size // 2
    y, x = torch.meshgrid(torch.arange(-half, half + 1, dtype=torch.float64),
                          torch.arange(-half, half + 1, dtype=torch.float64), indexing="ij")
    real, imag = [], []
    for wavelength in scales:
        sigma = 0.56 * wavelength  # about one octave of bandwidth
        envelope = torch.exp(-(x ** 2 + y ** 2) / (2 * sigma ** 2))
        for k in range(orientations):
            theta = math.pi * k / orientations
            phase = 2 * math.pi * (x * math.cos(theta) + y * math.sin(theta)) / wavelength
            for part, out in ((torch.cos(phase), real), (torch.sin(phase), imag)):
                g = envelope * part
                g = g - envelope * (g.sum() / envelope.sum())  # zero mean: no DC response
                out.append(g / g.norm())
    return (torch.stack(real).unsqueeze(1).float(), torch.stack(imag).unsqueeze(1).float())


class FilterBankNet(nn.Module):
    """Fixed Gabor-energy statistics, batch norm, MC dropout and a linear layer.

    Parameters
    ----------
    num_classes
        Outputs of ``fc``.
    dropout
        Rate of the dropout before ``fc``.
    background
        Optional no-contact frame ``[3, H, W]`` in the learner's scale, subtracted
        from every input before the filters (``None``: the raw image).
    """

    stages = ("bank", "avgpool")

    def __init__(self, num_classes: int = 4, *, dropout: float,
                 background: Tensor | None = None) -> None:
        super().__init__()
        real, imag = gabor_bank()
        self.register_buffer("real", real)
        self.register_buffer("imag", imag)
        self.register_buffer("background", background if background is not None
                             else torch.zeros(0))
        self.num_features = 2 * len(SCALES) * (ORIENTATIONS // 2 + 1)
        self.norm = nn.BatchNorm2d(self.num_features)
        self.dropouts = nn.ModuleDict({"avgpool": MCDropout(dropout)})
        self.fc = nn.Linear(self.num_features, num_classes)

    @property
    def split(self) -> int:
        return len(self.stages)

    def statistics(self, x: Tensor) -> Tensor:
        """``[batch, 3, H, W]`` → ``[batch, num_features]`` rotation-tolerant statistics."""
        if self.background.numel():
            x = x - F.interpolate(self.background.unsqueeze(0), size=x.shape[-2:],
                                  mode="bilinear", align_corners=False)
        grey = x.mean(dim=1, keepdim=True)  # filtered without padding: no border artefacts
        energy = torch.log1p(10.0 * torch.hypot(F.conv2d(grey, self.real),
                                                F.conv2d(grey, self.imag)))
        stats = torch.stack([energy.mean(dim=(2, 3)), energy.std(dim=(2, 3))], dim=1)
        stats = stats.reshape(len(x), 2, len(SCALES), ORIENTATIONS)
        invariant = torch.fft.rfft(stats, dim=-1).abs()  # [batch, 2, scales, O/2 + 1]
        return invariant.reshape(len(x), -1)

    def features(self, x: Tensor) -> Tensor:
        """Standardised statistics ``[batch, num_features]`` (the deterministic part)."""
        h = self.statistics(x)
        return self.norm(h[:, :, None, None]).flatten(1)

    def stochastic(self, h: Tensor) -> Tensor:
        return self.fc(self.dropouts["avgpool"](h))

    def forward(self, x: Tensor) -> Tensor:
        return self.stochastic(self.features(x))


def build_filterbank(spec: ModelSpec, *, num_classes: int, dropout: float,
                     dropout_after: tuple[str, ...], weights: str | Path | None) -> BuiltModel:
    """The registry's builder of ``filterbank`` (:mod:`robot.model.registry`): fixed filters,
    dropout before ``fc`` whatever ``dropout_after`` says, no weights file."""
    return BuiltModel(FilterBankNet(num_classes=num_classes, dropout=dropout))
