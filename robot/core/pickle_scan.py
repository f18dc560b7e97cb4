"""What unpickling a byte string would import and call, found without unpickling it.

A pickle is a program: its ``GLOBAL`` opcodes import modules, and ``REDUCE``, ``NEWOBJ``,
``OBJ``, ``INST`` and ``BUILD`` call what they imported, so a file that is unpickled can run
anything (``pickle.loads(b"cos\\nsystem\\n(S'...'\\ntR.")`` runs a shell command). The suite
never unpickles a file it was given; :func:`pickle_calls` reads the opcodes with
:mod:`pickletools` (which only decodes them) and follows the pickle machine's stack and memo
symbolically, so a loader can *refuse* a file that carries code instead of silently skipping
it (stable-baselines3 policy files carry pickles in their ``data`` entry;
:mod:`robot.strategies.policy_file`).

:func:`first_unsafe` judges the result against an allowlist: a pickle is *plain* when every
module it imports and every callable it calls is named there. Building a function from
pickled bytecode (cloudpickle's ``_make_function``) is allowed, since that runs nothing;
calling the function so built, or anything not named, is not.

Examples
--------
>>> import pickle
>>> calls = pickle_calls(pickle.dumps(print))
>>> calls.imports
('builtins.print',)
>>> first_unsafe(calls, allow_import={"collections.OrderedDict"}.__contains__,
...              allow_call=lambda name: False)
'import of builtins.print'
>>> payload = b"cos\\nsystem\\n(S'touch x'\\ntR."  # os.system('touch x'), never run here
>>> pickle_calls(payload).calls
("os.system('touch x')",)
"""

from __future__ import annotations

import _compat_pickle
import pickletools
import re
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["PickleCalls", "first_unsafe", "pickle_calls", "weights_only_refusal"]

_MAX_OPCODES = 200_000
"""A pickle of a space or a schedule has a few hundred opcodes; more is refused unread."""


@dataclass(frozen=True)
class _Global:
    """An imported name (``module.qualname``)."""

    name: str


@dataclass(frozen=True)
class _Made:
    """What a call returned: ``by`` names the callable (``None``: not a named global)."""

    by: str | None


@dataclass(frozen=True)
class _Const:
    value: object


@dataclass(frozen=True)
class _Tuple:
    items: tuple[object, ...]


_MARK = object()
_OTHER = object()  # a list, dict or set built by the pickle: data, never called


@dataclass(frozen=True)
class PickleCalls:
    """What unpickling would do, in order of appearance.

    Attributes
    ----------
    imports : tuple of str
        Every ``module.name`` a ``GLOBAL``/``STACK_GLOBAL``/``INST``/``OBJ`` imports.
    calls : tuple of str
        Every named callable called (``REDUCE``, ``NEWOBJ``, ``OBJ``, ``INST``, and
        ``BUILD`` on an object a named class made, as ``name.__setstate__``), with its first
        argument when that is a constant string (``cloudpickle.cloudpickle.subimport('os')``).
    unnamed : tuple of str
        Calls of something no global names (a function the pickle itself built, an
        attribute fetched at load time), and opcodes the scan does not follow
        (persistent ids, extension codes, out-of-band buffers).
    """

    imports: tuple[str, ...]
    calls: tuple[str, ...]
    unnamed: tuple[str, ...] = field(default=())


def _named(callee: object, args: object) -> str | None:
    if not isinstance(callee, _Global):
        return None
    first = args.items[0] if isinstance(args, _Tuple) and args.items else None
    if isinstance(first, _Const) and isinstance(first.value, str):
        return f"{callee.name}({first.value!r})"
    return callee.name


_RESOLVERS = {
    # calls that only look a name up; what they return is followed as that name
    "cloudpickle.cloudpickle._builtin_type": "types.{}",
    "cloudpickle.cloudpickle_fast._builtin_type": "types.{}",
    "cloudpickle.cloudpickle.subimport": "{}",
    "cloudpickle.cloudpickle_fast.subimport": "{}",
    "importlib.import_module": "{}",
}


def _resolves_to(callee: str, args: object) -> str | None:
    """The name a lookup call returns (``getattr(numpy, 'float32')``: ``numpy.float32``)."""
    if not isinstance(args, _Tuple):
        return None
    items = args.items
    if callee in _RESOLVERS and items and isinstance(items[0], _Const):
        return _RESOLVERS[callee].format(items[0].value)
    if (callee == "builtins.getattr" and len(items) == 2 and isinstance(items[0], _Global)
            and isinstance(items[1], _Const)):
        return f"{items[0].name}.{items[1].value}"
    return None


def _python3_name(module: str, name: str, protocol: int) -> tuple[str, str]:
    """The name the unpickler imports: protocols 0-2 spell Python 2's (``__builtin__``,
    ``copy_reg``), which ``pickle`` maps as :meth:`pickle.Unpickler.find_class` does."""
    if protocol < 3:
        if (module, name) in _compat_pickle.NAME_MAPPING:
            module, name = _compat_pickle.NAME_MAPPING[(module, name)]
        elif module in _compat_pickle.IMPORT_MAPPING:
            module = _compat_pickle.IMPORT_MAPPING[module]
    return module, name


def pickle_calls(data: bytes) -> PickleCalls:
    """The imports and calls unpickling ``data`` would make (nothing is unpickled).

    Parameters
    ----------
    data : bytes
        A pickle (any protocol).

    Returns
    -------
    PickleCalls

    Raises
    ------
    ValueError
        When ``data`` is no well-formed pickle, or one longer than the scan reads.
    """
    stack: list[object] = []
    memo: dict[int, object] = {}
    protocol = 0
    imports: list[str] = []
    calls: list[str] = []
    unnamed: list[str] = []

    def pop_mark() -> list[object]:
        items: list[object] = []
        while stack:
            item = stack.pop()
            if item is _MARK:
                return items[::-1]
            items.append(item)
        raise ValueError("a pickle opcode pops past the stack's mark")

    def call(callee: object, args: object, opcode: str) -> None:
        name = _named(callee, args)
        if name is None:
            unnamed.append(f"{opcode} of an object the pickle built")
            stack.append(_Made(None))
            return
        calls.append(name)
        callee_name = callee.name  # type: ignore[union-attr]
        resolved = _resolves_to(callee_name, args)
        if resolved:
            stack.append(_Global(resolved))
        elif callee_name in _RESOLVERS or callee_name == "builtins.getattr":
            stack.append(_Made(None))  # an attribute of a built object: nothing by name
        else:
            stack.append(_Made(callee_name))

    try:
        for count, (op, arg, _pos) in enumerate(pickletools.genops(data)):
            if count > _MAX_OPCODES:
                raise ValueError(f"more than {_MAX_OPCODES} pickle opcodes")
            name = op.name
            if name == "PROTO":
                protocol = int(arg)
                continue
            if name in {"FRAME", "STOP"}:
                continue
            if name == "MARK":
                stack.append(_MARK)
            elif name in {"GLOBAL", "INST"}:
                module, qualname = _python3_name(*str(arg).split(" ", 1), protocol)
                imports.append(f"{module}.{qualname}")
                if name == "GLOBAL":
                    stack.append(_Global(f"{module}.{qualname}"))
                else:
                    args = _Tuple(tuple(pop_mark()))
                    call(_Global(f"{module}.{qualname}"), args, name)
            elif name == "STACK_GLOBAL":
                qualname, module = stack.pop(), stack.pop()
                if not (isinstance(module, _Const) and isinstance(qualname, _Const)):
                    unnamed.append("STACK_GLOBAL of a computed name")
                    stack.append(_Made(None))
                    continue
                imports.append(f"{module.value}.{qualname.value}")
                stack.append(_Global(f"{module.value}.{qualname.value}"))
            elif name == "REDUCE":
                args, callee = stack.pop(), stack.pop()
                call(callee, args, name)
            elif name == "NEWOBJ":
                args, cls = stack.pop(), stack.pop()
                call(cls, args, name)
            elif name == "NEWOBJ_EX":
                _kwargs, args, cls = stack.pop(), stack.pop(), stack.pop()
                call(cls, args, name)
            elif name == "OBJ":
                items = pop_mark()
                if not items:
                    raise ValueError("OBJ without a class")
                call(items[0], _Tuple(tuple(items[1:])), name)
            elif name == "BUILD":
                stack.pop()
                target = stack[-1] if stack else None
                if isinstance(target, _Made) and target.by is not None:
                    calls.append(f"{target.by}.__setstate__")
                else:
                    unnamed.append("BUILD of an object the pickle did not make by name")
            elif name in {"PUT", "BINPUT", "LONG_BINPUT"}:
                memo[int(arg)] = stack[-1]
            elif name == "MEMOIZE":
                memo[len(memo)] = stack[-1]
            elif name in {"GET", "BINGET", "LONG_BINGET"}:
                stack.append(memo[int(arg)])
            elif name == "POP":
                stack.pop()
            elif name == "POP_MARK":
                pop_mark()
            elif name == "DUP":
                stack.append(stack[-1])
            elif name == "TUPLE":
                stack.append(_Tuple(tuple(pop_mark())))
            elif name in {"TUPLE1", "TUPLE2", "TUPLE3"}:
                n = int(name[-1])
                items = stack[-n:]
                del stack[-n:]
                stack.append(_Tuple(tuple(items)))
            elif name in {"EMPTY_TUPLE"}:
                stack.append(_Tuple(()))
            elif name in {"LIST", "DICT", "FROZENSET"}:
                pop_mark()
                stack.append(_OTHER)
            elif name in {"EMPTY_LIST", "EMPTY_DICT", "EMPTY_SET"}:
                stack.append(_OTHER)
            elif name in {"APPENDS", "SETITEMS", "ADDITEMS"}:
                pop_mark()
            elif name == "APPEND":
                stack.pop()
            elif name == "SETITEM":
                del stack[-2:]
            elif name in {"PERSID", "BINPERSID", "EXT1", "EXT2", "EXT4", "NEXT_BUFFER",
                          "READONLY_BUFFER"}:
                unnamed.append(f"{name} (resolved by the unpickler, not by the file)")
                if name == "BINPERSID":
                    stack.pop()
                if name != "READONLY_BUFFER":
                    stack.append(_Made(None))
            elif op.stack_after and not op.stack_before:  # a constant: int, str, bytes, None
                stack.append(_Const(arg))
            else:
                raise ValueError(f"pickle opcode {name} is not followed by the scan")
    except (IndexError, KeyError) as exc:
        raise ValueError(f"not a well-formed pickle ({type(exc).__name__})") from None
    return PickleCalls(tuple(imports), tuple(calls), tuple(unnamed))


def first_unsafe(found: PickleCalls, *, allow_import: Callable[[str], bool],
                 allow_call: Callable[[str], bool]) -> str | None:
    """The first import or call of ``found`` that the allowlists refuse, or ``None``.

    Parameters
    ----------
    found : PickleCalls
        From :func:`pickle_calls`.
    allow_import : callable
        ``module.name`` -> whether that global may be imported.
    allow_call : callable
        A call as :attr:`PickleCalls.calls` writes it -> whether it may be made.

    Returns
    -------
    str or None
        ``"import of X"``, ``"call of X"`` or the unnamed call's description.
    """
    for name in found.imports:
        if not allow_import(name):
            return f"import of {name}"
    for name in found.calls:
        if not allow_call(name):
            return f"call of {name}"
    if found.unnamed:
        return found.unnamed[0]
    return None


_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def weights_only_refusal(exc: BaseException) -> str:
    """One line saying why ``torch.load(..., weights_only=True)`` refused a file.

    torch's own message is a paragraph (with terminal colour codes) suggesting
    ``weights_only=False``, which would run the file; this keeps the reason.

    Examples
    --------
    >>> print(weights_only_refusal(RuntimeError("Weights only load failed. ...\\n\\t"
    ...     "WeightsUnpickler error: Unsupported global: GLOBAL exec was not an allowed global "
    ...     "by default. Please use ...")))  # doctest: +NORMALIZE_WHITESPACE
    it holds more than tensors (Unsupported global: GLOBAL exec was not an allowed global
    by default); nothing in it was run
    """
    text = _ANSI.sub("", str(exc))
    if "WeightsUnpickler error:" in text:
        after = text.split("WeightsUnpickler error:", 1)[1]
        reason = next((line.strip() for line in after.splitlines() if line.strip()), "")
        reason = reason.split(". ", 1)[0].rstrip(".")
        if reason.startswith("Unsupported global"):
            return f"it holds more than tensors ({reason}); nothing in it was run"
        return f"not a file torch reads as plain tensors ({reason})"
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[0] if lines else type(exc).__name__
