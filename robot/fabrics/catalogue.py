"""The fabric catalogues: YAML files of fabrics, validated and loaded into a :class:`Catalogue`.

A catalogue entry's ``structure:`` picks its family's model in the registry
(:mod:`robot.fabrics.structures`, :data:`STRUCTURES`); an entry without one is
``woven`` (:mod:`robot.fabrics.woven`). The built-in structures: woven, weft
knits ``jersey``, ``rib``, ``interlock`` (:mod:`robot.fabrics.knits`), piles
``velvet``, ``corduroy``, ``terry`` (:mod:`robot.fabrics.piles`), the nonwoven
``felt`` and the open ``leno`` mesh (:mod:`robot.fabrics.nonwovens`); their
shared geometry is :mod:`robot.fabrics.textile`. :func:`swatch` builds any
fabric's height map at the GelSight Mini's scale (:data:`MM_PER_PX` ≈ 0.0634
mm per pixel at 320×240), which the synthetic sensor presses into the
simulated gel (:mod:`robot.sensors.synthetic`).

Three catalogues ship with the package (:data:`PACKAGED_CATALOGUES`): ``wovens``,
the default (``robot/fabrics/fabrics.yaml``, 25 denim- and cotton-like fabrics
F01–F25), ``families`` (``robot/fabrics/fabric-families.yaml``: knits,
piles, felts and leno meshes) and ``ablation-hard`` (the hard set of the paper's
ablation, 8 random fabrics chosen by a rule: docs/reproduction.md). A fabric may name
another with ``like:`` and override only some parameters, which is how the subtly
different pairs are written. Loading validates every field and names the file, line and field of
each fault.

The woven model's names (:class:`FabricParams`, :data:`WEAVES`,
:func:`weave_repeat`, :func:`woven_height`) and the registry's views
(:data:`STRUCTURES`, :data:`FAMILIES`) are re-exported here for the callers
that import them from this module.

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
from collections.abc import Iterator, Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from protocols.errors import ProtocolError
from protocols.protocol import load_protocol, register_protocol_kind
from robot.core.errors import CatalogueError
from robot.fabrics.structures import FAMILIES, STRUCTURES, get_structure, structure_of, swatch
from robot.fabrics.textile import MM_PER_PX, SWATCH_PX, FabricIdentity
from robot.fabrics.woven import WEAVES, FabricParams, weave_repeat, woven_height

__all__ = [
    "DEFAULT_STRUCTURE",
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

DEFAULT_STRUCTURE = "woven"
"""The structure of a catalogue entry without ``structure:``."""

AnyFabric = FabricIdentity
"""The parameters of a fabric of any structure (every registered model derives from it)."""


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


PACKAGED_CATALOGUES = {"wovens": "fabrics.yaml", "families": "fabric-families.yaml",
                       "ablation-hard": "fabrics-ablation-hard.yaml"}
"""Catalogues shipped with the package, by name: ``wovens`` (the default, F01–F25),
``families`` (knits, piles, felts and leno meshes) and ``ablation-hard`` (H01–H08, the
hard set of the paper's ablation, chosen by ``benchmarks/select_hard_fabrics.py``)."""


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
    ``structure:`` (default :data:`DEFAULT_STRUCTURE`) picks its model in the
    registry (:data:`STRUCTURES`, any structure registered when it is called);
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
        structure = values.pop("structure", DEFAULT_STRUCTURE)
        if structure not in STRUCTURES:
            faults.append(f"{where}: structure: unknown {structure!r} "
                          f"(known: {', '.join(STRUCTURES)})")
            failed.add(entry.id)
            continue
        model = get_structure(structure).params
        if "structure" in model.model_fields:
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


def fabric_family(params: AnyFabric) -> str:
    """The family group (a key of :data:`FAMILIES`) of a fabric's structure.

    Examples
    --------
    >>> cat = load_catalogue("families")
    >>> fabric_family(cat["K06"]), fabric_family(load_catalogue()["F01"])
    ('knit', 'woven')
    """
    return structure_of(params).family
