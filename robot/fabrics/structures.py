"""The registry of fabric structures: each family module registers its own.

A *structure* is what a catalogue entry's ``structure:`` names (``woven``,
``jersey``, ``velvet``...). Its :class:`Structure` registration carries
everything the rest of the house needs to use it:

- ``params``: its pydantic parameter model (a :class:`~robot.fabrics.textile.FabricIdentity`);
- ``height``: its height-map function ``f(params, size_px) -> float32 [size_px, size_px]``
  (mm, larger = higher, i.e. nearer the gel);
- ``family``: its family group (``woven``, ``knit``, ``pile``, ``nonwoven``,
  ``mesh`` or a new one), e.g. for leave-one-family-out evaluation;
- ``sample``: its parameter sampler for :func:`robot.fabrics.sampler.random_fabric`,
  ``f(rng) -> dict`` of the structure's own parameters, drawn within the ranges
  real cloth spans (the finish and the seed are drawn by ``random_fabric``);
- ``stream``: a stable random-stream index: the sampler's generator for a
  catalogue seeded ``s`` is ``default_rng([s, stream])``, so a structure's random
  fabrics never depend on which other structures exist. The built-ins keep the
  indices they had when they were a list: woven 0, jersey 1, rib 2, interlock 3,
  velvet 4, corduroy 5, terry 6, felt 7, leno 8.

A family module calls :func:`register_structure` at import, after its
definitions. The built-in family modules are found without a list: the first
read of the registry imports every module of :mod:`robot.fabrics`
(:func:`pkgutil.iter_modules`), so adding a family is adding one file there
(a module there must therefore import cleanly on its own, and read the
registry only inside functions, never at import). A registration from
elsewhere (a plug-in, a test) works the same way, and is checked against the
built-ins at once; :func:`unregister_structure` removes it again (for tests).

:data:`STRUCTURES`, :data:`FAMILIES` and :data:`SAMPLED_STRUCTURES` are
read-only views of the registry, always current, in stream order.

Examples
--------
>>> get_structure("rib").family, get_structure("rib").stream
('knit', 2)
>>> dict(FAMILIES)["pile"]
('velvet', 'corduroy', 'terry')
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, overload

import numpy as np

from robot.core.plugins import import_package_modules
from robot.fabrics.textile import SWATCH_PX, FabricIdentity

__all__ = [
    "FAMILIES",
    "SAMPLED_STRUCTURES",
    "STRUCTURES",
    "Structure",
    "get_structure",
    "log_uniform",
    "register_structure",
    "registered_structures",
    "structure_of",
    "swatch",
    "uniform",
    "unregister_structure",
]

HeightMap = Callable[[Any, int], np.ndarray]
"""``f(params, size_px) -> float32 [size_px, size_px]``: a structure's height map (mm)."""

Sampler = Callable[[np.random.Generator], dict[str, Any]]
"""``f(rng) -> {parameter: value}``: a structure's own parameters drawn at random."""

_NAME = re.compile(r"[a-z][a-z0-9_-]*")


@dataclass(frozen=True)
class Structure:
    """One registered structure (see the module docstring).

    Attributes
    ----------
    name : str
        The catalogue's ``structure:`` value.
    params : type[FabricIdentity]
        Its parameter model.
    height : HeightMap
        Its height-map function.
    family : str
        Its family group.
    sample : Sampler
        Its parameter sampler.
    stream : int
        Its random-stream index.
    module : str
        The module that registered it (for messages).
    """

    name: str
    params: type[FabricIdentity]
    height: HeightMap
    family: str
    sample: Sampler
    stream: int
    module: str


_PACKAGE = __name__.rpartition(".")[0]
_REGISTRY: dict[str, Structure] = {}


def _discover() -> None:
    """Import every module of :mod:`robot.fabrics` once, so the built-ins register."""
    import_package_modules(_PACKAGE)


def register_structure(name: str, params: type[FabricIdentity], height: HeightMap, *,
                       family: str, sample: Sampler, stream: int) -> Structure:
    """Register a fabric structure (see the module docstring for the parts).

    Parameters
    ----------
    name : str
        The catalogue's ``structure:`` value (lower case, letters, digits, ``-``, ``_``).
    params : type[FabricIdentity]
        Its pydantic parameter model. A model with a ``structure`` field is told
        its name by the catalogue; one without (the woven model) must belong to
        this structure alone.
    height : HeightMap
        Its height-map function ``f(params, size_px) -> float32 [size_px, size_px]``.
    family : str
        Its family group (same spelling rule as ``name``).
    sample : Sampler
        Its parameter sampler ``f(rng) -> dict``.
    stream : int
        Its random-stream index (>= 0), never reused: changing it changes every
        random catalogue's fabrics of this structure.

    Returns
    -------
    Structure
        The registration.

    Raises
    ------
    ValueError
        A name or stream already registered, or a badly spelled name or family.
    TypeError
        ``params`` not a fabric model, or ``height`` or ``sample`` not callable.
    """
    if not params.__module__.startswith(f"{_PACKAGE}."):
        _discover()  # a registration from outside: a clash with a built-in is caught here
    for what, value in (("structure name", name), ("family", family)):
        if not isinstance(value, str) or not _NAME.fullmatch(value):
            raise ValueError(f"{what} {value!r} must be lower-case letters, digits, - or _")
    if not (isinstance(params, type) and issubclass(params, FabricIdentity)):
        raise TypeError(f"structure {name!r}: params must be a FabricIdentity model, "
                        f"got {params!r}")
    for what, function in (("height", height), ("sample", sample)):
        if not callable(function):
            raise TypeError(f"structure {name!r}: {what} must be callable, got {function!r}")
    if isinstance(stream, bool) or not isinstance(stream, int) or stream < 0:
        raise ValueError(f"structure {name!r}: stream must be an integer >= 0, got {stream!r}")
    if name in _REGISTRY:
        raise ValueError(f"structure {name!r} is already registered "
                         f"(by {_REGISTRY[name].module})")
    for other in _REGISTRY.values():
        if other.stream == stream:
            raise ValueError(f"structure {name!r}: stream {stream} is already {other.name!r}'s "
                             f"(by {other.module})")
        if other.params is params and "structure" not in params.model_fields:
            raise ValueError(f"structure {name!r}: {params.__name__} has no structure field "
                             f"and is already {other.name!r}'s")
    entry = Structure(name, params, height, family, sample, stream, params.__module__)
    _REGISTRY[name] = entry
    return entry


def unregister_structure(name: str) -> None:
    """Remove a registration (for tests: undo what a test registered).

    Raises
    ------
    KeyError
        ``name`` is not registered.
    """
    if name not in _REGISTRY:
        raise KeyError(f"structure {name!r} is not registered")
    del _REGISTRY[name]
    _swatch_cached.cache_clear()


def registered_structures() -> tuple[Structure, ...]:
    """Every registration, in stream order (the built-ins' order is today's list's)."""
    _discover()
    return tuple(sorted(_REGISTRY.values(), key=lambda s: s.stream))


def get_structure(name: str) -> Structure:
    """The registration of ``name``.

    Raises
    ------
    ValueError
        ``unknown structure 'x' (known: ...)``.
    """
    _discover()
    if name not in _REGISTRY:
        raise ValueError(f"unknown structure {name!r} (known: {', '.join(STRUCTURES)})")
    return _REGISTRY[name]


def structure_of(params: FabricIdentity) -> Structure:
    """The registration a fabric's parameters belong to: its ``structure`` or its model.

    Examples
    --------
    >>> from robot.fabrics.woven import FabricParams
    >>> structure_of(FabricParams(id="x")).name
    'woven'
    """
    name = getattr(params, "structure", None)
    if isinstance(name, str):
        return get_structure(name)
    for entry in registered_structures():
        if type(params) is entry.params:
            return entry
    raise ValueError(f"{type(params).__name__} is not the model of a registered structure")


@lru_cache(maxsize=64)
def _swatch_cached(structure: str, params_json: str, size_px: int) -> np.ndarray:
    entry = get_structure(structure)
    out = entry.height(entry.params.model_validate_json(params_json), size_px)
    out.setflags(write=False)
    return out


def swatch(params: FabricIdentity, size_px: int = SWATCH_PX) -> np.ndarray:
    """Height map (mm, float32, ``size_px`` square) of a sample of ``params``'s fabric.

    Any registered structure. Deterministic for the parameters (their ``seed``
    included); memoised in memory. The returned array is read-only.
    """
    return _swatch_cached(structure_of(params).name, params.model_dump_json(), int(size_px))


def uniform(rng: np.random.Generator, low: float, high: float) -> float:
    """One draw of U(low, high), for a sampler."""
    return float(rng.uniform(low, high))


def log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    """One draw whose logarithm is U(log low, log high), for a sampler.

    ``math``'s scalar ``log``/``exp``, not numpy's: numpy dispatches float64 ``exp``/``log``
    to AVX-512 code where the CPU has it, whose last bit differs, so one seed drew other
    fabrics on another machine.
    """
    return math.exp(rng.uniform(math.log(low), math.log(high)))


# --------------------------------------------------------------------------- read-only views


class _StructuresView(Mapping[str, tuple[type[FabricIdentity], HeightMap]]):
    """structure → (parameter model, height-map function), in stream order."""

    def __getitem__(self, name: str) -> tuple[type[FabricIdentity], HeightMap]:
        _discover()
        entry = _REGISTRY[name]
        return entry.params, entry.height

    def __iter__(self) -> Iterator[str]:
        return iter([s.name for s in registered_structures()])

    def __len__(self) -> int:
        _discover()
        return len(_REGISTRY)

    def __repr__(self) -> str:
        return f"STRUCTURES({', '.join(self)})"


class _FamiliesView(Mapping[str, tuple[str, ...]]):
    """family group → its structures, groups and members in stream order."""

    def _groups(self) -> dict[str, tuple[str, ...]]:
        groups: dict[str, list[str]] = {}
        for entry in registered_structures():
            groups.setdefault(entry.family, []).append(entry.name)
        return {family: tuple(members) for family, members in groups.items()}

    def __getitem__(self, family: str) -> tuple[str, ...]:
        return self._groups()[family]

    def __iter__(self) -> Iterator[str]:
        return iter(self._groups())

    def __len__(self) -> int:
        return len(self._groups())

    def __repr__(self) -> str:
        return f"FAMILIES({self._groups()!r})"


class _SampledView(Sequence[str]):
    """The structures :func:`~robot.fabrics.sampler.random_fabric` can draw, in stream order."""

    def _names(self) -> tuple[str, ...]:
        return tuple(s.name for s in registered_structures())

    @overload
    def __getitem__(self, index: int) -> str: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[str, ...]: ...

    def __getitem__(self, index: int | slice) -> str | tuple[str, ...]:
        return self._names()[index]

    def __len__(self) -> int:
        return len(self._names())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and self._names() == tuple(other)

    __hash__ = None  # type: ignore[assignment]  # it changes with the registry

    def __repr__(self) -> str:
        return repr(self._names())


STRUCTURES: Mapping[str, tuple[type[FabricIdentity], HeightMap]] = _StructuresView()
"""A catalogue entry's ``structure:`` → (its parameter model, its height-map function
``f(params, size_px) -> float32 [size_px, size_px]``). Read-only, always current."""

FAMILIES: Mapping[str, tuple[str, ...]] = _FamiliesView()
"""Family groups of the structures (e.g. for leave-one-family-out evaluation)."""

SAMPLED_STRUCTURES: Sequence[str] = _SampledView()
"""The structures :func:`robot.fabrics.sampler.random_fabric` can draw (all of them)."""
