"""Acquisition strategies: the interface, the registry, and a strategy as a protocol names it.

Each strategy is a small class with one scoring method, as baal's heuristics
are, in a module of its own in this package (``variance.py``, ``entropy.py``,
``random_choice.py``, ``yoto.py``, ``toptwo.py``), which registers it with
:func:`register_strategy` under its :attr:`Strategy.name`, together with its
parameter model (:attr:`Strategy.Params`, a pydantic model). The package finds
its modules itself (:func:`discover_strategies`, ``pkgutil`` over the folder),
so adding a strategy is adding one file: no list, ``Literal`` or if-chain
elsewhere names the strategies.

The input everywhere is the MC-dropout prediction for the reference:

``probs``: array ``[n_mc, n_ref, 4]``: ``probs[m, k, i - 1] = p(i | o_k, m)``,
the probability of platform ``i`` for reference copy ``k`` under dropout
mask ``m``.

A protocol names a strategy by name, or by name and parameters
(:class:`StrategySpec`): ``strategies: [variance, {name: toptwo, beta: 0.6}]``.
The records' ``strategy`` column is the name; a run label carries a short
suffix when the parameters differ from the defaults (:attr:`StrategySpec.label`).

Examples
--------
>>> import numpy as np
>>> probs = np.array([[[0.7, 0.1, 0.1, 0.1]], [[0.1, 0.1, 0.7, 0.1]]])  # 2 masks, 1 copy
>>> make_strategy("variance").score(probs).round(2).tolist()
[0.09, 0.0, 0.09, 0.0]
"""

from __future__ import annotations

import hashlib
import json
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_serializer, model_validator

from protocols.errors import TartError
from robot.core.plugins import import_package_modules

__all__ = [
    "STRATEGIES",
    "ReferenceParams",
    "Strategy",
    "StrategyParams",
    "StrategySpec",
    "check_probs",
    "default_strategies",
    "discover_strategies",
    "make_strategy",
    "mean_entropy",
    "register_strategy",
    "strategy_names",
]


def check_probs(probs: np.ndarray) -> np.ndarray:
    """``probs`` as float64 ``[n_mc, n_ref, n_platforms]``, all finite (else ``ValueError``)."""
    probs = np.asarray(probs, dtype=np.float64)
    if probs.ndim != 3:
        raise ValueError(f"probs must be [n_mc, n_ref, n_platforms], got shape {probs.shape}")
    if not np.all(np.isfinite(probs)):
        raise ValueError("probs holds non-finite values")
    return probs


def mean_entropy(probs: np.ndarray) -> float:
    """Entropy (nats) of the mean prediction ``mean_{m,k} p``; ``probs`` ``[n_mc, n_ref, C]``."""
    p = check_probs(probs).mean(axis=(0, 1))
    p = p[p > 0]
    return float(-(p * np.log(p)).sum())


class StrategyParams(BaseModel):
    """A strategy's parameters (none by default); a strategy with some subclasses it.

    Unknown keys are refused, and the fields' constraints are checked when a
    protocol is loaded, so ``{name: toptwo, beta: 2}`` is a located error, not
    a failed trial.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)


class ReferenceParams(StrategyParams):
    """The parameter of a strategy that may touch the reference again (subclass it to add more).

    ``once`` (default): the reference is touched once, in the initial phase, as in
    the paper; ``select`` returns a comparison 1-4. ``choose``: ``select`` may
    return 0, a reference touch, which counts against the budget like any touch,
    adds a reference sample (the prediction averages over every reference sample)
    and is recorded as a touch of object 0.
    """

    reference: Literal["once", "choose"] = Field(
        "once", description="Touch the reference once (the paper) or let the strategy "
                            "choose it again")


class Strategy(ABC):
    """Choose the next platform from MC-dropout predictions: a comparison (1-4), or, for a
    strategy with ``reference: choose`` (:class:`ReferenceParams`), the reference (0).

    Subclasses set :attr:`name` and override :meth:`score`; :meth:`select`
    takes its argmax (ties go to the lowest platform). A strategy with
    ``touches = False`` (YOTO) never touches after the initial phase.

    Parameters
    ----------
    **params
        Values of the fields of :attr:`Params` (validated; defaults for the rest),
        kept as :attr:`params`.
    """

    name: ClassVar[str] = "strategy"
    touches: ClassVar[bool] = True
    Params: ClassVar[type[StrategyParams]] = StrategyParams
    order: ClassVar[float] = math.inf
    """Where the strategy is reported among the others (lower first; ties: registration)."""
    in_paper: ClassVar[bool] = False
    """One of the paper's strategies (section III-C): a protocol runs those by default."""

    def __init__(self, **params: Any) -> None:
        self.params = self.Params(**params)
        self.np_random = np.random.default_rng()

    @property
    def label(self) -> str:
        """The name, with :attr:`StrategySpec.label`'s suffix when the parameters are not the
        defaults: what tells two settings of one strategy apart (run labels, trajectories)."""
        return _label(self.name, _changed(self.params))

    @classmethod
    def matched_params(cls, params: dict[str, Any], participant: str) -> dict[str, Any]:
        """The parameters this strategy runs with in a run matched to ``participant``.

        ``params`` are those a protocol gave (not at their defaults); the default returns
        them unchanged. A strategy that plays a participant (``human``) fills in the one
        the run copies.
        """
        return params

    @property
    def chooses_reference(self) -> bool:
        """Whether :meth:`select` may return 0, a reference touch (``reference: choose``)."""
        return getattr(self.params, "reference", "once") == "choose"

    def reset(self, *, seed: int | None = None) -> None:
        """Start a trial; reseed the strategy's own generator."""
        self.np_random = np.random.default_rng(seed)

    @abstractmethod
    def score(self, probs: np.ndarray) -> np.ndarray:
        """Scores of platforms 1-4: ``[n_mc, n_ref, 4]`` → ``[4]`` (higher = touch)."""

    def select(self, probs: np.ndarray) -> int:
        """The platform to touch next: 1-4, or 0 where the strategy chooses the reference."""
        return int(np.argmax(self.score(probs))) + 1


# --------------------------------------------------------------------------- registry

STRATEGIES: dict[str, type[Strategy]] = {}
"""Registered strategies by name, in the order they registered (see :func:`strategy_names`)."""

S = TypeVar("S", bound=type[Strategy])


def register_strategy(cls: S) -> S:
    """Class decorator: make ``cls`` a strategy protocols can name (``cls.name``).

    The name becomes part of run labels, so it is lower-case letters and
    digits; a name already taken by another class is refused.
    """
    name = cls.name
    if not name.isascii() or not name.isalnum() or name != name.lower():
        raise TartError(f"strategy name {name!r}: lower-case letters and digits only "
                        "(it is part of the run labels)")
    if name in STRATEGIES and STRATEGIES[name] is not cls:
        raise TartError(f"strategy {name!r} is registered twice ({STRATEGIES[name].__module__} "
                        f"and {cls.__module__})")
    if not (isinstance(cls.Params, type) and issubclass(cls.Params, StrategyParams)):
        raise TartError(f"strategy {name!r}: Params must subclass StrategyParams")
    STRATEGIES[name] = cls
    return cls


def discover_strategies() -> None:
    """Import every module of this package, so that each built-in strategy registers itself."""
    import_package_modules(__name__.rpartition(".")[0])


def strategy_names() -> tuple[str, ...]:
    """Every strategy's name in report order: by :attr:`Strategy.order`, then registration."""
    ranked = sorted(enumerate(STRATEGIES.items()), key=lambda item: (item[1][1].order, item[0]))
    return tuple(name for _, (name, _cls) in ranked)


def default_strategies() -> list[str]:
    """The strategies a protocol runs when it names none: the paper's, in report order."""
    return [name for name in strategy_names() if STRATEGIES[name].in_paper]


def _changed(params: StrategyParams) -> dict[str, Any]:
    """The parameters whose values are not their defaults."""
    defaults = type(params)()
    return {k: v for k, v in params.model_dump().items() if getattr(defaults, k) != v}


def _label(name: str, changed: Mapping[str, Any]) -> str:
    if not changed:
        return name
    text = json.dumps(dict(changed), sort_keys=True, separators=(",", ":"))
    return f"{name}p{hashlib.sha256(text.encode('utf-8')).hexdigest()[:6]}"


def _strategy_class(name: Any) -> type[Strategy]:
    try:
        return STRATEGIES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown strategy {name!r} (one of "
                         f"{', '.join(strategy_names())})") from None


class StrategySpec(BaseModel):
    """A strategy as a protocol names it: a name, or a mapping of the name and parameters.

    ``variance`` and ``{name: toptwo, beta: 0.6}`` are both specs; the
    parameters are validated by the strategy's :attr:`Strategy.Params` (an
    error names the field). :attr:`params` keeps only the values that differ
    from the defaults, so ``{name: toptwo, beta: 0.5}`` *is* ``toptwo``. A
    spec serialises back to the shorter form.

    Examples
    --------
    >>> StrategySpec.model_validate("toptwo").label
    'toptwo'
    >>> spec = StrategySpec.model_validate({"name": "toptwo", "beta": 0.6})
    >>> spec.params, spec.label, spec.model_dump()
    ({'beta': 0.6}, 'toptwop44e962', {'name': 'toptwo', 'beta': 0.6})
    >>> same = StrategySpec.model_validate({"name": "toptwo", "beta": 0.5})
    >>> same == StrategySpec.model_validate("toptwo"), same.label
    (True, 'toptwo')
    """

    model_config = ConfigDict(frozen=True)

    name: str
    params: dict[str, Any] = {}

    @model_validator(mode="wrap")
    @classmethod
    def _from_protocol(cls, data: Any, handler: Any) -> StrategySpec:
        if isinstance(data, StrategySpec):
            return data
        if isinstance(data, str):
            data = {"name": data}
        if not isinstance(data, Mapping):
            raise ValueError("a strategy is a name, or a mapping of 'name' and its parameters "
                             f"(e.g. {{name: toptwo, beta: 0.6}}), got {data!r}")
        given = {k: v for k, v in data.items() if k != "__lines__"}
        if "name" not in given:
            raise ValueError("a strategy mapping needs 'name' (e.g. {name: toptwo, beta: 0.6})")
        strategy = _strategy_class(given.pop("name"))
        params = strategy.Params.model_validate(given)  # errors name the parameter
        return handler({"name": strategy.name, "params": _changed(params)})

    @model_serializer(mode="plain")
    def _as_protocol(self) -> str | dict[str, Any]:
        return {"name": self.name, **self.params} if self.params else self.name

    @property
    def label(self) -> str:
        """The strategy part of a run label: the name, plus ``p`` and six hex digits of the
        parameters' SHA-256 when they differ from the defaults."""
        return _label(self.name, self.params)

    def matched_to(self, participant: str) -> StrategySpec:
        """This spec in a run matched to ``participant`` (:meth:`Strategy.matched_params`).

        Raises
        ------
        TartError
            When the strategy refuses the parameters for this participant (one line).
        """
        from pydantic import ValidationError

        params = STRATEGIES[self.name].matched_params(dict(self.params), participant)
        if params == self.params:
            return self
        try:
            return StrategySpec.model_validate({"name": self.name, **params})
        except ValidationError as exc:
            error = exc.errors()[0]
            message = str(error.get("ctx", {}).get("error", error["msg"]))
            raise TartError(f"strategy {self}, matched to participant {participant}: "
                            f"{message}") from None

    # A spec at its defaults equals its name, so ``"yoto" in protocol.strategies`` and
    # ``sorted(protocol.strategies) == ["entropy", ...]`` read as they did when the
    # strategies were names; specs sort by label.
    def __eq__(self, other: object) -> bool:
        if isinstance(other, str):
            return not self.params and self.name == other
        if isinstance(other, StrategySpec):
            return (self.name, self.params) == (other.name, other.params)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self.label)

    def __lt__(self, other: object) -> bool:
        if isinstance(other, (str, StrategySpec)):
            return self.label < (other if isinstance(other, str) else other.label)
        return NotImplemented

    def __str__(self) -> str:
        if not self.params:
            return self.name
        return f"{self.name}({', '.join(f'{k}={v!r}' for k, v in self.params.items())})"


def make_strategy(spec: str | StrategySpec | Mapping[str, Any]) -> Strategy:
    """A fresh strategy: a name (``variance``, ``toptwo``...), a :class:`StrategySpec`, or
    a mapping of the name and parameters (``{"name": "toptwo", "beta": 0.6}``).

    Raises
    ------
    TartError
        For an unknown name or a refused parameter (one line).
    """
    from pydantic import ValidationError

    try:
        chosen = StrategySpec.model_validate(spec)
    except ValidationError as exc:
        error = exc.errors()[0]
        message = str(error.get("ctx", {}).get("error", error["msg"]))
        if error["loc"]:  # a parameter: "strategy {'name': 'toptwo', 'beta': 2}: beta: ..."
            where = ".".join(str(p) for p in error["loc"])
            message = f"strategy {spec!r}: {where}: {message}"
        raise TartError(message) from None
    return STRATEGIES[chosen.name](**chosen.params)
