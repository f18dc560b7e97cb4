"""Pile fabrics: velvet (cut pile), corduroy (cut pile in wales) and terry (loop pile).

A pile fabric carries extra yarn standing up from a ground cloth; the gel
meets the pile's tips, not the ground (units: mm, larger = higher):

**Velvet** (``structure: velvet``): a dense, short cut pile. Tufts are rooted
on a lattice of ``tufts_per_cm`` × ``tufts_per_cm`` (each root moved by
``spacing_jitter`` × the pitch, SD: cut pile splays). A tuft of diameter
``tuft_diameter_mm`` and height ``H = pile_height_mm`` leans
``lay_lean_deg`` (λ) from the vertical towards ``lay_angle_deg`` (φ, in the
sample's plane, 0 = +x): seen from above it is a segment from its root to
its tip, ``H sin λ`` long, its axis rising from 0 at the root to
``H cos λ + ε`` at the tip (ε ~ N(0, (``height_cv`` H)²): the shearing leaves
tips nearly level). Its cross-section is circular; the surface is the
maximum over tufts (:func:`robot.fabrics.textile.splat_segments`), floored at the
ground (0). The gel only reaches the top tenths of a millimetre, so what it
feels is the field of tips: their size, density, level and lay.

**Corduroy** (``structure: corduroy``): cut pile in ribs (*wales*) along the
*y* axis, ``wales_per_cm`` of them, over a plain-woven ground (the woven model
of :mod:`robot.fabrics.woven` with ``ground_ends_per_cm``, ``ground_picks_per_cm``
and ``ground_diameter_mm``). A rib of width ``w = cord_fill · p``
(``p = 10 / wales_per_cm``) has a rounded cross-section
``H (1 - |2u / w|^2.5)^(1/2.5)`` (``u`` = distance from the rib's centre,
``H = pile_height_mm``) and carries velvet-like tufts (``tufts_per_cm``,
``tuft_diameter_mm``, ``height_cv``, lay along the rib), whose tips follow it.
Between ribs the ground weave shows.

**Terry** (``structure: terry``): uncut loops of a plied pile yarn
(``yarn_diameter_mm``) standing on both faces, ``loops_per_cm`` along *x* by
``rows_per_cm`` along *y* (roots jittered by ``spacing_jitter``). Seen from
above, a loop's crown is an arch ``loop_width_mm`` wide in a vertical plane
turned by θ ~ N(``loop_angle_deg``, ``angle_sd_deg``²) (loops flop); along it
(fraction ``t``) its axis is at ``h - 4 s (t - 1/2)²`` (``s`` =
``loop_sag_mm``, ``h`` = ``pile_height_mm`` + N(0, (``height_cv``
``pile_height_mm``)²)). Surface = maximum over loops, floored at the ground.

Random piles (:func:`sample_velvet`, :func:`sample_corduroy`, :func:`sample_terry`,
for :func:`robot.fabrics.sampler.random_fabric`): **velvet** 25–60 tufts/cm,
tuft 0.7–1.1 × their spacing, pile 0.6–2.0 mm, lean 0–50°, any lay direction;
**corduroy** 1.5–7 wales/cm, fill 0.7–0.9, rib 0.4–1.3 mm high; **terry** 7–13
loops/cm, rows 0.8–1.1 × loops, yarn 0.3–0.55 mm, loop 0.7–1.3 mm wide, 1.5–3
mm high.

Examples
--------
>>> v = VelvetParams(id="P1")
>>> h = pile_swatch(v, 64)
>>> h.shape, h.dtype
((64, 64), dtype('float32'))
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
    jittered_lattice,
    polyline_segments,
    splat_segments,
)
from robot.fabrics.woven import FabricParams, woven_height

__all__ = [
    "CorduroyParams",
    "TerryParams",
    "VelvetParams",
    "pile_swatch",
    "rib_profile",
    "sample_corduroy",
    "sample_terry",
    "sample_velvet",
]


class VelvetParams(FamilyParams):
    """A cut-pile velvet (see the module docstring)."""

    structure: Literal["velvet"] = "velvet"
    tufts_per_cm: float = Field(30.0, gt=3, le=100, description="tuft rows and columns per cm")
    tuft_diameter_mm: float = Field(0.25, gt=0.02, le=2.0)
    pile_height_mm: float = Field(1.5, gt=0.1, le=10.0)
    height_cv: float = Field(0.04, ge=0.0, le=0.5, description="SD of tip height / pile height")
    lay_angle_deg: float = Field(90.0, ge=-360.0, le=360.0,
                                 description="direction the pile lies towards (0 = +x)")
    lay_lean_deg: float = Field(20.0, ge=0.0, le=75.0, description="tilt of the tufts")
    spacing_jitter: float = Field(0.25, ge=0.0, le=0.5,
                                  description="SD of tuft roots / lattice pitch")

    @model_validator(mode="after")
    def _tufts_reach(self) -> VelvetParams:
        span = self.pile_height_mm * math.sin(math.radians(self.lay_lean_deg))
        if span > 3.0:
            raise ValueError(f"pile_height_mm {self.pile_height_mm} at lay_lean_deg "
                             f"{self.lay_lean_deg} lies {span:.2f} mm flat (at most 3 mm)")
        return self


class CorduroyParams(FamilyParams):
    """A corduroy: ribs of cut pile over a plain-woven ground (see the module docstring)."""

    structure: Literal["corduroy"] = "corduroy"
    wales_per_cm: float = Field(4.0, gt=0.5, le=12, description="ribs (cords) per cm")
    cord_fill: float = Field(0.8, gt=0.2, le=1.0, description="rib width / rib pitch")
    pile_height_mm: float = Field(0.8, gt=0.05, le=5.0, description="rib height above ground")
    tufts_per_cm: float = Field(35.0, gt=3, le=100)
    tuft_diameter_mm: float = Field(0.22, gt=0.02, le=2.0)
    height_cv: float = Field(0.05, ge=0.0, le=0.5, description="SD of tip height / pile height")
    lay_lean_deg: float = Field(15.0, ge=0.0, le=75.0, description="tilt along the rib")
    ground_ends_per_cm: float = Field(30.0, gt=2, le=80)
    ground_picks_per_cm: float = Field(26.0, gt=2, le=80)
    ground_diameter_mm: float = Field(0.25, gt=0.02, le=2.0)
    spacing_jitter: float = Field(0.03, ge=0.0, le=0.5, description="relative SD of rib spacing")


class TerryParams(FamilyParams):
    """A terry (towelling) loop pile (see the module docstring)."""

    structure: Literal["terry"] = "terry"
    loops_per_cm: float = Field(8.0, gt=1, le=40, description="loops per cm along x")
    rows_per_cm: float = Field(7.0, gt=1, le=40, description="loop rows per cm along y")
    yarn_diameter_mm: float = Field(0.45, gt=0.05, le=3.0)
    loop_width_mm: float = Field(1.1, gt=0.1, le=5.0)
    loop_sag_mm: float = Field(0.2, ge=0.0, le=3.0)
    pile_height_mm: float = Field(2.5, gt=0.2, le=10.0)
    height_cv: float = Field(0.05, ge=0.0, le=0.5)
    loop_angle_deg: float = Field(90.0, ge=-180.0, le=180.0,
                                  description="mean crown direction (90 = along y, the warp)")
    angle_sd_deg: float = Field(35.0, ge=0.0, le=180.0)
    spacing_jitter: float = Field(0.2, ge=0.0, le=0.5, description="SD of loop roots / pitch")


def rib_profile(u_mm: np.ndarray, width_mm: float, height_mm: float) -> np.ndarray:
    """Corduroy rib cross-section ``H (1 - |2u/w|^2.5)^(1/2.5)``, ``-inf`` outside the rib.

    Examples
    --------
    >>> rib_profile(np.array([0.0, 0.5, 2.0]), width_mm=2.0, height_mm=1.0).round(4)
    array([1.    , 0.9251,   -inf])
    """
    v = np.abs(2.0 * np.asarray(u_mm, dtype=np.float64) / width_mm)
    out = np.full(v.shape, -np.inf)
    inside = v < 1.0
    out[inside] = height_mm * (1.0 - v[inside] ** 2.5) ** (1.0 / 2.5)
    return out


def _tufts(height: np.ndarray, rng: np.random.Generator, *, per_cm: float, diameter: float,
           pile: float, cv: float, lay_deg: float, lean_deg: float, jitter: float,
           base: np.ndarray | None = None) -> np.ndarray:
    """Splat a lattice of leaning cut-pile tufts onto ``height`` (tips on ``base`` if given)."""
    size = height.shape[0]
    pitch = 10.0 / per_cm / MM_PER_PX
    lean, lay = math.radians(lean_deg), math.radians(lay_deg)
    span = pile * math.sin(lean) / MM_PER_PX
    x, y = jittered_lattice(pitch, pitch, jitter, size, rng, margin_px=span + pitch)
    tip = pile * math.cos(lean) + cv * pile * rng.standard_normal(x.shape)
    rise = np.zeros_like(tip)
    if base is not None:   # the tips follow a shape (corduroy's ribs): lift each tuft
        rc = np.clip(np.rint(y), 0, size - 1).astype(np.int64)
        cc = np.clip(np.rint(x), 0, size - 1).astype(np.int64)
        lift = base[rc, cc]
        ok = np.isfinite(lift)
        x, y, tip, rise = x[ok], y[ok], tip[ok], lift[ok] - pile * math.cos(lean)
    x1 = x + span * math.cos(lay)
    y1 = y + span * math.sin(lay)
    # Only the upper part of a tuft can reach the gel; start its axis ~1.5 mm below the tip.
    keep = min(1.0, 1.5 / max(pile, 1e-9))
    x0 = x1 - keep * (x1 - x)
    y0 = y1 - keep * (y1 - y)
    z1 = tip + rise
    z0 = z1 - keep * pile * math.cos(lean)
    return splat_segments(height, x0, y0, z0, x1, y1, z1, np.float64(diameter / 2.0))


def _velvet(params: VelvetParams, size: int, rng: np.random.Generator) -> np.ndarray:
    height = np.zeros((size, size))
    return _tufts(height, rng, per_cm=params.tufts_per_cm, diameter=params.tuft_diameter_mm,
                  pile=params.pile_height_mm, cv=params.height_cv, lay_deg=params.lay_angle_deg,
                  lean_deg=params.lay_lean_deg, jitter=params.spacing_jitter)


def _corduroy(params: CorduroyParams, size: int, rng: np.random.Generator) -> np.ndarray:
    ground = woven_height(FabricParams(
        id="ground", weave="plain", ends_per_cm=params.ground_ends_per_cm,
        picks_per_cm=params.ground_picks_per_cm, warp_diameter_mm=params.ground_diameter_mm,
        weft_diameter_mm=params.ground_diameter_mm, hairiness_mm=0.0, waviness_mm=0.0,
        seed=params.seed), size).astype(np.float64)
    pitch = 10.0 / params.wales_per_cm / MM_PER_PX
    rib_x = centres(pitch, params.spacing_jitter, size, rng)
    coords = np.arange(size, dtype=np.float64)
    k = np.clip(np.searchsorted(rib_x, coords), 1, len(rib_x) - 1)
    nearest = np.where(coords - rib_x[k - 1] < rib_x[k] - coords, rib_x[k - 1], rib_x[k])
    width = params.cord_fill * 10.0 / params.wales_per_cm
    ribs = rib_profile((coords - nearest) * MM_PER_PX, width, params.pile_height_mm)
    shape = np.broadcast_to(ribs[None, :], (size, size))
    # the tufts' tips follow the rib's cross-section; 1 mm of each tuft is drawn
    tuft_pile = min(params.pile_height_mm, 1.0)
    pile = _tufts(np.full((size, size), -np.inf), rng, per_cm=params.tufts_per_cm,
                  diameter=params.tuft_diameter_mm, pile=tuft_pile,
                  cv=params.height_cv * params.pile_height_mm / tuft_pile, lay_deg=90.0,
                  lean_deg=params.lay_lean_deg, jitter=0.25, base=shape)
    # the pile's body under the tips, so the gel cannot reach the ground between tufts
    body = np.where(np.isfinite(shape), shape - 0.15 * params.tuft_diameter_mm, -np.inf)
    return np.maximum(np.maximum(ground, body), pile)


def _terry(params: TerryParams, size: int, rng: np.random.Generator) -> np.ndarray:
    px, py = 10.0 / params.loops_per_cm / MM_PER_PX, 10.0 / params.rows_per_cm / MM_PER_PX
    half = params.loop_width_mm / 2.0 / MM_PER_PX
    x, y = jittered_lattice(px, py, params.spacing_jitter, size, rng, margin_px=half + px,
                            stagger=True)
    theta = np.radians(params.loop_angle_deg + params.angle_sd_deg * rng.standard_normal(x.shape))
    top = params.pile_height_mm * (1.0 + params.height_cv * rng.standard_normal(x.shape))
    t = np.linspace(0.0, 1.0, 7)
    along = (t - 0.5)[None, :] * 2.0 * half
    xs = x[:, None] + along * np.cos(theta)[:, None]
    ys = y[:, None] + along * np.sin(theta)[:, None]
    zs = top[:, None] - 4.0 * params.loop_sag_mm * (t[None, :] - 0.5) ** 2
    height = np.zeros((size, size))
    return splat_segments(height, *polyline_segments(xs, ys, zs),
                          np.float64(params.yarn_diameter_mm / 2.0))


def pile_swatch(params: VelvetParams | CorduroyParams | TerryParams, size: int) -> np.ndarray:
    """Height map (mm, float32, ``size`` square) of a velvet, corduroy or terry."""
    rng = np.random.default_rng(params.seed)
    if isinstance(params, VelvetParams):
        height = _velvet(params, size, rng)
    elif isinstance(params, CorduroyParams):
        height = _corduroy(params, size, rng)
    else:
        height = _terry(params, size, rng)
    height = finish_surface(height, rng, params.hairiness_mm, params.waviness_mm)
    return height.astype(np.float32)


def sample_velvet(rng: np.random.Generator) -> dict[str, Any]:
    """A random velvet's own parameters (ranges in the module docstring)."""
    tufts = uniform(rng, 25, 60)
    return {"tufts_per_cm": tufts, "tuft_diameter_mm": 10 / tufts * uniform(rng, 0.7, 1.1),
            "pile_height_mm": uniform(rng, 0.6, 2.0), "lay_lean_deg": uniform(rng, 0.0, 50.0),
            "lay_angle_deg": uniform(rng, 0.0, 360.0), "height_cv": uniform(rng, 0.02, 0.12),
            "spacing_jitter": uniform(rng, 0.15, 0.35)}


def sample_corduroy(rng: np.random.Generator) -> dict[str, Any]:
    """A random corduroy's own parameters (ranges in the module docstring)."""
    return {"wales_per_cm": uniform(rng, 1.5, 7.0), "cord_fill": uniform(rng, 0.7, 0.9),
            "pile_height_mm": uniform(rng, 0.4, 1.3), "tufts_per_cm": uniform(rng, 30, 50),
            "lay_lean_deg": uniform(rng, 5, 30), "height_cv": uniform(rng, 0.02, 0.08)}


def sample_terry(rng: np.random.Generator) -> dict[str, Any]:
    """A random terry's own parameters (ranges in the module docstring)."""
    loops = uniform(rng, 7, 13)
    return {"loops_per_cm": loops, "rows_per_cm": loops * uniform(rng, 0.8, 1.1),
            "yarn_diameter_mm": uniform(rng, 0.3, 0.55), "loop_width_mm": uniform(rng, 0.7, 1.3),
            "pile_height_mm": uniform(rng, 1.5, 3.0), "loop_sag_mm": uniform(rng, 0.1, 0.3),
            "height_cv": uniform(rng, 0.02, 0.06), "angle_sd_deg": uniform(rng, 20, 50)}


register_structure("velvet", VelvetParams, pile_swatch, family="pile", sample=sample_velvet,
                   stream=4)
register_structure("corduroy", CorduroyParams, pile_swatch, family="pile",
                   sample=sample_corduroy, stream=5)
register_structure("terry", TerryParams, pile_swatch, family="pile", sample=sample_terry,
                   stream=6)
