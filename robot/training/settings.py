"""Settings and options of the offline training commands (``tart robot pretrain``, ``classify``).

Each is one pydantic model whose fields carry their defaults and constraints, so an
option is checked where it is declared and before any work starts:

- :class:`PretrainSettings`, :class:`ClassifySettings`: what the training functions
  (:func:`robot.training.pretrain.pretrain`,
  :func:`robot.training.classify_experiment.run_classification`) take;
- :class:`PretrainOptions`, :class:`ClassifyOptions`: a whole command, its settings
  plus its data and files (output, recordings, weights, models), each file and folder
  checked to exist (or not to, for an output) and each model checked against the
  registry (:mod:`robot.model.registry`) with what it needs.

The command line (:mod:`robot.cli.commands`) maps its arguments onto an options model
and turns a refusal into one line naming the option. Kept apart from the training
modules, and free of torch, so that the command line shows the defaults and checks
the options without importing torch (the PsychoPy environment of the session window
has no torch).

Examples
--------
>>> ClassifySettings().input_size
(72, 96)
>>> ClassifyOptions(out="data", models="inception-s,inception-ri").settings.input_size
(96, 128)
>>> from pydantic import ValidationError
>>> try:
...     PretrainSettings(steps=0)
... except ValidationError as exc:
...     print(exc.errors()[0]["loc"], exc.errors()[0]["type"])
('steps',) greater_than_equal
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
)

from robot.fabrics.catalogue import FAMILIES, PACKAGED_CATALOGUES
from robot.model.registry import (
    DEFAULT_INPUT_SIZE,
    DEFAULT_TRUNK,
    MIN_INPUT_SIZE,
    ModelError,
    model_names,
    model_spec,
    weights_file,
)

__all__ = ["DEFAULT_THREADS", "ClassifyOptions", "ClassifySettings", "PretrainOptions",
           "PretrainSettings", "PriorOptions", "parse_input_size"]

DEFAULT_THREADS = 2
"""Torch threads of the training commands (the suite's two-core machines)."""

Objective = Literal["simclr", "supervised"]
Augmentation = Literal["pressure", "lighting", "wear"]


def _augmentations(value: Any) -> Any:
    """``true``/``false``, ``"pressure,lighting"`` or a list: the augmentations, in order."""
    if value is True:
        return ("pressure", "lighting", "wear")
    if value is False or value is None:
        return ()
    if isinstance(value, str):
        return tuple(v.strip() for v in value.split(",") if v.strip())
    return value


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def parse_input_size(value: Any) -> Any:
    """``"RxC"`` (``96x128``) → ``(96, 128)``; anything else is left to the field's type.

    Examples
    --------
    >>> parse_input_size("96x128"), parse_input_size([48, 64])
    ((96, 128), [48, 64])
    """
    if isinstance(value, str):
        parts = value.lower().split("x")
        try:
            rows, cols = (int(p) for p in parts)
        except ValueError:
            raise ValueError(f"expected ROWSxCOLS, e.g. 96x128, got {value!r}") from None
        return rows, cols
    return value


def _check_input_size(size: tuple[int, int]) -> tuple[int, int]:
    if size[0] < MIN_INPUT_SIZE[0] or size[1] < MIN_INPUT_SIZE[1]:
        raise ValueError(f"must be at least {MIN_INPUT_SIZE[0]}x{MIN_INPUT_SIZE[1]} "
                         f"(Inception's stem), got {size[0]}x{size[1]}")
    return size


def _existing_folder(path: Path | None) -> Path | None:
    if path is not None and not path.is_dir():
        raise ValueError(f"{path}: no such folder" if not path.exists()
                         else f"{path}: not a folder")
    return path


def _not_a_file(path: Path | None) -> Path | None:
    if path is not None and path.exists() and not path.is_dir():
        raise ValueError(f"{path}: is a file, not a folder")
    return path


def _comma_list(value: Any) -> Any:
    if isinstance(value, str):
        return tuple(v.strip() for v in value.split(",") if v.strip())
    return value


# --------------------------------------------------------------------------- pretraining


class PretrainSettings(_Model):
    """How a trunk is pretrained.

    Parameters
    ----------
    objective : {"simclr", "supervised"}
        See :mod:`robot.training.pretrain`.
    background : bool
        Subtract the no-contact frame from every touch first.
    steps, batch_fabrics : int
        Optimiser steps (at least 1), and fabrics per batch (at least 2; each
        contributes two touches).
    lr, weight_decay : float
        AdamW's learning rate (positive) and weight decay (at least 0).
    temperature : float
        NT-Xent's temperature (``simclr``; positive).
    input_size : tuple of int
        ``(rows, cols)`` of the rotate-then-crop copies (the learner's ``input_size``).
    seed : int
        Seeds the weights, the batches and the rotations (at least 0).
    augment : tuple of str
        Which GelSight augmentations also vary each view: any of ``pressure``,
        ``lighting``, ``wear`` (:mod:`robot.training.augment`); ``true`` means all
        three. Empty (the default), nothing more is drawn, so a recipe without them
        keeps its weights.
    """

    objective: Objective = "simclr"
    background: bool = True
    steps: int = Field(600, ge=1)
    batch_fabrics: int = Field(32, ge=2)
    lr: float = Field(1e-3, gt=0)
    weight_decay: float = Field(1e-4, ge=0)
    temperature: float = Field(0.2, gt=0)
    input_size: tuple[int, int] = DEFAULT_INPUT_SIZE
    seed: int = Field(0, ge=0)
    augment: tuple[Augmentation, ...] = ()

    _input_size = field_validator("input_size", mode="before")(classmethod(
        lambda cls, v: parse_input_size(v)))
    _augment = field_validator("augment", mode="before")(classmethod(
        lambda cls, v: _augmentations(v)))

    @field_validator("input_size")
    @classmethod
    def _big_enough(cls, size: tuple[int, int]) -> tuple[int, int]:
        return _check_input_size(size)


class PretrainOptions(_Model):
    """``tart robot pretrain``: the settings, the touches to train on and the file to write.

    Parameters
    ----------
    force : bool
        Overwrite an existing ``out``.
    out : Path
        The weights file to write; it must not exist unless ``force``, nor be a folder.
    replay : Path or None
        A lab's recordings (a replay data set folder, which must exist).
    fabrics_per_structure : int
        Random synthetic fabrics per structure (at least 0; 0 needs ``replay``).
    exclude_family : tuple of str
        Families of :data:`robot.fabrics.catalogue.FAMILIES` left out (not all of them
        when synthetic fabrics are drawn).
    touches : int
        Touches per synthetic fabric (at least 2: a positive pair).
    threads : int
        Torch threads (at least 1).
    cache_dir : Path or None
        Touch cache (not a file).
    progress : bool
        Show a progress bar.
    settings : PretrainSettings
    """

    force: bool = False
    out: Path
    replay: Path | None = None
    fabrics_per_structure: int = Field(24, ge=0)
    exclude_family: tuple[str, ...] = ()
    touches: int = Field(8, ge=2)
    threads: int = Field(DEFAULT_THREADS, ge=1)
    cache_dir: Path | None = None
    progress: bool = True
    settings: PretrainSettings = PretrainSettings()

    @field_validator("out")
    @classmethod
    def _writable(cls, out: Path, info: ValidationInfo) -> Path:
        if out.is_dir():
            raise ValueError(f"{out}: is a folder; give the weights file to write (.pt)")
        if out.exists() and not info.data.get("force"):
            raise ValueError(f"{out}: exists; pass --force to overwrite it")
        return out

    _replay = field_validator("replay")(classmethod(lambda cls, v: _existing_folder(v)))
    _cache = field_validator("cache_dir")(classmethod(lambda cls, v: _not_a_file(v)))

    @field_validator("fabrics_per_structure")
    @classmethod
    def _some_touches(cls, n: int, info: ValidationInfo) -> int:
        if n == 0 and info.data.get("replay") is None:
            raise ValueError("0 draws no synthetic fabric: give recordings (--replay) or at "
                             "least 1")
        return n

    @field_validator("exclude_family", mode="before")
    @classmethod
    def _families(cls, value: Any, info: ValidationInfo) -> Any:
        families = tuple(value) if isinstance(value, (list, tuple)) else (value,)
        unknown = [f for f in families if f not in FAMILIES]
        if unknown:
            raise ValueError(f"unknown family {', '.join(map(str, unknown))} "
                             f"(known: {', '.join(FAMILIES)})")
        if info.data.get("fabrics_per_structure") and set(FAMILIES) <= set(families):
            raise ValueError("leaves no family to pretrain on")
        return families


# --------------------------------------------------------------------------- fabric prior


class PriorOptions(_Model):
    """``tart robot prior``: the fabric prior of a trunk, for ``model: plda``.

    Parameters
    ----------
    trunk : str
        A packaged trunk's name (``tactile-v1``) or a trunk file written by
        ``tart robot pretrain`` (which must exist).
    out : Path or None
        The prior file (default: ``<trunk>.prior.npz`` beside the trunk, where the
        ``plda`` learner looks); it must not exist unless ``force``, nor be a folder.
    force : bool
        Overwrite an existing ``out``.
    exclude_family : tuple of str
        Families left out (not all): a leave-one-family-out trunk's prior leaves out its
        held-out family.
    fabrics_per_structure : int
        Random synthetic fabrics per structure (at least 4: a family of one structure must
        fill a 4-way layout when it is left out).
    touches : int
        Touches per fabric (at least 5: the selection's trials touch a comparison up to 4
        times and its match once more).
    seed : int
        The fabrics' seed (at least 0; default 3: not the pretraining's fabrics).
    rotations : int
        Rotated copies per touch (at least 1; the learner's ``model.rotations``).
    input_size : tuple of int
        The learner's ``model.input_size``.
    threads : int
        Torch threads (at least 1).
    cache_dir : Path or None
        Touch cache (not a file).
    """

    trunk: str = DEFAULT_TRUNK
    force: bool = False
    out: Path | None = Field(None, validate_default=True)
    exclude_family: tuple[str, ...] = ()
    fabrics_per_structure: int = Field(12, ge=4)
    touches: int = Field(8, ge=5)
    seed: int = Field(3, ge=0)
    rotations: int = Field(10, ge=1)
    input_size: tuple[int, int] = DEFAULT_INPUT_SIZE
    threads: int = Field(DEFAULT_THREADS, ge=1)
    cache_dir: Path | None = None

    _input_size = field_validator("input_size", mode="before")(classmethod(
        lambda cls, v: parse_input_size(v)))
    _input_big_enough = field_validator("input_size")(classmethod(
        lambda cls, v: _check_input_size(v)))
    _cache = field_validator("cache_dir")(classmethod(lambda cls, v: _not_a_file(v)))

    @field_validator("trunk")
    @classmethod
    def _a_trunk(cls, trunk: str) -> str:
        path = weights_file(model_spec("plda"), trunk)
        if not path.is_file():
            raise ValueError(f"{trunk}: no such trunk file (a packaged trunk's name or a file "
                             "written by tart robot pretrain)")
        return trunk

    @field_validator("exclude_family", mode="before")
    @classmethod
    def _families(cls, value: Any) -> Any:
        families = tuple(value) if isinstance(value, (list, tuple)) else (value,)
        unknown = [f for f in families if f not in FAMILIES]
        if unknown:
            raise ValueError(f"unknown family {', '.join(map(str, unknown))} "
                             f"(known: {', '.join(FAMILIES)})")
        if len(set(FAMILIES) - set(families)) < 2:
            raise ValueError("leaves fewer than two families (the hyper-parameters are "
                             "chosen by leaving one out)")
        return families

    @field_validator("out")
    @classmethod
    def _writable(cls, out: Path | None, info: ValidationInfo) -> Path | None:
        from robot.model.trunks import prior_path

        if out is None:
            if "trunk" not in info.data:  # refused already
                return None
            out = prior_path(info.data["trunk"])
        if out.is_dir():
            raise ValueError(f"{out}: is a folder; give the prior file to write (.npz)")
        if out.exists() and not info.data.get("force"):
            raise ValueError(f"{out}: exists; pass --force to overwrite it")
        return out


# --------------------------------------------------------------------------- supervised experiment


class ClassifySettings(_Model):
    """The experiment's settings (defaults: the paper's 10 / 20 touches, a CPU-sized input).

    ``input_size`` 72 × 96 on a CPU (the default trial input,
    :data:`robot.model.registry.DEFAULT_INPUT_SIZE`); the paper's 240 × 320 on a GPU
    (``device="cuda"``). Every count is at least 1, ``batch_size`` at least 2 (batch
    norm), ``lr`` positive, ``seed`` at least 0.

    ``patience``: train each run until its validation accuracy has plateaued, the
    paper's "trained until the validation accuracy converges": a run stops at the first
    evaluation that ends ``patience`` evaluations in a row none of which rose above the
    best accuracy before them (step 0 included), or at ``steps``, whichever comes first
    (:func:`robot.training.plateau.plateau_reached` says which). ``None``
    (default): every run trains ``steps`` steps.
    """

    train_per_fabric: int = Field(10, ge=1)
    val_per_fabric: int = Field(20, ge=1)
    steps: int = Field(300, ge=1)
    patience: int | None = Field(None, ge=1)
    eval_every: int = Field(10, ge=1)
    batch_size: int = Field(32, ge=2)
    lr: float = Field(1e-3, gt=0)
    input_size: tuple[int, int] = DEFAULT_INPUT_SIZE
    runs: int = Field(3, ge=1)
    seed: int = Field(0, ge=0)
    device: Literal["cpu", "cuda"] = "cpu"

    _input_size = field_validator("input_size", mode="before")(classmethod(
        lambda cls, v: parse_input_size(v)))

    @field_validator("input_size")
    @classmethod
    def _big_enough(cls, size: tuple[int, int]) -> tuple[int, int]:
        return _check_input_size(size)


class ClassifyOptions(_Model):
    """``tart robot classify``: the settings, the models, their files and the touches.

    Parameters
    ----------
    out : Path
        The data folder (not a file); the record goes to
        ``out/derivatives/tart-robot/classify/fig2_classify.tsv``.
    models : tuple of str
        Models of the registry offered to the experiment, each once (a comma-separated
        string is split).
    imagenet_weights : Path or None
        The ImageNet weights file, which must exist; required when a model needs one
        (``inception-pt``).
    trunk : str
        The trunk of the models that need one (``inception-tactile``): a file written by
        ``tart robot pretrain`` or a packaged trunk's name; it must exist.
    replay : Path or None
        A recorded data set's folder instead of the synthetic fabrics (must exist).
    catalogue : str or None
        The synthetic fabrics' catalogue: a file that exists or a packaged name.
    fabrics : tuple of str or None
        A subset of the fabrics (checked against the catalogue or data set when it is
        opened).
    threads : int
        Torch threads (at least 1).
    cache_dir : Path or None
        Touch cache (not a file).
    use_cache, progress : bool
    input_size : tuple of int or None
        ``None``: :data:`~robot.model.registry.DEFAULT_INPUT_SIZE`, or the largest
        ``default_input`` of the models that cannot run at it (96 × 128 for
        Inception-v3). Every model must accept it (its ``min_input``).
    settings : ClassifySettings
        Its ``input_size`` is the one above.
    """

    out: Path
    models: tuple[str, ...] = ("inception-s", "inception-ri")
    imagenet_weights: Path | None = Field(None, validate_default=True)
    trunk: str = Field(DEFAULT_TRUNK, validate_default=True)
    replay: Path | None = None
    catalogue: str | None = None
    fabrics: tuple[str, ...] | None = None
    threads: int = Field(DEFAULT_THREADS, ge=1)
    cache_dir: Path | None = None
    use_cache: bool = True
    progress: bool = True
    input_size: tuple[int, int] | None = Field(None, validate_default=True)
    settings: ClassifySettings = Field(ClassifySettings(), validate_default=True)

    _out = field_validator("out")(classmethod(lambda cls, v: _not_a_file(v)))
    _replay = field_validator("replay")(classmethod(lambda cls, v: _existing_folder(v)))
    _cache = field_validator("cache_dir")(classmethod(lambda cls, v: _not_a_file(v)))
    _fabrics = field_validator("fabrics", mode="before")(classmethod(
        lambda cls, v: _comma_list(v)))

    @field_validator("models", mode="before")
    @classmethod
    def _registered(cls, value: Any) -> Any:
        models = _comma_list(value)
        if not models:
            raise ValueError("no model given")
        known = model_names("classify")
        unknown = [m for m in models if m not in known]
        if unknown:
            raise ValueError(f"unknown {', '.join(map(str, unknown))} (known: "
                             f"{', '.join(known)})")
        twice = sorted({m for m in models if models.count(m) > 1})
        if twice:
            raise ValueError(f"{', '.join(twice)} given more than once")
        return models

    @field_validator("imagenet_weights")
    @classmethod
    def _imagenet(cls, path: Path | None, info: ValidationInfo) -> Path | None:
        return _weights_file(path, "imagenet", info)

    @field_validator("trunk")
    @classmethod
    def _trunk(cls, trunk: str, info: ValidationInfo) -> str:
        _weights_file(trunk, "trunk", info)
        return trunk

    @field_validator("catalogue")
    @classmethod
    def _catalogue(cls, catalogue: str | None) -> str | None:
        if catalogue is not None and catalogue not in PACKAGED_CATALOGUES and not Path(
                catalogue).is_file():
            raise ValueError(f"{catalogue}: no such catalogue file (packaged: "
                             f"{', '.join(PACKAGED_CATALOGUES)})")
        return catalogue

    @field_validator("input_size", mode="before")
    @classmethod
    def _parse(cls, value: Any) -> Any:
        return parse_input_size(value)

    @field_validator("input_size")
    @classmethod
    def _fits_the_models(cls, size: tuple[int, int] | None,
                         info: ValidationInfo) -> tuple[int, int] | None:
        models = info.data.get("models")
        if not models:
            return size
        specs = [model_spec(m, "classify") for m in models]
        if size is None:
            size = DEFAULT_INPUT_SIZE
            bigger = [s.default_input for s in specs if s.default_input is not None and (
                s.min_input[0] > size[0] or s.min_input[1] > size[1])]
            if bigger:
                size = max(bigger, key=lambda rc: rc[0] * rc[1])
        _check_input_size(size)
        faults = []
        for spec in specs:
            try:
                spec.check_input(size)
            except ModelError as exc:
                faults.append(str(exc))
        if faults:
            raise ValueError(f"{size[0]}x{size[1]}: {'; '.join(faults)}")
        return size

    @field_validator("settings", mode="before")
    @classmethod
    def _with_input_size(cls, value: Any, info: ValidationInfo) -> Any:
        size = info.data.get("input_size")
        if size is None:
            return value
        if isinstance(value, ClassifySettings):
            return value.model_copy(update={"input_size": size})
        return {**dict(value), "input_size": size}


def _weights_file(value: str | Path | None, kind: str, info: ValidationInfo) -> Any | None:
    """The weights file of ``kind`` must exist, and be given if a chosen model needs one."""
    models = info.data.get("models") or ()
    specs = [model_spec(m, "classify") for m in models]
    needing = [s.name for s in specs if s.weights == kind and s.weights_required]
    if value is None:
        if needing:
            raise ValueError(f"{', '.join(needing)} needs "
                             f"{model_spec(needing[0]).needs()}")
        return None
    spec = next((s for s in specs if s.weights == kind), None) or next(
        model_spec(n) for n in model_names() if model_spec(n).weights == kind)
    path = weights_file(spec, value)
    if not path.is_file():
        extra = ""
        if kind == "trunk":
            from robot.model.trunks import packaged_trunks

            extra = f" (packaged trunks: {', '.join(packaged_trunks()) or 'none'})"
        raise ValueError(f"{value}: no such file{extra}")
    return value
