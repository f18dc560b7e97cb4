"""YAML from a file someone sent: safe tags only, and bounded in size, nodes and depth.

``yaml.safe_load`` builds only plain values (no ``!!python/object``), but a file may still
be hostile in size: ten aliases of ten aliases of ... (a "billion laughs") is a few hundred
bytes that PyYAML builds as shared objects, and every walk over the result (validation,
``__lines__`` stripping, provenance written as JSON) then visits 10^9 nodes. Deep nesting
(``[[[[...]]]]``) overflows PyYAML's recursive composer. :func:`load_yaml` composes the
document first, counts the nodes it stands for with every alias expanded (each shared node
counted once per use, without building anything), and refuses one over
:data:`MAX_YAML_NODES`, an alias that contains itself, or nesting past
:data:`MAX_YAML_DEPTH`, before constructing any value.

Examples
--------
>>> load_yaml("a: &x [1, 2]\\nb: *x")
{'a': [1, 2], 'b': [1, 2]}
>>> laughs = "a: &a [x, x, x, x, x, x, x, x, x, x]\\n" + "".join(
...     f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\\n"
...     for i in range(8))
>>> load_yaml(laughs)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
protocols.safe_yaml.YAMLLimitError: its aliases expand to more than 100000 nodes ...
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

__all__ = ["MAX_YAML_BYTES", "MAX_YAML_DEPTH", "MAX_YAML_NODES", "YAMLLimitError", "load_yaml",
           "read_yaml_text"]

MAX_YAML_BYTES = 4 * 2**20
"""Largest YAML file read (a protocol, a sweep, a mapping, a confusion matrix)."""

MAX_YAML_NODES = 100_000
"""Nodes a document may stand for with its aliases expanded; the largest shipped sweep
protocol has under 1,000."""

MAX_YAML_DEPTH = 100
"""Nesting of collections a document may have (the protocols nest 5 deep)."""


class YAMLLimitError(yaml.MarkedYAMLError):
    """A YAML document over a size limit (a :class:`yaml.YAMLError`, so callers that catch
    those report it as they report a syntax error)."""

    def __init__(self, problem: str, mark: yaml.Mark | None = None):
        super().__init__(problem=problem, problem_mark=mark)

    def __str__(self) -> str:
        return str(self.problem)


def _expanded_size(root: yaml.Node) -> int:
    """Nodes ``root`` stands for with aliases expanded; raises past the limits."""
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, int, bool]] = [(root, 1, False)]
    while stack:
        node, depth, done = stack.pop()
        key = id(node)
        if done:
            on_path.discard(key)
            total = 1 + sum(size[id(child)] for child in _children(node))
            if total > MAX_YAML_NODES:
                raise YAMLLimitError(f"its aliases expand to more than {MAX_YAML_NODES} nodes "
                                     "(a 'billion laughs' file?)", node.start_mark)
            size[key] = total
            continue
        if key in size:
            continue
        if key in on_path:
            raise YAMLLimitError("an alias refers to a collection that contains it",
                                 node.start_mark)
        if depth > MAX_YAML_DEPTH:
            raise YAMLLimitError(f"collections nested more than {MAX_YAML_DEPTH} deep",
                                 node.start_mark)
        on_path.add(key)
        stack.append((node, depth, True))
        stack.extend((child, depth + 1, False) for child in _children(node)
                     if id(child) not in size)
    return size[id(root)]


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    return []


def read_yaml_text(path: str | Path) -> str:
    """The text of a YAML file of at most :data:`MAX_YAML_BYTES` (checked before reading).

    Raises
    ------
    OSError, UnicodeDecodeError
        As :meth:`pathlib.Path.read_text`.
    YAMLLimitError
        When the file is larger.
    """
    path = Path(path)
    size = path.stat().st_size
    if size > MAX_YAML_BYTES:
        raise YAMLLimitError(f"the file is {size} bytes, over the {MAX_YAML_BYTES} a YAML "
                             "file may be")
    with path.open("rb") as handle:  # a file that grew since: read no more than the limit
        return handle.read(MAX_YAML_BYTES + 1)[:MAX_YAML_BYTES + 1].decode("utf-8")


def load_yaml(text: str, loader: type[yaml.SafeLoader] = yaml.SafeLoader) -> Any:
    """One YAML document, built by ``loader`` (a :class:`yaml.SafeLoader`) within the limits.

    Parameters
    ----------
    text : str
        The document.
    loader : type
        ``yaml.SafeLoader`` or a subclass of it (e.g. one that records lines).

    Returns
    -------
    object
        What ``yaml.load(text, Loader=loader)`` returns.

    Raises
    ------
    yaml.YAMLError
        Not valid YAML, or (:class:`YAMLLimitError`) over :data:`MAX_YAML_NODES` expanded
        nodes, nested past :data:`MAX_YAML_DEPTH`, or an alias inside itself.
    """
    if not issubclass(loader, yaml.SafeLoader):
        raise TypeError("load_yaml takes yaml.SafeLoader or a subclass of it")
    reader = loader(text)
    try:
        try:
            node = reader.get_single_node()
        except RecursionError:  # PyYAML's composer recurses once per level
            raise YAMLLimitError(f"collections nested more than {MAX_YAML_DEPTH} deep",
                                 reader.get_mark()) from None
        if node is None:
            return None
        _expanded_size(node)
        return reader.construct_document(node)
    finally:
        reader.dispose()
