"""The model registry: every model kind, what it needs, and the model defaults, in one place.

A model kind registers a :class:`ModelSpec`: its name, a builder, and what it needs
and accepts (the kind of weights file it reads and whether it must have one, the
smallest input it runs on, the input it is run at when the suite's default is too
small, and where it is offered: the trial's learner, the supervised experiment or
both). Everything that lists models reads this registry: the learner settings'
``name`` (:class:`robot.model.learner.LearnerSettings`), ``tart robot classify
--models`` and the experiment's models (:func:`model_names`), the sweep's weights
and input checks, the learner's and the experiment's builders (:func:`build`).

The module imports no torch: a builder is named ``"module:function"`` and imported
when a model is first built, so the command line (whose parser lists the models)
and the option checks run without torch. A builder is called as
``builder(spec, num_classes=..., dropout=..., dropout_after=..., weights=...)`` and
returns a :class:`BuiltModel`; its network has the interface the learner uses
(``stages``, ``split``, ``dropouts``, ``features``, ``stochastic``, ``fc``, as
:class:`~robot.model.inception.InceptionNet`).

Adding a model is one :func:`register_model` call: the built-in kinds are registered
at the end of this module (their builders live beside their networks); a test or a
lab's plug-in registers its own from its own file, builder given as a function.

The defaults every layer above shares are declared here once:
:data:`DEFAULT_INPUT_SIZE`, :data:`MIN_INPUT_SIZE`, :data:`DEFAULT_TRUNK`,
:data:`DEFAULT_DROPOUT`, :data:`DEFAULT_DROPOUT_AFTER`, :data:`DEFAULT_MC_SAMPLES`.

Examples
--------
>>> model_names("classify")
('inception-s', 'inception-ri', 'inception-pt', 'inception-tactile')
>>> model_spec("inception-pt").weights, model_spec("inception-pt").min_input
('imagenet', (75, 75))
>>> model_spec("inception-ri").check_input((72, 96))
Traceback (most recent call last):
...
robot.model.registry.ModelError: inception-ri (Inception-v3) needs at least 75x75
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path
from typing import Any, Literal

from protocols.errors import TartError

__all__ = ["DEFAULT_DROPOUT", "DEFAULT_DROPOUT_AFTER", "DEFAULT_INPUT_SIZE", "DEFAULT_MC_SAMPLES",
           "DEFAULT_TRUNK",
           "MIN_INPUT_SIZE", "WEIGHTS_KINDS", "BuiltModel", "ModelError", "ModelSpec", "build",
           "model_names", "model_spec", "register_model", "unregister_model", "weights_file"]

DEFAULT_INPUT_SIZE: tuple[int, int] = (72, 96)
"""``(rows, cols)`` of the rotate-then-crop copies a model sees by default (a CPU-sized input;
the paper: 240 x 320). The learner's, the pretraining's and the supervised experiment's."""
MIN_INPUT_SIZE: tuple[int, int] = (48, 48)
"""The smallest input of a model that declares none (Inception's stem)."""
DEFAULT_TRUNK = "tactile-v1"
"""The packaged trunk (:mod:`robot.model.trunks`) of ``inception-s`` in head mode by default,
and of the experiment's ``inception-tactile``."""
DEFAULT_DROPOUT = 0.25
"""The paper's MC-dropout rate."""
DEFAULT_DROPOUT_AFTER: tuple[str, ...] = ("avgpool",)
"""Where dropout is applied by default: before ``fc``."""
DEFAULT_MC_SAMPLES = 50
"""MC-dropout samples (dropout masks) per prediction."""

Use = Literal["learner", "classify"]
WeightsKind = Literal["imagenet", "trunk"]

WEIGHTS_KINDS: dict[str, str] = {
    "imagenet": "a local ImageNet weights file (torchvision's inception_v3 state dict; nothing "
                "is downloaded)",
    "trunk": "a trunk written by tart robot pretrain, or a packaged trunk's name",
}
"""What a weights file of each kind is, for messages."""


class ModelError(TartError):
    """A model cannot be built or its weights cannot be loaded as asked."""


@dataclass(frozen=True)
class BuiltModel:
    """What a builder returns.

    Parameters
    ----------
    net : torch.nn.Module
        The network, in training mode, on the CPU.
    background : bool
        Whether it expects background-subtracted input (a trunk trained so).
    card : dict
        The weights file's model card, if it has one.
    """

    net: Any
    background: bool = False
    card: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ModelSpec:
    """One model kind.

    Parameters
    ----------
    name : str
        The name protocols (``model.name``) and ``--models`` use.
    builder : str or callable
        ``"module:function"`` (imported when first built) or the function itself.
    summary : str
        One line for help texts.
    family : str
        The network family, for messages (``Inception-v3``).
    weights : {"imagenet", "trunk"} or None
        The kind of file ``weights`` names; ``None``: the model takes no weights file.
    weights_required : bool
        Whether the model cannot be built without one.
    min_input : tuple of int
        Smallest ``(rows, cols)`` it runs on.
    default_input : tuple of int or None
        The input it is run at when :data:`DEFAULT_INPUT_SIZE` is below ``min_input``.
    uses : frozenset of str
        Where it is offered: ``"learner"`` (a trial's model), ``"classify"`` (the
        supervised experiment). The experiment's seeds use the model's place among the
        ``classify`` models, in registration order.
    head_weights : str or None
        The learner's default weights when it trains the head only (``None``: none).
    learner : str or callable or None
        The trial's learner class, ``"module:Class"`` (imported when first built) or the
        class: ``None`` is the MC-dropout :class:`~robot.model.learner.Learner`; a learner
        of its own (``plda``: :class:`~robot.model.plda.PldaLearner`) trains no layer, so
        the model is offered in ``head`` mode only.
    """

    name: str
    builder: str | Callable[..., BuiltModel]
    summary: str = ""
    family: str = ""
    weights: WeightsKind | None = None
    weights_required: bool = False
    min_input: tuple[int, int] = MIN_INPUT_SIZE
    default_input: tuple[int, int] | None = None
    uses: frozenset[str] = frozenset({"learner", "classify"})
    head_weights: str | None = None
    learner: str | Callable[..., Any] | None = None

    @property
    def label(self) -> str:
        """``name (family)``, for messages."""
        return f"{self.name} ({self.family})" if self.family else self.name

    def needs(self) -> str:
        """What it needs, in words (empty if nothing)."""
        return WEIGHTS_KINDS[self.weights] if self.weights_required and self.weights else ""

    def check_input(self, size: Iterable[int]) -> None:
        """Refuse an input below :attr:`min_input` (a :class:`ModelError` naming the model)."""
        rows, cols = size
        if rows < self.min_input[0] or cols < self.min_input[1]:
            raise ModelError(f"{self.label} needs at least "
                             f"{self.min_input[0]}x{self.min_input[1]}")

    def check_weights(self, weights: str | Path | None) -> None:
        """Refuse a weights file the model does not take, or a missing one it needs."""
        if weights and self.weights is None:
            raise ModelError(f"the {self.name} model takes no weights file")
        if not weights and self.weights_required:
            raise ModelError(f"{self.name} needs {self.needs()}")

    def build(self, *, num_classes: int, dropout: float,
              dropout_after: tuple[str, ...] = DEFAULT_DROPOUT_AFTER,
              weights: str | Path | None = None) -> BuiltModel:
        """Check the weights (:meth:`check_weights`) and call the builder."""
        self.check_weights(weights)
        builder = self.builder
        if isinstance(builder, str):
            module, _, function = builder.partition(":")
            builder = getattr(import_module(module), function)
        return builder(self, num_classes=num_classes, dropout=dropout,
                       dropout_after=tuple(dropout_after), weights=weights or None)

    def learner_class(self) -> Callable[..., Any] | None:
        """The class of :attr:`learner`, imported (``None``: the MC-dropout learner)."""
        learner = self.learner
        if isinstance(learner, str):
            module, _, name = learner.partition(":")
            learner = getattr(import_module(module), name)
        return learner


_REGISTRY: dict[str, ModelSpec] = {}


def register_model(spec: ModelSpec) -> ModelSpec:
    """Add a model kind; a name already registered is an error. Returns ``spec``."""
    if spec.name in _REGISTRY:
        raise ModelError(f"model {spec.name!r} is already registered")
    unknown = set(spec.uses) - {"learner", "classify"}
    if unknown:
        raise ModelError(f"model {spec.name!r}: unknown uses {sorted(unknown)} "
                         "(learner, classify)")
    _REGISTRY[spec.name] = spec
    return spec


def unregister_model(name: str) -> None:
    """Remove a model kind (a test's toy model, after the test)."""
    _REGISTRY.pop(name, None)


def model_names(use: Use | None = None) -> tuple[str, ...]:
    """Registered names, in registration order, of every model or of those offered for ``use``."""
    return tuple(n for n, s in _REGISTRY.items() if use is None or use in s.uses)


def model_spec(name: str, use: Use | None = None) -> ModelSpec:
    """The spec of ``name`` (a :class:`ModelError` listing the known names otherwise)."""
    spec = _REGISTRY.get(str(name))
    if spec is None or (use is not None and use not in spec.uses):
        raise ModelError(f"unknown model {name!r} (one of {', '.join(model_names(use))})")
    return spec


def build(name: str, *, num_classes: int, dropout: float,
          dropout_after: tuple[str, ...] = DEFAULT_DROPOUT_AFTER,
          weights: str | Path | None = None) -> BuiltModel:
    """Build the registered model ``name`` (see :meth:`ModelSpec.build`)."""
    return model_spec(name).build(num_classes=num_classes, dropout=dropout,
                                  dropout_after=dropout_after, weights=weights)


def weights_file(spec: ModelSpec, weights: str | Path) -> Path:
    """The file ``weights`` names for ``spec``: a packaged trunk's name resolves to its file."""
    if spec.weights == "trunk":
        from robot.model.trunks import trunk_path

        return trunk_path(weights)
    return Path(weights)


# --------------------------------------------------------------------------- the built-in kinds

_V3 = {"family": "Inception-v3", "min_input": (75, 75), "default_input": (96, 128),
       "builder": "robot.model.inception:build_inception"}

register_model(ModelSpec(
    "inception-s", summary="Inception-v3 cut to its stem, Mixed_5b and Mixed_6e; in a trial by "
    "default the packaged trunk", family="Inception-S", weights="trunk",
    head_weights=DEFAULT_TRUNK, builder="robot.model.trunk_file:build_with_trunk"))
register_model(ModelSpec("inception-ri", summary="Inception-v3, random initialisation", **_V3))
register_model(ModelSpec("inception-pt", summary="Inception-v3 with ImageNet weights",
                         weights="imagenet", weights_required=True, **_V3))
register_model(ModelSpec(
    "filterbank", summary="fixed Gabor-energy statistics and a trained head",
    family="filter bank", uses=frozenset({"learner"}),
    builder="robot.model.filterbank:build_filterbank"))
register_model(ModelSpec(
    "inception-tactile", summary="Inception-S from a pretrained tactile trunk",
    family="Inception-S", weights="trunk", weights_required=True,
    uses=frozenset({"classify"}), builder="robot.model.trunk_file:build_with_trunk"))
# the few-shot learners on the packaged trunk's features: their own learner class, no layer
# trained, the trunk's fabric prior beside it
_ON_TRUNK_FEATURES = {"family": "Inception-S", "weights": "trunk", "weights_required": True,
                      "head_weights": DEFAULT_TRUNK, "uses": frozenset({"learner"}),
                      "builder": "robot.model.trunk_file:build_with_trunk"}
register_model(ModelSpec(
    "plda", summary="the packaged trunk's features and a Bayesian few-shot model (PLDA with a "
    "Student-t scale) whose fabric prior was learned from the catalogue",
    learner="robot.model.plda:PldaLearner", **_ON_TRUNK_FEATURES))
register_model(ModelSpec(
    "plda-adaptive", summary="plda, its within-fabric spread set in each trial by how well "
    "it predicts the platforms of the trial's own comparison touches",
    learner="robot.model.plda_adaptive:AdaptivePldaLearner", **_ON_TRUNK_FEATURES))
register_model(ModelSpec(
    "plda-tempered", summary="plda, Gaussian, its within- and between-fabric spreads set in "
    "each trial by their likelihood and its evidence tempered by a learning rate the trial's "
    "own comparison touches choose",
    learner="robot.model.plda_tempered:TemperedPldaLearner", **_ON_TRUNK_FEATURES))
