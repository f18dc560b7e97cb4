"""Weft-knitted fabrics: single jersey, rib and interlock, seen from their technical face.

A weft knit is rows (*courses*) of loops, each drawn through the loop below
it; the loops of one needle form a column (a *wale*). The model draws the
technical face, where every stitch shows as a "V" of its two legs
(units: mm; wales run along the sample's *y* axis, courses along *x*):

- Wale centres are ``p_w = 10 / wales_per_cm`` apart, course centres
  ``p_c = 10 / courses_per_cm``, each spacing perturbed by ``spacing_jitter``.
- A loop of length ``ℓ`` (``loop_length_mm``) is two legs plus a head and a
  sinker arc, each arc about a semicircle of diameter ``p_w / 2``; so a leg is
  ``L = (ℓ - π p_w / 2) / 2`` long (Peirce's loop model, simplified). Typical
  relaxed cotton jersey has ``ℓ ≈ 5 p_c`` (Munden's ``k_c = c ℓ ≈ 5``).
- A leg of yarn of diameter ``d`` runs from the bottom of the V, ``0.3 d``
  beside the wale centre, up and outwards to ``p_w / 2 - 0.3 d`` beside it:
  horizontal travel ``Δu = p_w / 2 - 0.6 d``, vertical span
  ``Δv = sqrt(L² - Δu²)`` (> ``p_c``: legs overlap the next course, as the
  loop is drawn through it). The V is centred on its course.
- Along a leg (fraction ``t`` from the bottom) its axis lies
  ``-dive · (d / 2) · (1 - sin(π t))`` below the mid-plane: it dives under
  the neighbouring loops at both ends and is highest in the middle. Its
  cross-section is circular; the surface is the maximum over all legs
  (:func:`robot.fabrics.textile.splat_segments`), floored at ``-(1 + dive) d / 2``.

Rib (``structure: rib``) alternates ``face_wales`` face wales with
``back_wales`` back wales (1x1, 2x2 rib...). From the face a back wale shows
only the heads of its loops — a short horizontal arc across the wale at every
course — set ``rib_depth_mm`` below the face wales (the relaxed rib draws
its face wales together over them).

Interlock (``structure: interlock``) is two 1x1 ribs knitted into each other:
from either side every wale is a face wale, but the wales of the second rib
are knitted on the other feeder, so alternate wales are shifted by half a
course. It is denser and smoother than jersey (give it a smaller ``dive``).

Random knits (:func:`sample_jersey`, :func:`sample_rib`, :func:`sample_interlock`,
for :func:`robot.fabrics.sampler.random_fabric`): 8–18 wales/cm (interlock
12–20); courses = wales × U(1.2, 1.45) (Munden's k_c / k_w ≈ 1.3); loop length
``ℓ = k_c / courses`` with k_c ~ U(4.5, 5.5) (interlock U(4.2, 5.0)); yarn
0.25–0.40 × the wale spacing; spacing jitter 0.02–0.08; dive 0.5–1.0
(interlock 0.2–0.6); ribs 1x1, 2x2, 2x1 or 3x1, 0.15–0.4 mm deep.

Examples
--------
>>> k = KnitParams(id="K1", structure="jersey", wales_per_cm=14, courses_per_cm=18,
...                loop_length_mm=2.8)
>>> h = knit_swatch(k, 96)
>>> h.shape, h.dtype
((96, 96), dtype('float32'))
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from robot.fabrics.structures import register_structure, uniform
from robot.fabrics.textile import (
    MM_PER_PX,
    FamilyParams,
    centres,
    finish_surface,
    polyline_segments,
    splat_segments,
)

__all__ = [
    "InterlockParams",
    "KnitParams",
    "RibParams",
    "knit_swatch",
    "leg_geometry",
    "sample_interlock",
    "sample_jersey",
    "sample_rib",
]

_LEG_POINTS = 7  # polyline points along a leg (6 segments)


class KnitParams(FamilyParams):
    """A single-jersey weft knit (see the module docstring)."""

    structure: Literal["jersey"] = "jersey"
    wales_per_cm: float = Field(12.0, gt=2, le=40, description="wales (loop columns) per cm")
    courses_per_cm: float = Field(16.0, gt=2, le=50, description="courses (loop rows) per cm")
    yarn_diameter_mm: float = Field(0.3, gt=0.03, le=2.0)
    loop_length_mm: float = Field(3.0, gt=0.2, le=30.0, description="yarn length of one loop")
    dive: float = Field(0.8, ge=0.0, le=2.0,
                        description="how far a leg's ends sink, in yarn radii")

    @model_validator(mode="after")
    def _legs_fit(self) -> KnitParams:
        pw, pc = 10.0 / self.wales_per_cm, 10.0 / self.courses_per_cm
        if 0.6 * self.yarn_diameter_mm >= pw / 2:
            raise ValueError(f"yarn_diameter_mm {self.yarn_diameter_mm} is too thick for "
                             f"wales_per_cm {self.wales_per_cm} (needs < {pw / 1.2:.3f} mm)")
        leg, du, dv = leg_geometry(self)
        if leg <= du:
            raise ValueError(f"loop_length_mm {self.loop_length_mm} is too short for "
                             f"wales_per_cm {self.wales_per_cm} (needs > "
                             f"{math.pi * pw / 2 + 2 * du:.3f} mm)")
        if dv > 3.0 * pc:
            raise ValueError(f"loop_length_mm {self.loop_length_mm} is too long for "
                             f"courses_per_cm {self.courses_per_cm}: a leg would span "
                             f"{dv / pc:.1f} courses (at most 3)")
        return self


class RibParams(KnitParams):
    """A rib knit: ``face_wales`` face wales, then ``back_wales`` back wales, repeated."""

    structure: Literal["rib"] = "rib"  # type: ignore[assignment]
    face_wales: int = Field(1, ge=1, le=8)
    back_wales: int = Field(1, ge=1, le=8)
    rib_depth_mm: float = Field(0.25, ge=0.0, le=2.0,
                                description="how far the back wales lie below the face")


class InterlockParams(KnitParams):
    """An interlock knit: alternate wales shifted by half a course."""

    structure: Literal["interlock"] = "interlock"  # type: ignore[assignment]
    dive: float = Field(0.4, ge=0.0, le=2.0,
                        description="how far a leg's ends sink, in yarn radii")


def leg_geometry(params: KnitParams) -> tuple[float, float, float]:
    """A leg's length ``L``, horizontal travel ``Δu`` and vertical span ``Δv`` (mm).

    Examples
    --------
    >>> L, du, dv = leg_geometry(KnitParams(id="x", wales_per_cm=10, courses_per_cm=10,
    ...                                     yarn_diameter_mm=0.25, loop_length_mm=4.0))
    >>> round(L, 4), round(du, 4), round(dv, 4)   # (4 - pi/2) / 2, 0.5 - 0.15
    (1.2146, 0.35, 1.1631)
    """
    pw = 10.0 / params.wales_per_cm
    leg = (params.loop_length_mm - math.pi * pw / 2.0) / 2.0
    du = pw / 2.0 - 0.6 * params.yarn_diameter_mm
    dv = math.sqrt(max(leg ** 2 - du ** 2, 0.0))
    return leg, du, dv


def _v_legs(x: np.ndarray, y: np.ndarray, params: KnitParams, r: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polylines ``[2 n, k]`` (px, px, mm) of the two legs of the V stitches centred at (x, y)."""
    _, du, dv = leg_geometry(params)
    u0 = 0.6 * r / MM_PER_PX
    u1 = u0 + du / MM_PER_PX
    t = np.linspace(0.0, 1.0, _LEG_POINTS)
    z = -params.dive * r * (1.0 - np.sin(np.pi * t))
    rows = y[:, None] + (0.5 - t[None, :]) * dv / MM_PER_PX   # bottom (larger row) to top
    spread = u0 + (u1 - u0) * t[None, :]
    xs = np.concatenate([x[:, None] - spread, x[:, None] + spread])
    ys = np.concatenate([rows, rows])
    zs = np.broadcast_to(z, xs.shape)
    return xs, ys, zs


def _heads(x: np.ndarray, y: np.ndarray, params: KnitParams, r: float, depth: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polylines of the loop heads of back wales, seen from the face (a shallow arc)."""
    pw = 10.0 / params.wales_per_cm / MM_PER_PX
    t = np.linspace(0.0, 1.0, _LEG_POINTS)
    xs = x[:, None] + (t[None, :] - 0.5) * 0.9 * pw
    ys = np.broadcast_to(y[:, None], xs.shape)
    z = -depth - params.dive * r * (1.0 - np.sin(np.pi * t))
    return xs, ys, np.broadcast_to(z, xs.shape)


def knit_swatch(params: KnitParams, size: int) -> np.ndarray:
    """Height map (mm, float32, ``size`` square) of a weft knit (jersey, rib or interlock)."""
    rng = np.random.default_rng(params.seed)
    r = params.yarn_diameter_mm / 2.0
    wale_x = centres(10.0 / params.wales_per_cm / MM_PER_PX, params.spacing_jitter, size, rng)
    course_pitch = 10.0 / params.courses_per_cm / MM_PER_PX
    course_y = centres(course_pitch, params.spacing_jitter, size, rng)
    wale, course = np.meshgrid(np.arange(len(wale_x)), np.arange(len(course_y)), indexing="ij")
    x = wale_x[wale].ravel().astype(np.float64)
    y = course_y[course].ravel().astype(np.float64)
    wale = wale.ravel()
    if isinstance(params, InterlockParams):
        y = y + (wale % 2) * course_pitch / 2.0
    depth = params.rib_depth_mm if isinstance(params, RibParams) else 0.0
    floor = -(1.0 + params.dive) * r - depth
    height = np.full((size, size), floor, dtype=np.float64)
    if isinstance(params, RibParams):
        face = (wale % (params.face_wales + params.back_wales)) < params.face_wales
        parts = [_v_legs(x[face], y[face], params, r),
                 _heads(x[~face], y[~face], params, r, depth)]
    else:
        parts = [_v_legs(x, y, params, r)]
    for xs, ys, zs in parts:
        splat_segments(height, *polyline_segments(xs, ys, zs), np.float64(r))
    height = finish_surface(height, rng, params.hairiness_mm, params.waviness_mm)
    return height.astype(np.float32)


def _sample_knit(rng: np.random.Generator, wales: tuple[float, float],
                 kc: tuple[float, float]) -> dict[str, Any]:
    w = uniform(rng, *wales)
    courses = w * uniform(rng, 1.2, 1.45)
    return {"wales_per_cm": w, "courses_per_cm": courses,
            "loop_length_mm": 10 * uniform(rng, *kc) / courses,
            "yarn_diameter_mm": 10 / w * uniform(rng, 0.25, 0.40),
            "spacing_jitter": uniform(rng, 0.02, 0.08)}


def sample_jersey(rng: np.random.Generator) -> dict[str, Any]:
    """A random jersey's own parameters (ranges in the module docstring)."""
    return {**_sample_knit(rng, (8, 18), (4.5, 5.5)), "dive": uniform(rng, 0.5, 1.0)}


def sample_rib(rng: np.random.Generator) -> dict[str, Any]:
    """A random rib's own parameters: a jersey's, plus the rib."""
    face, back = [(1, 1), (2, 2), (2, 1), (3, 1)][int(rng.integers(4))]
    return {**sample_jersey(rng), "face_wales": face, "back_wales": back,
            "rib_depth_mm": uniform(rng, 0.15, 0.4)}


def sample_interlock(rng: np.random.Generator) -> dict[str, Any]:
    """A random interlock's own parameters (denser than jersey, smaller dive)."""
    return {**_sample_knit(rng, (12, 20), (4.2, 5.0)), "dive": uniform(rng, 0.2, 0.6)}


register_structure("jersey", KnitParams, knit_swatch, family="knit", sample=sample_jersey,
                   stream=1)
register_structure("rib", RibParams, knit_swatch, family="knit", sample=sample_rib, stream=2)
register_structure("interlock", InterlockParams, knit_swatch, family="knit",
                   sample=sample_interlock, stream=3)
