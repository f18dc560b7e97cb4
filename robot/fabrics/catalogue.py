"""Fabrics: their parameters, the packaged catalogues, and their height maps; the weaves.

A woven fabric is described by a :class:`FabricParams` (weave, thread counts,
yarn geometry, twist, hairiness, slubs, irregular spacing). :func:`swatch`
turns the parameters into a height map of a square fabric sample at the
GelSight Mini's scale (:data:`MM_PER_PX` ≈ 0.0634 mm per pixel at 320×240),
which the synthetic sensor presses into the simulated gel (:mod:`robot.sensors.synthetic`).

Other families are a ``structure:`` each, registered in :data:`STRUCTURES`
(structure → parameter model, height-map function): weft knits ``jersey``,
``rib``, ``interlock`` (:mod:`robot.fabrics.knits`), piles ``velvet``,
``corduroy``, ``terry`` (:mod:`robot.fabrics.piles`), the nonwoven ``felt`` and
the open ``leno`` mesh (:mod:`robot.fabrics.nonwovens`); their shared geometry
is :mod:`robot.fabrics.textile`. An entry without ``structure:`` is ``woven``.

The catalogue of fabrics is a YAML file; two ship with the package
(:data:`PACKAGED_CATALOGUES`): ``wovens``, the default (``robot/fabrics.yaml``,
25 denim- and cotton-like fabrics F01–F25), and ``families``
(``robot/fabric-families.yaml``: knits, piles, felts and leno meshes). A
fabric may name another with ``like:`` and override only some parameters,
which is how the subtly different pairs are written. Loading validates every
field and names the file, line and field of each fault.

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

Examples
--------
>>> cat = load_catalogue()
>>> len(cat), cat["F01"].weave
(25, 'twill-3/1')
>>> h = swatch(cat["F01"], size_px=128)
>>> h.shape, h.dtype
((128, 128), dtype('float32'))
>>> families = load_catalogue("families")
>>> families["K04"].structure, families["K04"].face_wales
('rib', 1)
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator
from scipy.ndimage import gaussian_filter1d

from protocols.errors import ProtocolError
from protocols.protocol import load_protocol, register_protocol_kind
from robot.core.errors import CatalogueError
from robot.fabrics.knits import InterlockParams, KnitParams, RibParams, knit_swatch
from robot.fabrics.nonwovens import FeltParams, LenoParams, felt_swatch, leno_swatch
from robot.fabrics.piles import CorduroyParams, TerryParams, VelvetParams, pile_swatch
from robot.fabrics.textile import MM_PER_PX, SWATCH_PX, FabricIdentity, centres, finish_surface

__all__ = [
    "FAMILIES",
    "MM_PER_PX",
    "PACKAGED_CATALOGUES",
    "STRUCTURES",
    "SWATCH_PX",
    "WEAVES",
    "AnyFabric",
    "Catalogue",
    "FabricParams",
    "catalogue_path",
    "default_catalogue_path",
    "fabric_family",
    "load_catalogue",
    "swatch",
    "weave_repeat",
    "woven_height",
]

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


class _FabricEntry(BaseModel):
    """A catalogue entry as written: ``like:`` another fabric plus overrides."""

    model_config = ConfigDict(extra="allow", frozen=True)

    id: str
    like: str | None = None


class RenderSettings(BaseModel):
    """How the catalogue's fabrics are rendered into images (part of the difficulty)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    noise_sd: float = Field(1.5, ge=0.0, le=30.0, description="pixel noise SD, grey levels")
    gain_jitter: float = Field(0.02, ge=0.0, le=0.3, description="SD of per-touch light gain")
    shadow: bool = Field(False, description="taxim's contact-boundary shadows (slower)")


class _CatalogueFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    kind: Literal["fabric-catalogue"]
    name: str = "fabrics"
    description: str = ""
    render: RenderSettings = RenderSettings()
    defaults: dict[str, Any] = Field(default_factory=dict)

    @field_validator("defaults")
    @classmethod
    def _defaults_are_fabric_fields(cls, defaults: dict[str, Any]) -> dict[str, Any]:
        allowed = {f for model, _ in STRUCTURES.values() for f in model.model_fields}
        unknown = sorted(set(defaults) - allowed - {"id", "name", "structure"})
        if unknown:
            raise ValueError(f"not fabric parameters: {', '.join(unknown)}")
        return defaults
    fabrics: list[_FabricEntry] = Field(min_length=1)


register_protocol_kind("fabric-catalogue", _CatalogueFile)


class Catalogue(Mapping[str, "AnyFabric"]):
    """An ordered, read-only mapping of fabric id to its parameters (:data:`AnyFabric`)."""

    def __init__(self, fabrics: list[AnyFabric], render: RenderSettings | None = None,
                 name: str = "fabrics", path: Path | None = None):
        self._fabrics = {f.id: f for f in fabrics}
        self.render = render or RenderSettings()
        self.name = name
        self.path = path

    def __getitem__(self, fabric: str) -> AnyFabric:
        return self._fabrics[fabric]

    def __iter__(self) -> Iterator[str]:
        return iter(self._fabrics)

    def __len__(self) -> int:
        return len(self._fabrics)

    def __repr__(self) -> str:
        return f"Catalogue({self.name!r}, {len(self)} fabrics)"


PACKAGED_CATALOGUES = {"wovens": "fabrics.yaml", "families": "fabric-families.yaml"}
"""Catalogues shipped with the package, by name: ``wovens`` (the default, F01–F25)
and ``families`` (knits, piles, felts and leno meshes)."""


def default_catalogue_path() -> Path:
    """Path of the packaged 25-fabric catalogue."""
    return Path(str(resources.files("robot.fabrics") / "fabrics.yaml"))


def catalogue_path(catalogue: str | Path | None = None) -> Path:
    """The file a catalogue argument names: a packaged name, a path, or ``None`` (the default).

    A bare name of :data:`PACKAGED_CATALOGUES` (no folder, no suffix) is the
    packaged file; anything else is a path.

    Examples
    --------
    >>> catalogue_path("families").name
    'fabric-families.yaml'
    >>> catalogue_path("my/fabrics.yaml").as_posix()
    'my/fabrics.yaml'
    """
    if catalogue is None:
        return default_catalogue_path()
    if isinstance(catalogue, str) and catalogue in PACKAGED_CATALOGUES:
        return Path(str(resources.files("robot.fabrics") / PACKAGED_CATALOGUES[catalogue]))
    return Path(catalogue)


def _entry_lines(path: Path) -> list[int | None]:
    """Line of each ``fabrics`` entry's ``id`` key, for located errors."""
    lines: list[int | None] = []
    in_fabrics = False
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if re.match(r"^fabrics\s*:", line):
            in_fabrics = True
            continue
        if in_fabrics and re.match(r"^\S", line) and not line.lstrip().startswith("#"):
            in_fabrics = False
        if in_fabrics and re.match(r"^\s*-\s", line):
            lines.append(number)
    return lines


def load_catalogue(path: str | Path | None = None) -> Catalogue:
    """Load and validate a fabric catalogue (the packaged ``wovens`` one by default).

    ``path`` is a file or a name of :data:`PACKAGED_CATALOGUES`. An entry's
    ``structure:`` (default ``woven``) picks its family in :data:`STRUCTURES`;
    the catalogue's ``defaults`` apply to every entry whose family has that
    parameter.

    Raises
    ------
    CatalogueError
        One line per fault, naming the file, the line and the field.

    Examples
    --------
    >>> cat = load_catalogue()
    >>> cat["F02"].weave == cat["F01"].weave  # F02 is written `like: F01`
    True
    """
    path = catalogue_path(path)
    try:
        data = load_protocol(path, kind="fabric-catalogue")
    except ProtocolError as exc:
        raise CatalogueError(str(exc)) from None
    assert isinstance(data, _CatalogueFile)
    lines = _entry_lines(path)
    faults: list[str] = []
    resolved: dict[str, dict[str, Any]] = {}
    fabrics: list[AnyFabric] = []
    failed: set[str] = set()
    for index, entry in enumerate(data.fabrics):
        line = lines[index] if index < len(lines) else None
        where = f"{path}: line {line}: fabrics[{index}] ({entry.id})" if line else \
            f"{path}: fabrics[{index}] ({entry.id})"
        if entry.id in resolved:
            faults.append(f"{where}: duplicate fabric id {entry.id!r}")
            continue
        values: dict[str, Any] = {}
        if entry.like is not None:
            if entry.like in failed:  # its own fault is reported; do not cascade
                failed.add(entry.id)
                continue
            if entry.like not in resolved:
                faults.append(f"{where}: like: {entry.like!r} is not a fabric defined above")
                continue
            values.update(resolved[entry.like])
            values.pop("name", None)
        extra = {k: v for k, v in entry.model_dump().items() if k != "like"}
        values.update(extra)
        structure = values.pop("structure", "woven")
        if structure not in STRUCTURES:
            faults.append(f"{where}: structure: unknown {structure!r} "
                          f"(known: {', '.join(STRUCTURES)})")
            failed.add(entry.id)
            continue
        model = STRUCTURES[structure][0]
        if model is not FabricParams:
            values["structure"] = structure
        defaults = {k: v for k, v in data.defaults.items() if k in model.model_fields}
        values = {**defaults, **values} if entry.like is None else values
        try:
            fabric = model.model_validate(values)
        except ValidationError as exc:
            for error in exc.errors():
                dotted = ".".join(str(p) for p in error["loc"]) or "(entry)"
                message = "unknown key" if error["type"] == "extra_forbidden" else error["msg"]
                faults.append(f"{where}: {dotted}: {message}")
            failed.add(entry.id)
            continue
        resolved[entry.id] = fabric.model_dump()
        fabrics.append(fabric)
    if faults:
        raise CatalogueError("\n".join(faults))
    return Catalogue(fabrics, data.render, data.name, path)


# --------------------------------------------------------------------------- weaves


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


_centres = centres  # the woven model's yarn spacing, shared with the other families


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


@lru_cache(maxsize=64)
def _swatch_cached(structure: str, params_json: str, size_px: int) -> np.ndarray:
    model, build = STRUCTURES[structure]
    out = build(model.model_validate_json(params_json), size_px)
    out.setflags(write=False)
    return out


def swatch(params: AnyFabric, size_px: int = SWATCH_PX) -> np.ndarray:
    """Height map (mm, float32, ``size_px`` square) of a sample of ``params``'s fabric.

    Any family of :data:`STRUCTURES`. Deterministic for the parameters (their
    ``seed`` included); memoised in memory. The returned array is read-only.
    """
    structure = getattr(params, "structure", "woven")
    return _swatch_cached(structure, params.model_dump_json(), int(size_px))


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
    warp_x = _centres(warp_pitch, params.spacing_jitter, size, rng)
    weft_y = _centres(weft_pitch, params.spacing_jitter, size, rng)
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


# --------------------------------------------------------------------------- the families

AnyFabric = (FabricParams | KnitParams | RibParams | InterlockParams | VelvetParams
             | CorduroyParams | TerryParams | FeltParams | LenoParams)
"""The parameters of a fabric of any family (see :data:`STRUCTURES`)."""

STRUCTURES: dict[str, tuple[type[BaseModel], Callable[[Any, int], np.ndarray]]] = {
    "woven": (FabricParams, woven_height),
    "jersey": (KnitParams, knit_swatch),
    "rib": (RibParams, knit_swatch),
    "interlock": (InterlockParams, knit_swatch),
    "velvet": (VelvetParams, pile_swatch),
    "corduroy": (CorduroyParams, pile_swatch),
    "terry": (TerryParams, pile_swatch),
    "felt": (FeltParams, felt_swatch),
    "leno": (LenoParams, leno_swatch),
}
"""A catalogue entry's ``structure:`` → (its parameter model, its height-map function
``f(params, size_px) -> float32 [size_px, size_px]``). ``woven`` is the default
and the only one without a ``structure`` field (so F01–F25 keep their hashes)."""

FAMILIES: dict[str, tuple[str, ...]] = {
    "woven": ("woven",),
    "knit": ("jersey", "rib", "interlock"),
    "pile": ("velvet", "corduroy", "terry"),
    "nonwoven": ("felt",),
    "mesh": ("leno",),
}
"""Family groups of the structures (e.g. for leave-one-family-out evaluation)."""


def fabric_family(params: AnyFabric) -> str:
    """The family group (a key of :data:`FAMILIES`) of a fabric's structure.

    Examples
    --------
    >>> cat = load_catalogue("families")
    >>> fabric_family(cat["K06"]), fabric_family(load_catalogue()["F01"])
    ('knit', 'woven')
    """
    structure = getattr(params, "structure", "woven")
    return next(group for group, members in FAMILIES.items() if structure in members)
