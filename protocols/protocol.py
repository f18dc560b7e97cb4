"""Protocol files: YAML that says what an experiment is, loaded into validated objects.

A protocol file names its ``kind``; each kind is a pydantic model registered in
:data:`PROTOCOL_KINDS`. Validation errors are reported one per line with the
file, the line in the YAML and the dotted path of the field, e.g.::

    study.yaml: line 7: design.repeats_per_reference: Input should be greater than 0

Other wings add their own kinds (the robot adds ``robot-run``) with
:func:`register_protocol_kind`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from protocols.errors import ProtocolError
from protocols.safe_yaml import YAMLLimitError, load_yaml, read_yaml_text

__all__ = [
    "PROTOCOL_KINDS",
    "DesignSettings",
    "HumanStudyProtocol",
    "OrderConstraints",
    "ProtocolModel",
    "apply_overrides",
    "line_of",
    "load_protocol",
    "packaged_protocol",
    "read_protocol_data",
    "register_protocol_kind",
    "validate_protocol",
]

PROTOCOL_DIR = Path(__file__).resolve().parent


class ProtocolModel(BaseModel):
    """Base of every protocol section: unknown keys are errors, not silently ignored."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class OrderConstraints(ProtocolModel):
    """Rules on the order in which one participant meets the trials."""

    no_repeat_reference: bool = Field(
        True, description="The same reference fabric never in two consecutive trials")
    max_match_position_run: int | None = Field(
        None, ge=1, description="At most this many consecutive trials with the same match position")


class DesignSettings(ProtocolModel):
    """How the canonical design and the participant orders are built."""

    repeats_per_reference: int = Field(
        4, gt=0, description="Trials per reference fabric; a multiple of 4 keeps the match "
                             "position balanced")
    counterbalance: Literal["williams", "random"] = "williams"
    minimise_swaps: bool = Field(True, description="Order trials to keep fabric swaps low")
    constraints: OrderConstraints = OrderConstraints()


class FabricSelection(ProtocolModel):
    """Which fabrics the study uses: a fixed list, or the k most-confused of a catalogue."""

    ids: list[str] | None = None
    catalogue: str | None = None
    confusion: str | None = None
    k: int = Field(8, ge=4)

    @field_validator("ids")
    @classmethod
    def _ids_are_fabric_ids(cls, ids: list[str] | None) -> list[str] | None:
        if ids is None:
            return ids
        import re

        for fabric in ids:
            if not re.fullmatch(r"[A-Za-z0-9]+", fabric):
                raise ValueError(f"fabric id {fabric!r} must be letters and digits")
        if len(set(ids)) != len(ids):
            raise ValueError("fabric ids must be unique")
        return ids


class Screening(ProtocolModel):
    test: str = "two-point discrimination"
    threshold_mm: float = Field(2.0, gt=0)
    required: bool = True


class SessionSettings(ProtocolModel):
    blindfolded: bool = True
    exploration: str = "one fingertip (index or middle finger)"
    response: Literal["verbal", "keypress"] = "verbal"
    feedback: bool = False
    touch_coding: list[Literal["live", "video"]] = ["live", "video"]
    screening: Screening = Screening()


class HumanStudyProtocol(ProtocolModel):
    """A human fabric-recognition study: fabrics, design and session conduct."""

    kind: Literal["human-study"]
    name: str
    description: str = ""
    task: Literal["fabric4afc"] = "fabric4afc"
    participants: int = Field(10, ge=1)
    seed: int = 0
    fabrics: FabricSelection
    design: DesignSettings = DesignSettings()
    session: SessionSettings = SessionSettings()


PROTOCOL_KINDS: dict[str, type[BaseModel]] = {"human-study": HumanStudyProtocol}


def register_protocol_kind(kind: str, model: type[BaseModel]) -> None:
    """Make ``load_protocol`` accept files with ``kind: <kind>``."""
    PROTOCOL_KINDS[kind] = model


class _LineLoader(yaml.SafeLoader):
    """A safe loader that remembers the line of every mapping key and sequence item."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode) -> dict[str, Any]:
    mapping = loader.construct_mapping(node, deep=True)
    lines = {}
    for key_node, _value in node.value:
        lines[key_node.value] = key_node.start_mark.line + 1
    mapping["__lines__"] = lines
    return mapping


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _strip_lines(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _strip_lines(v) for k, v in data.items() if k != "__lines__"}
    if isinstance(data, list):
        return [_strip_lines(v) for v in data]
    return data


def _line_of(data: Any, loc: tuple[Any, ...]) -> int | None:
    line = None
    node = data
    for part in loc:
        if isinstance(node, dict):
            line = node.get("__lines__", {}).get(part, line)
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
        else:
            break
    return line


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[tuple[str, ...], str]:
    """Set ``key.sub=value`` items (values read as YAML) in a loaded protocol, in place.

    Returns the dotted key path of each override with its text, so that a
    validation error can name the ``--set`` it came from.

    Examples
    --------
    >>> data = {"model": {"dropout": 0.25}}
    >>> apply_overrides(data, ["model.dropout=0.15", "seeds=3"])
    {('model', 'dropout'): 'model.dropout=0.15', ('seeds',): 'seeds=3'}
    >>> data["model"]["dropout"], data["seeds"]
    (0.15, 3)
    """
    applied: dict[tuple[str, ...], str] = {}
    for text in overrides:
        key, sep, raw = text.partition("=")
        parts = tuple(p.strip() for p in key.split("."))
        if not sep or not all(parts):
            raise ProtocolError(f"--set {text!r}: expected KEY=VALUE, e.g. model.dropout=0.15")
        try:
            value = load_yaml(raw) if raw.strip() else None
        except yaml.YAMLError as exc:
            raise ProtocolError(f"--set {text!r}: the value is not valid YAML ({exc})") from None
        node = data
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[:depth + 1])
                raise ProtocolError(f"--set {text!r}: {where} is not a mapping")
            node = child
        node[parts[-1]] = value
        applied[parts] = text
    return applied


def read_protocol_data(path: str | Path) -> dict[str, Any]:
    """Read a protocol YAML file into a mapping that remembers each key's line.

    Every mapping carries a ``__lines__`` entry (key → line); pass the result
    to :func:`validate_protocol`, which removes them. Errors name the file and
    line.

    Examples
    --------
    >>> data = read_protocol_data(packaged_protocol("paper-human-study"))
    >>> data["kind"], data["__lines__"]["kind"] > 0
    ('human-study', True)
    """
    path = Path(path)
    try:
        text = read_yaml_text(path)
        data = load_yaml(text, _LineLoader)  # a SafeLoader subclass, within size limits
    except FileNotFoundError:
        raise ProtocolError(f"{path}: no such protocol file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProtocolError(f"{path}: cannot read ({exc})") from None
    except YAMLLimitError as exc:
        mark = exc.problem_mark
        where = f": line {mark.line + 1}" if mark else ""
        raise ProtocolError(f"{path}{where}: {exc.problem}; refused unread") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f": line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ProtocolError(f"{path}{where}: not valid YAML ({problem})") from None
    if not isinstance(data, dict):
        raise ProtocolError(f"{path}: a protocol must be a YAML mapping with a 'kind' key")
    return data


def line_of(data: Any, loc: Sequence[Any]) -> int | None:
    """The line of the deepest key of ``loc`` found in data from :func:`read_protocol_data`.

    Examples
    --------
    >>> line_of({"a": {"b": 1, "__lines__": {"b": 3}}, "__lines__": {"a": 2}}, ("a", "b"))
    3
    """
    return _line_of(data, tuple(loc))


def validate_protocol(data: dict[str, Any], path: str | Path, kind: str | None = None,
                      overrides: Sequence[str] | None = None,
                      origins: Mapping[str, str] | None = None) -> BaseModel:
    """Validate protocol data (from :func:`read_protocol_data`, or inline in another file).

    Parameters
    ----------
    data
        The mapping, with or without ``__lines__`` entries; it is modified in
        place by the overrides.
    path
        The file the data came from, named in every error.
    kind
        Accept only this kind.
    overrides
        ``key.sub=value`` items applied first (:func:`apply_overrides`).
    origins
        Where an override was written (override text → e.g. ``"sweep.yaml: line
        9: cell 'x'"``): an error it causes names that place instead of
        ``PATH (--set TEXT)``.

    Returns
    -------
    pydantic.BaseModel
        The protocol's model (see :data:`PROTOCOL_KINDS`).
    """
    origins = origins or {}
    file_kind = data.get("kind")
    lines_at_top = data.get("__lines__", {})
    if file_kind not in PROTOCOL_KINDS:
        known = ", ".join(sorted(PROTOCOL_KINDS))
        raise ProtocolError(f"{path}: line {lines_at_top.get('kind', 1)}: kind "
                            f"{file_kind!r} is not one of: {known}")
    if kind is not None and file_kind != kind:
        raise ProtocolError(f"{path}: expected a '{kind}' protocol, found '{file_kind}'")
    model = PROTOCOL_KINDS[file_kind]
    applied: dict[tuple[str, ...], str] = {}
    for text in overrides or []:
        try:
            applied.update(apply_overrides(data, [text]))
        except ProtocolError as exc:
            if text in origins:
                raise ProtocolError(f"{origins[text]}: {exc}") from None
            raise
    try:
        return model.model_validate(_strip_lines(data))
    except ValidationError as exc:
        lines = []
        for error in exc.errors():
            loc = tuple(error["loc"])
            path_of = tuple(str(p) for p in loc)
            # an override at or below the fault (a block's own check, e.g. model: a model
            # that cannot take its input, counts the overrides inside the block)
            from_set = [text for keys, text in applied.items()
                        if path_of[:len(keys)] == keys
                        or (path_of and keys[:len(path_of)] == path_of)]
            line = _line_of(data, loc)
            dotted = ".".join(str(p) for p in loc) or "(top level)"
            message = error["msg"]
            if error["type"] == "extra_forbidden":
                message = "unknown key"
            if from_set and from_set[-1] in origins:
                lines.append(f"{origins[from_set[-1]]}: {dotted}: {message}")
                continue
            where = f" (--set {from_set[-1]})" if from_set else f": line {line}" if line else ""
            lines.append(f"{path}{where}: {dotted}: {message}")
        raise ProtocolError("\n".join(lines)) from None


def load_protocol(path: str | Path, kind: str | None = None,
                  overrides: Sequence[str] | None = None) -> BaseModel:
    """Load and validate a protocol YAML file.

    ``kind`` restricts the accepted kind (e.g. ``"human-study"``); by default
    the file's own ``kind`` key chooses the model. ``overrides`` are
    ``key.sub=value`` items applied before validation (``--set`` on the
    command line; see :func:`apply_overrides`): they are validated exactly
    like the file, and an error they cause names them.

    Examples
    --------
    >>> p = load_protocol(packaged_protocol("paper-human-study"))
    >>> p.kind, p.design.repeats_per_reference, p.participants
    ('human-study', 4, 10)
    """
    return validate_protocol(read_protocol_data(path), path, kind, overrides)


def packaged_protocol(name: str) -> Path:
    """Path of a protocol file shipped with the suite (``protocols/<name>.yaml``)."""
    path = PROTOCOL_DIR / f"{name}.yaml"
    if not path.exists():
        shipped = ", ".join(sorted(p.stem for p in PROTOCOL_DIR.glob("*.yaml")))
        raise ProtocolError(f"no packaged protocol {name!r} (shipped: {shipped})")
    return path
