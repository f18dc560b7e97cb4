"""What a GelSight sees change between two touches of one fabric: pretraining augmentations.

Two touches of one fabric differ in more than the pose the renderer varies. A lab's
sensor presses harder or softer, its LEDs age and its gel wears. :func:`gelsight_views`
draws each of these per view, on copies already in the learner's scale (after
:func:`~robot.model.learner.rotated_crops`), so a contrastive trunk is taught to ignore
them:

- **pressure**: a deeper press deforms the gel more, so the signal about the no-contact
  frame grows: ``x' = c + s (x - c)`` with ``s`` log-uniform in ``[1 / p, p]``
  (``c`` = 0 on background-subtracted views, the view's channel means on raw ones);
- **lighting**: each LED channel's gain ``g_c`` uniform in ``[1 - l, 1 + l]`` and a
  linear illumination ramp across the gel, ``a u + b v`` (``u, v`` in ``[-1, 1]``,
  ``a, b`` uniform in ``[-l/2, l/2]``): ``x' = g_c x + a u + b v``;
- **gel wear**: a blur of the elastomer's response (Gaussian, ``sigma`` uniform in
  ``[0, w]`` pixels), a dead patch with probability ``1/4`` (a disc of radius ``h/8``
  where the coating is worn off and the view shows the no-contact frame, i.e. ``c``),
  and pixel noise (standard deviation uniform in ``[0, n]``).

Every number comes from the ``numpy`` generator given, so the views are reproducible;
nothing here is drawn unless pretraining asks for it (``augment`` not empty), so a
recipe without augmentation keeps its weights bit for bit.

Examples
--------
>>> import numpy as np, torch
>>> views = torch.ones(2, 3, 8, 8)
>>> out = gelsight_views(views, np.random.default_rng(0), background=True)
>>> out.shape
torch.Size([2, 3, 8, 8])
>>> bool(torch.equal(gelsight_views(views, np.random.default_rng(0), background=True), out))
True
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812 - the usual name
from torch import Tensor

__all__ = ["KINDS", "blur", "dead_patch", "gelsight_views", "lighting", "pressure"]

KINDS = ("pressure", "lighting", "wear")
"""The augmentations :func:`gelsight_views` can apply (``wear``: blur, dead patch, noise)."""

PRESSURE = 1.3
"""Largest factor ``p`` of the pressure scaling (and ``1 / p`` the smallest)."""
LIGHT = 0.1
"""Largest relative change ``l`` of an LED channel's gain."""
BLUR = 1.0
"""Largest blur ``w`` (pixels of the view)."""
NOISE = 0.02
"""Largest pixel noise ``n`` (learner scale: the grey range is 2)."""
DEAD_PATCH = 0.25
"""Probability of a worn-off patch in a view."""


def _centre(views: Tensor, background: bool) -> Tensor:
    if background:
        return torch.zeros(views.shape[0], views.shape[1], 1, 1)
    return views.mean(dim=(2, 3), keepdim=True)


def pressure(views: Tensor, scale: np.ndarray, centre: Tensor) -> Tensor:
    """``centre + scale (views - centre)``, one scale per view."""
    s = torch.as_tensor(np.asarray(scale, dtype=np.float32)).view(-1, 1, 1, 1)
    return centre + s * (views - centre)


def lighting(views: Tensor, gain: np.ndarray, ramp: np.ndarray) -> Tensor:
    """``gain[i, c] * views + ramp[i, 0] u + ramp[i, 1] v`` with ``u, v`` in ``[-1, 1]``
    across the columns and rows."""
    _, _, rows, cols = views.shape
    u = torch.linspace(-1.0, 1.0, cols).view(1, 1, 1, cols)
    v = torch.linspace(-1.0, 1.0, rows).view(1, 1, rows, 1)
    g = torch.as_tensor(np.asarray(gain, dtype=np.float32)).view(*views.shape[:2], 1, 1)
    r = torch.as_tensor(np.asarray(ramp, dtype=np.float32))
    return g * views + r[:, 0].view(-1, 1, 1, 1) * u + r[:, 1].view(-1, 1, 1, 1) * v


def blur(views: Tensor, sigma: np.ndarray) -> Tensor:
    """Each view blurred by a normalised Gaussian of its ``sigma`` (pixels; 0 leaves it).

    The kernel sums to one and the borders are reflected, so a uniform view stays
    uniform and the mean of a view barely moves.
    """
    out = views.clone()
    for i, s in enumerate(np.asarray(sigma, dtype=np.float64)):
        if s <= 0.05:
            continue
        radius = max(1, int(np.ceil(3 * s)))
        taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / s) ** 2)
        k = torch.as_tensor(taps / taps.sum(), dtype=torch.float32)
        x = views[i:i + 1]
        channels = x.shape[1]
        x = F.pad(x, (radius, radius, 0, 0), mode="reflect")
        x = F.conv2d(x, k.view(1, 1, 1, -1).expand(channels, 1, 1, -1), groups=channels)
        x = F.pad(x, (0, 0, radius, radius), mode="reflect")
        out[i:i + 1] = F.conv2d(x, k.view(1, 1, -1, 1).expand(channels, 1, -1, 1),
                                groups=channels)
    return out


def dead_patch(views: Tensor, centres: np.ndarray, radius: float, fill: Tensor,
               which: np.ndarray) -> Tensor:
    """Views ``which`` get ``fill`` inside a disc of ``radius`` pixels about ``centres``
    (``[n, 2]`` as row, column)."""
    _, _, rows, cols = views.shape
    yy, xx = torch.meshgrid(torch.arange(rows, dtype=torch.float32),
                            torch.arange(cols, dtype=torch.float32), indexing="ij")
    out = views.clone()
    for i in np.flatnonzero(which):
        inside = (yy - float(centres[i, 0])) ** 2 + (xx - float(centres[i, 1])) ** 2 <= radius ** 2
        out[i] = torch.where(inside, fill[i].expand(-1, rows, cols), out[i])
    return out


def gelsight_views(views: Tensor, rng: np.random.Generator, *, background: bool,
                   kinds: tuple[str, ...] = KINDS) -> Tensor:
    """Pressure, lighting and gel wear drawn per view (see the module docstring).

    Parameters
    ----------
    views
        ``[n, 3, rows, cols]`` in the learner's scale.
    rng
        Draws every random number, in a fixed order.
    background
        Whether the views are background-subtracted (their no-contact level is 0).
    kinds
        Which of :data:`KINDS` to apply. Every number is drawn whichever are, so two
        choices of ``kinds`` see the same pressures, gains and patches.
    """
    unknown = set(kinds) - set(KINDS)
    if unknown:
        raise ValueError(f"augmentations {sorted(unknown)}: not among {', '.join(KINDS)}")
    n, channels, rows, cols = views.shape
    scale = np.exp(rng.uniform(-np.log(PRESSURE), np.log(PRESSURE), n))
    gain = rng.uniform(1 - LIGHT, 1 + LIGHT, (n, channels))
    ramp = rng.uniform(-LIGHT / 2, LIGHT / 2, (n, 2))
    sigma = rng.uniform(0.0, BLUR, n)
    which = rng.random(n) < DEAD_PATCH
    centres = np.column_stack([rng.uniform(0, rows, n), rng.uniform(0, cols, n)])
    noise_sd = rng.uniform(0.0, NOISE, n)
    noise = rng.standard_normal((n, channels, rows, cols)).astype(np.float32)
    centre = _centre(views, background)
    out = pressure(views, scale, centre) if "pressure" in kinds else views
    if "lighting" in kinds:
        out = lighting(out, gain, ramp)
    if "wear" in kinds:
        out = dead_patch(blur(out, sigma), centres, rows / 8, centre, which)
        out = out + torch.as_tensor(noise_sd, dtype=torch.float32).view(-1, 1, 1, 1) \
            * torch.from_numpy(noise)
    return out
