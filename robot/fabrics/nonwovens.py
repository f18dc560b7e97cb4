"""Nonwoven felt and open leno mesh.

**Felt** (``structure: felt``) is a random mat of fibres, entangled by
needling or fulling, with no yarns and no repeat (units: mm). The model
draws the mat's surface layer as fibre *runs*, the visible stretches of
fibres between the points where they dive into the mat:

- runs of length ``fibre_run_mm`` start at uniform positions with uniform
  headings θ₀ (an isotropic mat) and bend with a constant curvature
  κ ~ N(0, ``curl_per_mm``²) (wool's crimp), so a run follows
  ``(x, y)(s) = (x₀, y₀) + ∫₀ˢ (cos(θ₀ + κσ), sin(θ₀ + κσ)) dσ``;
- a run lies at a depth z₀ ~ U(-``loft_mm``, 0) in the surface layer and
  tilts through it, ``z(s) = z₀ + τ (s - ℓ/2)``, τ ~ N(0, (``loft_mm`` / ℓ)²);
- there are ``coverage · A / (ℓ d)`` runs over an area ``A`` (``coverage`` =
  how many fibre diameters ``d`` cover each point of the face, on average);
- the surface is the highest fibre top ``z + d / 2`` at each pixel (a fibre
  thinner than a pixel is drawn one pixel wide: the gel cannot resolve it),
  pixels no fibre reaches lie at ``-loft_mm - d``, and the map is smoothed
  with a 0.7-pixel Gaussian (anti-aliasing).

The result is fine, smooth and isotropic: no direction is special, which
:mod:`tests.robot.test_fabric_families` checks on its power spectrum.

**Leno** (``structure: leno``) is an open mesh weave (marquisette, gauze):
warp ends work in pairs, ``pairs_per_cm`` of them, the *doup* end of each
pair crossing over its straight *standard* end between every two picks
(``picks_per_cm``), which locks the picks in place and leaves open cells.
The standard end's axis is at 0, along *y* at the pair's centre ``x_j``; the
weft's axes at 0, along *x*; the doup end's axis at
``x_j + a cos φ``, height ``(r_w + r_d)(1 + sin² φ) / 2`` with
``φ = π (y - y_0) / p_pick`` (beside the standard end at a pick, on top of
it half-way between picks; ``a`` = ``doup_offset`` × (``r_w + r_d``)).
Cross-sections are circular (radii ``r = diameter / 2``); the open cells
show the table beneath, at ``-2 max(r)``.

Random ones (:func:`sample_felt`, :func:`sample_leno`, for
:func:`robot.fabrics.sampler.random_fabric`): **felt** fibres 0.02–0.05 mm,
runs 1–3.5 mm, coverage 2–5, curl 0.2–0.8 rad/mm, loft 0.05–0.25 mm;
**leno** 4–12 pairs/cm, picks 0.8–1.3 × pairs, yarns 0.15–0.30 × the pair
spacing. Felt is the ``nonwoven`` family, leno the ``mesh`` family.

Examples
--------
>>> h = felt_swatch(FeltParams(id="N1", coverage=1.0), 48)
>>> h.shape, h.dtype
((48, 48), dtype('float32'))
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from pydantic import Field

from robot.fabrics.structures import register_structure, uniform
from robot.fabrics.textile import (
    MM_PER_PX,
    FamilyParams,
    centres,
    finish_surface,
    polyline_segments,
    splat_segments,
)

__all__ = ["FeltParams", "LenoParams", "felt_swatch", "leno_swatch", "sample_felt",
           "sample_leno"]

_STEP_PX = 0.5          # sampling step along a fibre run
_RUNS_PER_CHUNK = 20_000


class FeltParams(FamilyParams):
    """A needled or fulled felt (see the module docstring)."""

    structure: Literal["felt"] = "felt"
    fibre_diameter_mm: float = Field(0.03, gt=0.005, le=0.5)
    fibre_run_mm: float = Field(2.0, gt=0.1, le=20.0,
                                description="visible length of a fibre between dives")
    coverage: float = Field(3.0, gt=0.0, le=20.0, description="fibre diameters over each point")
    curl_per_mm: float = Field(0.5, ge=0.0, le=10.0, description="SD of curvature, rad/mm")
    loft_mm: float = Field(0.12, gt=0.0, le=2.0, description="depth of the surface layer")


class LenoParams(FamilyParams):
    """A leno (gauze, marquisette) mesh (see the module docstring)."""

    structure: Literal["leno"] = "leno"
    pairs_per_cm: float = Field(6.0, gt=1, le=30, description="warp pairs per cm")
    picks_per_cm: float = Field(6.0, gt=1, le=40)
    warp_diameter_mm: float = Field(0.3, gt=0.03, le=2.0, description="standard end")
    doup_diameter_mm: float = Field(0.3, gt=0.03, le=2.0, description="crossing end")
    weft_diameter_mm: float = Field(0.32, gt=0.03, le=2.0)
    doup_offset: float = Field(1.0, ge=0.0, le=3.0,
                               description="doup end's sideways travel / (r_w + r_d)")


def felt_swatch(params: FeltParams, size: int) -> np.ndarray:
    """Height map (mm, float32, ``size`` square) of a felt."""
    rng = np.random.default_rng(params.seed)
    run_px = params.fibre_run_mm / MM_PER_PX
    span = size + 2 * run_px
    n = round(params.coverage * (span * MM_PER_PX) ** 2
              / (params.fibre_run_mm * params.fibre_diameter_mm))
    k = max(2, math.ceil(run_px / _STEP_PX) + 1)
    s = np.linspace(0.0, run_px, k)                              # px along the run
    r = params.fibre_diameter_mm / 2.0
    flat = np.full(size * size, -np.inf)
    for start in range(0, n, _RUNS_PER_CHUNK):
        m = min(_RUNS_PER_CHUNK, n - start)
        x0 = rng.uniform(-run_px, size + run_px, m)
        y0 = rng.uniform(-run_px, size + run_px, m)
        theta0 = rng.uniform(0.0, 2.0 * math.pi, m)
        kappa = params.curl_per_mm * rng.standard_normal(m) * MM_PER_PX    # rad/px
        z0 = rng.uniform(-params.loft_mm, 0.0, m)
        tilt = params.loft_mm / params.fibre_run_mm * rng.standard_normal(m)
        heading = theta0[:, None] + kappa[:, None] * s[None, :]
        x = x0[:, None] + np.cumsum(np.cos(heading), axis=1) * (s[1] - s[0])
        y = y0[:, None] + np.cumsum(np.sin(heading), axis=1) * (s[1] - s[0])
        z = z0[:, None] + tilt[:, None] * (s[None, :] - run_px / 2.0) * MM_PER_PX + r
        col, row = np.rint(x).astype(np.int64), np.rint(y).astype(np.int64)
        ok = (col >= 0) & (col < size) & (row >= 0) & (row < size)
        np.maximum.at(flat, (row * size + col)[ok], z[ok])
    height = flat.reshape(size, size)
    height = np.where(np.isfinite(height), height, -params.loft_mm - 2.0 * r)
    from scipy.ndimage import gaussian_filter

    height = gaussian_filter(height, 0.7, mode="nearest")
    height = finish_surface(height, rng, params.hairiness_mm, params.waviness_mm)
    return height.astype(np.float32)


def leno_swatch(params: LenoParams, size: int) -> np.ndarray:
    """Height map (mm, float32, ``size`` square) of a leno mesh."""
    rng = np.random.default_rng(params.seed)
    rw, rd, rf = (params.warp_diameter_mm / 2.0, params.doup_diameter_mm / 2.0,
                  params.weft_diameter_mm / 2.0)
    pair_pitch = 10.0 / params.pairs_per_cm / MM_PER_PX
    pick_pitch = 10.0 / params.picks_per_cm / MM_PER_PX
    pair_x = centres(pair_pitch, params.spacing_jitter, size, rng)
    pick_y = centres(pick_pitch, params.spacing_jitter, size, rng)
    floor = -2.0 * max(rw, rd, rf)
    height = np.full((size, size), floor)
    # straight standard ends and weft picks, one segment per cell
    y_a, y_b = pick_y[:-1], pick_y[1:]
    xs, ya = np.meshgrid(pair_x, y_a, indexing="ij")
    _, yb = np.meshgrid(pair_x, y_b, indexing="ij")
    zeros = np.zeros(xs.size)
    splat_segments(height, xs.ravel(), ya.ravel(), zeros, xs.ravel(), yb.ravel(), zeros,
                   np.float64(rw))
    x_a, x_b = pair_x[:-1], pair_x[1:]
    xa, ys = np.meshgrid(x_a, pick_y, indexing="ij")
    xb, _ = np.meshgrid(x_b, pick_y, indexing="ij")
    zeros = np.zeros(xa.size)
    splat_segments(height, xa.ravel(), ys.ravel(), zeros, xb.ravel(), ys.ravel(), zeros,
                   np.float64(rf))
    # doup ends: a sideways cosine between picks, on top of the standard end mid-way
    a = params.doup_offset * (rw + rd) / MM_PER_PX
    t = np.linspace(0.0, 1.0, 9)
    cell = np.arange(len(pick_y) - 1)
    y = pick_y[cell][:, None] + t[None, :] * (pick_y[cell + 1] - pick_y[cell])[:, None]
    phase = np.pi * (cell[:, None] + t[None, :])
    offset = a * np.cos(phase)
    z = (rw + rd) * (1.0 + np.sin(phase) ** 2) / 2.0
    px = (pair_x[:, None, None] + offset[None]).reshape(-1, len(t))
    py = np.broadcast_to(y[None], (len(pair_x), *y.shape)).reshape(-1, len(t))
    pz = np.broadcast_to(z[None], (len(pair_x), *z.shape)).reshape(-1, len(t))
    splat_segments(height, *polyline_segments(px, py, pz), np.float64(rd))
    height = finish_surface(height, rng, params.hairiness_mm, params.waviness_mm)
    return height.astype(np.float32)


def sample_felt(rng: np.random.Generator) -> dict[str, Any]:
    """A random felt's own parameters (ranges in the module docstring)."""
    return {"fibre_diameter_mm": uniform(rng, 0.02, 0.05),
            "fibre_run_mm": uniform(rng, 1.0, 3.5), "coverage": uniform(rng, 2.0, 5.0),
            "curl_per_mm": uniform(rng, 0.2, 0.8), "loft_mm": uniform(rng, 0.05, 0.25)}


def sample_leno(rng: np.random.Generator) -> dict[str, Any]:
    """A random leno's own parameters (ranges in the module docstring)."""
    pairs = uniform(rng, 4, 12)
    picks = pairs * uniform(rng, 0.8, 1.3)
    pitch = 10 / pairs
    return {"pairs_per_cm": pairs, "picks_per_cm": picks,
            "warp_diameter_mm": pitch * uniform(rng, 0.15, 0.3),
            "doup_diameter_mm": pitch * uniform(rng, 0.15, 0.3),
            "weft_diameter_mm": 10 / picks * uniform(rng, 0.15, 0.3)}


register_structure("felt", FeltParams, felt_swatch, family="nonwoven", sample=sample_felt,
                   stream=7)
register_structure("leno", LenoParams, leno_swatch, family="mesh", sample=sample_leno, stream=8)
