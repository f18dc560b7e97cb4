"""Woven fabrics: the weaves, their parameters (:class:`FabricParams`) and their height maps.

A woven fabric is described by a :class:`FabricParams` (weave, thread counts,
yarn geometry, twist, hairiness, slubs, irregular spacing); it is the
catalogue's default structure (an entry without ``structure:`` is ``woven``),
and the only model without a ``structure`` field (so F01–F25 keep their
hashes). :func:`woven_height` builds its height map at the GelSight Mini's
scale (:data:`~robot.fabrics.textile.MM_PER_PX` ≈ 0.0634 mm per pixel).

The woven height-map model (units: mm, larger = higher, i.e. nearer the gel):

- Warp ends run along the sample's *y* axis, weft picks along *x*. Their
  centre lines are spaced ``10 / ends_per_cm`` (``10 / picks_per_cm``) mm
  apart, each spacing perturbed by ``spacing_jitter`` (relative SD).
- A weave is a binary repeat ``W[pick, end]`` (1 = warp over weft). At every
  crossing the warp lies ``crimp`` × its thickness above (or below) the
  mid-plane and the weft opposite; between crossings the level follows a
  raised cosine, so floats stay up and interlacings dip.
- A yarn's cross-section is a superellipse of half-width ``d (1 + f) / 2`` and
  half-height ``d (1 - f) / 2`` (``d`` = diameter, ``f`` = ``flattening``),
  the exponent growing with ``f`` (flatter tops). Its diameter varies along the
  yarn by a log-normal factor (``slub_amplitude``, correlation length
  ``slub_length_mm``).
- Twist draws fibre ridges across each yarn at ``twist_angle_deg`` to its
  axis, ``twist_pitch_mm`` apart, ``twist_depth`` × the yarn's half-height
  deep. Hairiness adds a fine random relief (SD ``hairiness_mm``) and the
  cloth a gentle waviness (SD ``waviness_mm``, scale ~4 mm).
- The surface is the maximum of the warp and weft surfaces, floored at the
  depth of the gaps between yarns.

Random wovens (:func:`sample_woven`, for :func:`robot.fabrics.sampler.random_fabric`):
any weave of :data:`WEAVES`; 14–50 ends/cm, picks 0.5–1.0 × ends; each
yarn's diameter 0.55–0.95 × its spacing (the cover); flattening 0.15–0.45,
crimp 0.3–0.7, twist 15–35°, slubs 0–0.15, spacing jitter 0.02–0.12; one in
five weft-faced.

Examples
--------
>>> h = woven_height(FabricParams(id="x", weave="twill-3/1"), 128)
>>> h.shape, h.dtype
((128, 128), dtype('float32'))
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import ConfigDict, Field

from robot.fabrics.structures import register_structure, uniform
from robot.fabrics.textile import MM_PER_PX, FabricIdentity, centres, finish_surface

__all__ = ["WEAVES", "FabricParams", "sample_woven", "weave_repeat", "woven_height"]

WEAVES = (
    "plain", "twill-2/1", "twill-3/1", "twill-2/2", "broken-twill", "herringbone",
    "satin-5", "basket-2/2", "oxford",
)
Weave = Literal[
    "plain", "twill-2/1", "twill-3/1", "twill-2/2", "broken-twill", "herringbone",
    "satin-5", "basket-2/2", "oxford",
]


class FabricParams(FabricIdentity):
    """Parameters of one woven fabric (lengths in mm). See the module docstring."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(description="fabric id, letters and digits")
    name: str = Field("", description="human-readable description")
    weave: Weave = "plain"
    face: Literal["warp", "weft"] = Field(
        "warp", description="weft-faced inverts the weave (e.g. satin -> sateen)")
    direction: Literal["Z", "S"] = Field(
        "Z", description="twill line rising to the right (Z) or left (S)")
    herringbone_period: int = Field(8, ge=2, le=64, description="ends per herringbone stripe")
    ends_per_cm: float = Field(24.0, gt=2, le=80, description="warp density")
    picks_per_cm: float = Field(20.0, gt=2, le=80, description="weft density")
    warp_diameter_mm: float = Field(0.35, gt=0.02, le=2.0)
    weft_diameter_mm: float = Field(0.32, gt=0.02, le=2.0)
    flattening: float = Field(0.3, ge=0.0, lt=0.9, description="yarn flattening f in [0, 0.9)")
    crimp: float = Field(0.5, ge=0.0, le=2.0, description="over/under amplitude / yarn half-height")
    twist_angle_deg: float = Field(25.0, ge=0.0, lt=80.0)
    twist_pitch_mm: float = Field(0.12, gt=0.02, le=2.0)
    twist_depth: float = Field(0.15, ge=0.0, le=1.0)
    hairiness_mm: float = Field(0.004, ge=0.0, le=0.1)
    slub_amplitude: float = Field(0.05, ge=0.0, le=1.0, description="SD of log yarn diameter")
    slub_length_mm: float = Field(3.0, gt=0.1, le=50.0)
    spacing_jitter: float = Field(0.05, ge=0.0, le=0.5, description="relative SD of yarn spacing")
    waviness_mm: float = Field(0.01, ge=0.0, le=0.2)
    seed: int = Field(0, ge=0, description="seed of this sample's irregularities")


def weave_repeat(params: FabricParams) -> np.ndarray:
    """The weave's repeat ``W[pick, end]`` (1 = warp over weft), as a bool array.

    Examples
    --------
    >>> weave_repeat(FabricParams(id="x", weave="twill-2/1")).astype(int)
    array([[1, 1, 0],
           [0, 1, 1],
           [1, 0, 1]])
    """
    weave = params.weave
    if weave == "plain":
        w = np.array([[1, 0], [0, 1]])
    elif weave in ("twill-2/1", "twill-3/1", "twill-2/2"):
        over, under = (int(x) for x in weave.split("-")[1].split("/"))
        n = over + under
        i, j = np.mgrid[0:n, 0:n]
        w = ((j - i) % n) < over
    elif weave == "broken-twill":
        # 3/1 twill whose line reverses every two picks (the "broken twill" of denim).
        shifts = np.array([0, 1, 3, 2])
        i, j = np.mgrid[0:4, 0:4]
        w = ((j - shifts[i]) % 4) < 3
    elif weave == "herringbone":
        period = params.herringbone_period
        ends = np.arange(2 * period)
        zig = np.where(ends < period, ends, 2 * period - 1 - ends)
        i, j = np.mgrid[0:4, 0:2 * period]
        w = ((zig[j] - i) % 4) < 2
        # the repeat must tile: 4 picks by lcm(4, 2*period) ends
        reps = np.lcm(4, 2 * period) // (2 * period)
        w = np.tile(w, (1, reps))
    elif weave == "satin-5":
        i, j = np.mgrid[0:5, 0:5]
        w = j != (2 * i) % 5
    elif weave == "basket-2/2":
        i, j = np.mgrid[0:4, 0:4]
        w = ((i // 2) + (j // 2)) % 2 == 0
    elif weave == "oxford":
        i, j = np.mgrid[0:2, 0:4]
        w = (i + j // 2) % 2 == 0
    else:  # pragma: no cover - Literal guards this
        raise ValueError(weave)
    w = np.asarray(w, dtype=bool)
    if params.face == "weft":
        w = ~w
    if params.direction == "S":
        w = w[:, ::-1]
    return w


def _nearest(centres: np.ndarray, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the nearest centre and the signed distance to it."""
    k = np.clip(np.searchsorted(centres, coords), 1, len(centres) - 1)
    left, right = centres[k - 1], centres[k]
    take_left = (coords - left) < (right - coords)
    index = np.where(take_left, k - 1, k)
    return index, coords - centres[index]


def _bracket(centres: np.ndarray, coords: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the centre at or below each coordinate and the fraction to the next."""
    k = np.clip(np.searchsorted(centres, coords, side="right") - 1, 0, len(centres) - 2)
    frac = (coords - centres[k]) / (centres[k + 1] - centres[k])
    return k, np.clip(frac, 0.0, 1.0)


def _superellipse(u: np.ndarray, exponent: float) -> np.ndarray:
    """(1 - |u|^p)^(1/p) inside |u| < 1, -inf outside."""
    inside = np.abs(u) < 1.0
    out = np.full(u.shape, -np.inf, dtype=np.float64)
    out[inside] = (1.0 - np.abs(u[inside]) ** exponent) ** (1.0 / exponent)
    return out


def _along_noise(rng: np.random.Generator, n_yarns: int, size: int, sigma_px: float) -> np.ndarray:
    """Unit-SD noise along each yarn, correlation length ``sigma_px``: shape (n_yarns, size)."""
    from scipy.ndimage import gaussian_filter1d

    raw = rng.standard_normal((n_yarns, size))
    smooth = gaussian_filter1d(raw, max(sigma_px, 0.5), axis=1, mode="wrap")
    sd = smooth.std(axis=1, keepdims=True)
    return smooth / np.where(sd > 0, sd, 1.0)


def _yarn_surface(
    across: np.ndarray, along_px: np.ndarray, level: np.ndarray, slub: np.ndarray,
    diameter: float, params: FabricParams, twist_sign: float,
) -> np.ndarray:
    """Height of one yarn family at every pixel (mm), -inf where no yarn."""
    f = params.flattening
    half_width = diameter * (1.0 + f) / 2.0 * slub
    half_height = diameter * (1.0 - f) / 2.0 * slub
    profile = _superellipse(across / half_width, 2.0 + 4.0 * f)
    theta = np.deg2rad(params.twist_angle_deg) * twist_sign
    along_mm = along_px * MM_PER_PX
    ridges = np.cos(2 * np.pi * (along_mm * np.cos(theta) + across * np.sin(theta))
                    / params.twist_pitch_mm)
    relief = half_height * (profile * (1.0 - params.twist_depth * 0.5 * (1.0 - ridges)))
    return level * half_height + relief


def woven_height(params: FabricParams, size: int) -> np.ndarray:
    """Height map (mm, float32) of a woven fabric, not memoised (see the module docstring).

    Examples
    --------
    >>> woven_height(FabricParams(id="x"), 128).shape
    (128, 128)
    """
    return _make_swatch(params, size)


def _make_swatch(params: FabricParams, size: int) -> np.ndarray:
    rng = np.random.default_rng(params.seed)
    warp_pitch = 10.0 / params.ends_per_cm / MM_PER_PX
    weft_pitch = 10.0 / params.picks_per_cm / MM_PER_PX
    warp_x = centres(warp_pitch, params.spacing_jitter, size, rng)
    weft_y = centres(weft_pitch, params.spacing_jitter, size, rng)
    coords = np.arange(size, dtype=np.float64)

    end, dx_px = _nearest(warp_x, coords)        # per column
    pick, dy_px = _nearest(weft_y, coords)       # per row
    dx = dx_px * MM_PER_PX
    dy = dy_px * MM_PER_PX

    w = weave_repeat(params).astype(np.float64) * 2.0 - 1.0   # +1 warp over, -1 under
    n_picks, n_ends = w.shape

    # Warp level along y: interpolate the crossing levels between weft centres.
    k_y, s_y = _bracket(weft_y, coords)
    g_y = (1.0 - np.cos(np.pi * s_y)) / 2.0
    e = end[None, :] % n_ends
    lvl_a0 = w[k_y[:, None] % n_picks, e]
    lvl_a1 = w[(k_y[:, None] + 1) % n_picks, e]
    warp_level = params.crimp * (lvl_a0 * (1.0 - g_y[:, None]) + lvl_a1 * g_y[:, None])

    # Weft level along x: opposite of the warp at each crossing.
    k_x, s_x = _bracket(warp_x, coords)
    g_x = (1.0 - np.cos(np.pi * s_x)) / 2.0
    p = pick[:, None] % n_picks
    lvl_b0 = -w[p, k_x[None, :] % n_ends]
    lvl_b1 = -w[p, (k_x[None, :] + 1) % n_ends]
    weft_level = params.crimp * (lvl_b0 * (1.0 - g_x[None, :]) + lvl_b1 * g_x[None, :])

    # Slubs: log-normal diameter factor along each yarn.
    slub_sigma = params.slub_length_mm / MM_PER_PX / 2.0
    warp_slub = np.exp(params.slub_amplitude
                       * _along_noise(rng, len(warp_x), size, slub_sigma))[end, :].T
    weft_slub = np.exp(params.slub_amplitude
                       * _along_noise(rng, len(weft_y), size, slub_sigma))[pick, :]

    rows = np.broadcast_to(coords[:, None], (size, size))
    cols = np.broadcast_to(coords[None, :], (size, size))
    warp = _yarn_surface(np.broadcast_to(dx[None, :], (size, size)), rows, warp_level,
                         warp_slub, params.warp_diameter_mm, params, +1.0)
    weft = _yarn_surface(np.broadcast_to(dy[:, None], (size, size)), cols, weft_level,
                         weft_slub, params.weft_diameter_mm, params, -1.0)
    height = np.maximum(warp, weft)
    floor = -(1.0 + params.crimp) * max(params.warp_diameter_mm, params.weft_diameter_mm) \
        * (1.0 - params.flattening) / 2.0
    height = np.maximum(height, floor)

    height = finish_surface(height, rng, params.hairiness_mm, params.waviness_mm)
    return height.astype(np.float32)


def sample_woven(rng: np.random.Generator) -> dict[str, Any]:
    """A random woven's own parameters (ranges in the module docstring)."""
    ends = uniform(rng, 14, 50)
    picks = ends * uniform(rng, 0.5, 1.0)
    return {"weave": str(rng.choice(list(WEAVES))), "direction": str(rng.choice(["Z", "S"])),
            "face": str(rng.choice(["warp", "weft"], p=[0.8, 0.2])),
            "ends_per_cm": ends, "picks_per_cm": picks,
            "warp_diameter_mm": 10 / ends * uniform(rng, 0.55, 0.95),
            "weft_diameter_mm": 10 / picks * uniform(rng, 0.55, 0.95),
            "flattening": uniform(rng, 0.15, 0.45), "crimp": uniform(rng, 0.3, 0.7),
            "twist_angle_deg": uniform(rng, 15, 35), "slub_amplitude": uniform(rng, 0.0, 0.15),
            "spacing_jitter": uniform(rng, 0.02, 0.12)}


register_structure("woven", FabricParams, woven_height, family="woven", sample=sample_woven,
                   stream=0)
