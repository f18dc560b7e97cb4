"""Geometry shared by the fabric families' height maps: scale, yarn spacing, yarn segments.

Every family (:mod:`robot.fabrics.woven` for weaves, :mod:`robot.fabrics.knits`,
:mod:`robot.fabrics.piles`, :mod:`robot.fabrics.nonwovens`) builds a height map
(mm, larger = higher, i.e. nearer the gel) of a square sample at the GelSight
Mini's scale :data:`MM_PER_PX`. The pieces they share live here:

- :func:`centres`: yarn (wale, course, tuft row) centre lines, spaced ``pitch``
  apart with a neighbour-correlated relative jitter;
- :func:`splat_segments`: the upper surface of many straight yarn segments.
  A segment runs from ``(x0, y0)`` to ``(x1, y1)`` (pixels) with its axis at
  height ``z0 → z1`` (mm, linear along it) and a circular cross-section of
  radius ``r``; at a pixel whose distance to the axis is ``δ < r`` its surface
  is ``z(t) + sqrt(r² - δ²)`` (``t`` = the nearest point's fraction along the
  axis, clipped to [0, 1], so the ends are hemispheres). The height map is the
  maximum over segments, so a yarn over another hides it. A yarn thinner than
  a pixel is drawn with a footprint of at least :data:`MIN_FOOTPRINT_PX`
  (its height profile stretched to it): the gel cannot resolve it anyway.
  Curved yarns (loops, legs that dive under their neighbours) are polylines;
- :func:`finish_surface`: hairiness (fine, half-rectified relief of SD
  ``hairiness_mm``) and cloth waviness (SD ``waviness_mm``, scale ~4 mm).

:class:`FamilyParams` is the base of every non-woven family's parameters: it
carries the ``structure:`` name (the catalogue's key to the family), the
sample's seed and the finish, and hashes its physical parameters like
:class:`robot.fabrics.woven.FabricParams` does.
"""

from __future__ import annotations

import hashlib
import json
import re
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = [
    "MIN_FOOTPRINT_PX",
    "MM_PER_PX",
    "SWATCH_PX",
    "FamilyParams",
    "centres",
    "finish_surface",
    "jittered_lattice",
    "polyline_segments",
    "splat_segments",
]

MM_PER_PX = 0.0634
"""Millimetres per pixel of the GelSight Mini's 320×240 image."""

SWATCH_PX = 640
"""Side of a fabric sample's height map in pixels (≈ 40.6 mm)."""

MIN_FOOTPRINT_PX = 0.75
"""Smallest half-width (pixels) a yarn segment is drawn with."""

_ID = re.compile(r"[A-Za-z0-9]+")


class FabricIdentity(BaseModel):
    """What every fabric model shares: a checked ``id`` and the hash of its physical parameters.

    The base of :class:`robot.fabrics.woven.FabricParams` (wovens) and
    :class:`FamilyParams` (every other family); it declares no field, so the
    subclasses' field order, and hence their hashes, are their own. (Every
    subclass declares ``id`` and ``name``; type checkers are told so here.)
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    if TYPE_CHECKING:
        id: str
        name: str

    @field_validator("id", check_fields=False)
    @classmethod
    def _id_is_fabric_id(cls, value: str) -> str:
        if not _ID.fullmatch(value):
            raise ValueError(f"fabric id {value!r} must be letters and digits")
        return value

    def physical(self) -> dict[str, Any]:
        """The parameters that shape the height map (everything but ``id`` and ``name``)."""
        return self.model_dump(exclude={"id", "name"})

    @property
    def param_hash(self) -> str:
        """SHA-256 (hex, 16 chars) of :meth:`physical`: changes iff the height map may change."""
        text = json.dumps(self.physical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


class FamilyParams(FabricIdentity):
    """Parameters every non-woven family shares (lengths in mm)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(description="fabric id, letters and digits")
    name: str = Field("", description="human-readable description")
    structure: str = Field(description="the family: which height-map model builds it")
    hairiness_mm: float = Field(0.004, ge=0.0, le=0.1, description="SD of fine fibre relief")
    waviness_mm: float = Field(0.01, ge=0.0, le=0.2, description="SD of ~4 mm cloth waviness")
    spacing_jitter: float = Field(0.05, ge=0.0, le=0.5,
                                  description="relative SD of yarn / stitch / tuft spacing")
    seed: int = Field(0, ge=0, description="seed of this sample's irregularities")


def centres(pitch_px: float, jitter: float, size: int, rng: np.random.Generator) -> np.ndarray:
    """Yarn centre positions (pixels) covering [-3 pitch, size + 3 pitch].

    Successive spacings are ``pitch_px * exp(jitter * N(0, 1))``, half of each
    smoothed with its neighbours (real spacing irregularity is correlated).
    """
    from scipy.ndimage import gaussian_filter1d  # here: every tart command reads the catalogue

    n = int(np.ceil(size / pitch_px)) + 6
    steps = pitch_px * np.exp(jitter * rng.standard_normal(n))
    if jitter > 0 and n > 3:
        steps = 0.5 * steps + 0.5 * gaussian_filter1d(steps, 1.5, mode="wrap")
    return np.cumsum(steps) - 3 * pitch_px


def jittered_lattice(pitch_x_px: float, pitch_y_px: float, jitter: float, size: int,
                     rng: np.random.Generator, *, margin_px: float = 0.0,
                     stagger: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Points of a rectangular lattice over the sample, each moved by ``jitter`` × pitch (SD).

    ``stagger`` shifts every other row by half a column (a brick / satin
    arrangement). Returns flat ``x`` and ``y`` arrays (pixels) covering
    ``[-margin_px, size + margin_px]``.
    """
    nx = int(np.ceil((size + 2 * margin_px) / pitch_x_px)) + 2
    ny = int(np.ceil((size + 2 * margin_px) / pitch_y_px)) + 2
    row, col = np.mgrid[0:ny, 0:nx].astype(np.float64)
    x = col * pitch_x_px - margin_px - pitch_x_px
    y = row * pitch_y_px - margin_px - pitch_y_px
    if stagger:
        x = x + (row % 2) * pitch_x_px / 2.0
    x = x + jitter * pitch_x_px * rng.standard_normal(x.shape)
    y = y + jitter * pitch_y_px * rng.standard_normal(y.shape)
    return x.ravel(), y.ravel()


def splat_segments(out: np.ndarray, x0: np.ndarray, y0: np.ndarray, z0: np.ndarray,
                   x1: np.ndarray, y1: np.ndarray, z1: np.ndarray, radius: np.ndarray,
                   *, chunk_px: int = 3_000_000) -> np.ndarray:
    """Raise ``out`` (mm, in place) to the upper surface of straight yarn segments.

    Parameters
    ----------
    out
        Height map (mm) of shape ``(size, size)``; modified in place and returned.
    x0, y0, x1, y1
        End points of each segment's axis, pixels (column, row), shape ``[n]``.
    z0, z1
        Height of the axis at each end, mm, shape ``[n]``.
    radius
        Yarn radius, mm, shape ``[n]`` (or a scalar).
    chunk_px
        Pixels evaluated per block (bounds the memory).

    Examples
    --------
    >>> h = np.full((9, 9), -1.0)
    >>> r = 2 * MM_PER_PX
    >>> _ = splat_segments(h, np.array([4.0]), np.array([4.0]), np.array([0.0]),
    ...                    np.array([4.0]), np.array([4.0]), np.array([0.0]), np.array([r]))
    >>> round(float(h[4, 4] / r), 6), bool(h[4, 0] == -1.0)
    (1.0, True)
    """
    size_y, size_x = out.shape
    x0, y0, z0, x1, y1, z1 = (np.asarray(a, dtype=np.float64).ravel()
                              for a in (x0, y0, z0, x1, y1, z1))
    radius = np.broadcast_to(np.asarray(radius, dtype=np.float64), x0.shape).ravel()
    reach = np.maximum(radius / MM_PER_PX, MIN_FOOTPRINT_PX)  # footprint half-width, px
    keep = ((np.maximum(x0, x1) + reach >= 0) & (np.minimum(x0, x1) - reach <= size_x - 1)
            & (np.maximum(y0, y1) + reach >= 0) & (np.minimum(y0, y1) - reach <= size_y - 1))
    if not keep.any():
        return out
    x0, y0, z0, x1, y1, z1, radius, reach = (a[keep] for a in
                                             (x0, y0, z0, x1, y1, z1, radius, reach))
    half = int(np.ceil(np.max(np.maximum(np.abs(x1 - x0), np.abs(y1 - y0)) / 2.0 + reach))) + 1
    offsets = np.arange(-half, half + 1, dtype=np.float64)
    oy, ox = (a.ravel() for a in np.meshgrid(offsets, offsets, indexing="ij"))
    per_chunk = max(1, chunk_px // len(ox))
    flat = out.reshape(-1)
    for start in range(0, len(x0), per_chunk):
        s = slice(start, start + per_chunk)
        cx = np.rint((x0[s] + x1[s]) / 2.0)[:, None]
        cy = np.rint((y0[s] + y1[s]) / 2.0)[:, None]
        px = cx + ox[None, :]
        py = cy + oy[None, :]
        dx = (x1[s] - x0[s])[:, None]
        dy = (y1[s] - y0[s])[:, None]
        length2 = dx ** 2 + dy ** 2
        t = ((px - x0[s][:, None]) * dx + (py - y0[s][:, None]) * dy) / np.where(
            length2 > 0, length2, 1.0)
        t = np.clip(t, 0.0, 1.0)
        ex = px - (x0[s][:, None] + t * dx)
        ey = py - (y0[s][:, None] + t * dy)
        u2 = (ex ** 2 + ey ** 2) / reach[s][:, None] ** 2    # (distance / footprint)^2
        inside = (u2 < 1.0) & (px >= 0) & (px <= size_x - 1) & (py >= 0) & (py <= size_y - 1)
        r = radius[s][:, None]
        z = z0[s][:, None] + t * (z1[s] - z0[s])[:, None] + r * np.sqrt(np.maximum(1.0 - u2, 0.0))
        index = (py * size_x + px).astype(np.int64)
        np.maximum.at(flat, index[inside], z[inside])
    return out


def polyline_segments(x: np.ndarray, y: np.ndarray, z: np.ndarray
                      ) -> tuple[np.ndarray, ...]:
    """Consecutive-point segments of polylines ``[n, k]`` as flat ``x0, y0, z0, x1, y1, z1``."""
    return (x[:, :-1].ravel(), y[:, :-1].ravel(), z[:, :-1].ravel(),
            x[:, 1:].ravel(), y[:, 1:].ravel(), z[:, 1:].ravel())


def finish_surface(height: np.ndarray, rng: np.random.Generator, hairiness_mm: float,
                   waviness_mm: float) -> np.ndarray:
    """Add hairiness and waviness (see the module docstring) to a float64 height map.

    The same operations, in the same order of random draws, as the woven model's.
    """
    from scipy.ndimage import gaussian_filter

    size = height.shape[0]
    if hairiness_mm > 0:
        hair = gaussian_filter(rng.standard_normal((size, size)), 0.8, mode="wrap")
        hair *= hairiness_mm / max(hair.std(), 1e-12)
        height = height + np.maximum(hair, 0.0) * 1.5 + 0.25 * hair
    if waviness_mm > 0:
        wave = gaussian_filter(rng.standard_normal((size, size)), 4.0 / MM_PER_PX / 2.0,
                               mode="wrap")
        height = height + wave * (waviness_mm / max(wave.std(), 1e-12))
    return height
