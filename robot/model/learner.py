"""The in-trial learner: model update on the comparison touches, prediction for the reference.

As in the paper (section III-B) and ARCHITECTURE.md ("Robot method"):

- every comparison touch is a training sample labelled with its platform
  (1-4); with data augmentation it enters the training set as
  ``rotations`` (10) randomly rotated copies;
- the model is trained ``epochs_initial`` (10) epochs after the initial five
  touches and ``epochs_per_round`` (10) more after every new touch; training
  continues (same weights, same optimiser), it never restarts;
- the reference touch(es) are seen as ``reference_copies`` (10) rotated
  copies; the prediction averages the softmax over the copies, and the MC
  samples (``mc_samples`` dropout masks, :mod:`robot.model.mc_dropout`) feed the
  strategies.

Rotations never leave black corners: every copy is the largest 3:4 rectangle
that fits inside the image at *any* angle (its diagonal is the image height,
so 144 × 192 px of a 240 × 320 image), cut out at the copy's angle and
resampled to ``input_size`` (:func:`rotated_crops`).

Two training regimes (``train_layers``):

- ``"all"`` — the paper's algorithm: every layer trained, batch norm in
  training mode while training; its inference statistics are recomputed for
  the current weights before every prediction (``batch_norm``, see
  :meth:`Learner._recalibrate_batch_norm` for why the running average fails);
- ``"head"`` — the fast default: the deterministic trunk (everything before
  the first dropout point) is frozen after its batch-norm statistics are set
  once per trial from the unlabelled initial touches (data-dependent
  initialisation, Krähenbühl et al. 2016); only the stochastic head is
  trained, on trunk features computed once per copy and cached. Random
  convolutional features are known to be strong texture descriptors
  (Ustyuzhaninov et al. 2017, "What does it take to generate natural
  textures?"), and the trunk runs once per touch instead of once per copy per
  epoch, which is what brings a round under a second on two CPU cores.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np
import torch
import torch.nn.functional as F  # noqa: N812
from pydantic import Field, field_validator, model_validator
from torch import Tensor, nn

from protocols.protocol import ProtocolModel
from robot.model.inception import check_dropout_rate
from robot.model.mc_dropout import mc_dropout, stochastic_head
from robot.model.registry import (
    DEFAULT_DROPOUT,
    DEFAULT_DROPOUT_AFTER,
    DEFAULT_INPUT_SIZE,
    DEFAULT_MC_SAMPLES,
    DEFAULT_TRUNK,
    MIN_INPUT_SIZE,
    ModelError,
    model_names,
    model_spec,
)

__all__ = ["DEFAULT_TRUNK", "Learner", "LearnerSettings", "make_learner", "resolve_device",
           "rotated_crops", "to_tensor"]


class LearnerSettings(ProtocolModel):
    """Model and training settings of one robot run: the protocol's ``model:`` block.

    One pydantic model for the YAML file and the learner alike, so each idea
    has one field name, one default and one check. See the module docstring
    for what the fields do; the ones that need a word more:

    Parameters
    ----------
    name
        A model of the registry (:mod:`robot.model.registry`) offered to the learner:
        ``inception-s`` (default), ``inception-ri``, ``inception-pt``, or
        ``filterbank``: the fixed Gabor-energy statistics of :mod:`robot.model.filterbank`
        (no trained trunk: only batch norm, set from the trial's touches, and the head).
    weights
        ``inception-pt``: the local file of torchvision ``inception_v3``
        ImageNet weights; ``inception-s``: a trunk written by ``tart robot
        pretrain``, or the name of a packaged one (:mod:`robot.model.trunks`); by default
        the model's ``head_weights`` in the registry when it is trained in ``head`` mode
        (``inception-s``: the packaged :data:`DEFAULT_TRUNK`), and none otherwise
        (``weights: null``: the random trunk)
        (frozen in head mode, its batch-norm statistics kept; if it was
        trained on background-subtracted touches, the sensor's no-contact frame is
        subtracted from every touch). Relative paths are resolved against the
        protocol's folder when a protocol is loaded.
    dropout
        Rate of every MC-dropout layer, in [0, 1).
    train_layers
        ``head`` (fast default) or ``all`` (the paper's regime).
    input_size
        ``(rows, cols)`` the rotate-then-crop copies are resampled to. Every
        copy is the 144 × 192 window of the 240 × 320 image that fits at any
        angle, so ``[240, 320]`` upsamples that window; no setting shows the
        model the image's corners.
    batch_norm
        ``all`` mode only: where batch norm's inference statistics come from
        (see :meth:`Learner.predict`). ``recalibrate`` (default) recomputes
        them for the current weights before each prediction; ``cumulative``
        averages the batch statistics of every training step of the trial;
        ``running`` is PyTorch's default momentum 0.1, kept to reproduce the
        collapse it causes.
    device
        ``cpu`` (default, the tested path), ``cuda``, or ``auto`` (CUDA when
        available).

    Examples
    --------
    >>> LearnerSettings(dropout=0.15).dropout
    0.15
    >>> LearnerSettings().weights, LearnerSettings(train_layers="all").weights
    ('tactile-v1', None)
    >>> LearnerSettings(weights=None).weights is None  # the random trunk
    True
    """

    name: str = "inception-s"
    weights: str | None = None
    dropout: float = DEFAULT_DROPOUT
    dropout_after: tuple[str, ...] = DEFAULT_DROPOUT_AFTER
    train_layers: Literal["all", "head"] = "head"
    input_size: tuple[int, int] = DEFAULT_INPUT_SIZE
    augment: bool = True
    rotations: int = Field(10, ge=1)
    reference_copies: int = Field(10, ge=1)
    epochs_initial: int = Field(10, ge=0)
    epochs_per_round: int = Field(10, ge=0)
    batch_size: int = Field(32, ge=2)
    lr: float = Field(1e-3, gt=0)
    head_lr: float = Field(1e-2, gt=0)
    mc_samples: int = Field(DEFAULT_MC_SAMPLES, ge=1)
    batch_norm: Literal["recalibrate", "cumulative", "running"] = "recalibrate"
    device: Literal["auto", "cpu", "cuda"] = "cpu"

    @model_validator(mode="after")
    def _default_trunk(self) -> LearnerSettings:
        # A model's head weights (inception-s: the packaged trunk) are its default in the
        # default (head) regime; the paper's regime (every layer trained) and the other
        # models start from their own initialisation unless weights are given. An explicit
        # null keeps the random trunk.
        default = model_spec(self.name).head_weights
        if ("weights" not in self.model_fields_set and default is not None
                and self.train_layers == "head"):
            object.__setattr__(self, "weights", default)
        return self

    @model_validator(mode="after")
    def _input_fits_the_model(self) -> LearnerSettings:
        # at load, not at the first trial: a protocol whose model cannot take its input
        # is refused before anything runs
        try:
            model_spec(self.name).check_input(self.input_size)
        except ModelError as exc:
            raise ValueError(f"input_size {self.input_size[0]}x{self.input_size[1]}: "
                             f"{exc}") from None
        return self

    @model_validator(mode="after")
    def _regime_of_the_model(self) -> LearnerSettings:
        spec = model_spec(self.name)
        if spec.learner is not None and self.train_layers != "head":
            raise ValueError(f"model {self.name} trains no layer (its learner is its own): "
                             "train_layers must be head")
        return self

    @field_validator("name")
    @classmethod
    def _registered(cls, name: str) -> str:
        known = model_names("learner")
        if name not in known:
            raise ValueError(f"unknown model {name!r} (one of {', '.join(known)})")
        return name

    @field_validator("dropout")
    @classmethod
    def _dropout_rate(cls, rate: float) -> float:
        check_dropout_rate(rate)
        return rate

    @field_validator("input_size")
    @classmethod
    def _big_enough(cls, size: tuple[int, int]) -> tuple[int, int]:
        if size[0] < MIN_INPUT_SIZE[0] or size[1] < MIN_INPUT_SIZE[1]:
            raise ValueError(f"input_size must be at least {MIN_INPUT_SIZE[0]} x "
                             f"{MIN_INPUT_SIZE[1]} (Inception's stem)")
        return size


def resolve_device(name: str) -> torch.device:
    """``auto`` → CUDA if available, else CPU; ``cuda`` without a GPU is an error.

    Examples
    --------
    >>> resolve_device("cpu")
    device(type='cpu')
    """
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ModelError("model.device is 'cuda' but PyTorch sees no CUDA device "
                         "(use 'auto' or 'cpu')")
    return torch.device(name)


def trunk_background(built: Any, background: Callable[[], np.ndarray | None] | None,
                     weights: Any) -> Tensor | None:
    """The sensor's no-contact frame as a tensor, for a trunk trained on background-
    subtracted touches (``built.background``); None for any other trunk.

    Raises :class:`ModelError` where such a trunk meets a sensor without the frame.
    """
    if not built.background:
        return None
    frame = background() if background is not None else None
    if frame is None:
        raise ModelError(f"{weights}: this trunk was trained on background-subtracted "
                         "touches, and the sensor has no no-contact frame (its "
                         "no_contact_frame() returned None)")
    return to_tensor(frame)


def to_tensor(image: np.ndarray) -> Tensor:
    """``uint8 [H, W, 3]`` → ``float32 [3, H, W]`` in ``[-1, 1]``."""
    t = torch.from_numpy(np.array(image, dtype=np.uint8, copy=True)).permute(2, 0, 1).float()
    return t / 127.5 - 1.0


def rotated_crops(image: Tensor, angles_deg: np.ndarray, size: tuple[int, int]) -> Tensor:
    """Rotate-then-crop copies of one image: ``[3, H, W]`` → ``[n, 3, size]``.

    Each copy is the centred 3:4 rectangle whose diagonal equals the image's
    smaller side (so it lies inside the image at every angle: no black
    corners), rotated by its angle and resampled bilinearly to ``size``
    (``(rows, cols)``). When ``size`` is at least 2× smaller than the crop, the
    image is first box-filtered by that factor (no aliasing).

    Examples
    --------
    >>> img = torch.ones(3, 240, 320)
    >>> out = rotated_crops(img, np.array([0.0, 45.0, 123.0]), (72, 96))
    >>> out.shape, bool(out.min() > 0.999)  # no black corners
    (torch.Size([3, 3, 72, 96]), True)
    """
    _, height, width = image.shape
    diagonal = min(height, width)
    crop_h, crop_w = 0.6 * diagonal, 0.8 * diagonal  # 3:4:5 triangle
    factor = max(1, int(min(crop_h / size[0], crop_w / size[1])))
    if factor > 1:
        image = F.avg_pool2d(image.unsqueeze(0), factor).squeeze(0)
    src = image.unsqueeze(0).expand(len(angles_deg), *image.shape)
    theta = torch.zeros(len(angles_deg), 2, 3)
    rad = torch.as_tensor(np.radians(np.asarray(angles_deg, dtype=np.float64)),
                          dtype=torch.float32)
    c, s = torch.cos(rad), torch.sin(rad)
    # output (x, y) in [-1, 1] -> pixel offset R(angle) @ (x * w/2, y * h/2) -> input [-1, 1]
    theta[:, 0, 0] = c * crop_w / width
    theta[:, 0, 1] = -s * crop_h / width
    theta[:, 1, 0] = s * crop_w / height
    theta[:, 1, 1] = c * crop_h / height
    grid = F.affine_grid(theta, [len(angles_deg), 3, *size], align_corners=False)
    return F.grid_sample(src, grid, mode="bilinear", padding_mode="border",
                         align_corners=False)


class Learner:
    """The model of one trial: observe touches, update, predict for the reference.

    Parameters
    ----------
    settings
        :class:`LearnerSettings`.
    seed
        Seeds the weights, the rotation angles, the batches and the dropout
        masks: the same seed and touches give the same predictions.
    """

    def __init__(self, settings: LearnerSettings, seed: int, *,
                 background: Callable[[], np.ndarray | None] | None = None) -> None:
        self.settings = settings
        self.device = resolve_device(settings.device)
        sequence = np.random.SeedSequence([int(seed), 0x7A27])
        init_seed, rng_seed, torch_seed = sequence.generate_state(3)
        self.rng = np.random.default_rng(int(rng_seed))
        self.generator = torch.Generator(device=self.device).manual_seed(int(torch_seed))
        spec = model_spec(settings.name)
        spec.check_input(settings.input_size)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(init_seed))
            built = spec.build(num_classes=4, dropout=settings.dropout,
                               dropout_after=settings.dropout_after, weights=settings.weights)
        self.net = built.net
        self.trunk_card = built.card
        self.background = trunk_background(built, background, settings.weights)
        if self.background is not None:
            self.background = self.background.to(self.device)
        # channels-last convolutions: oneDNN then needs no layout reorders (measured on one
        # CPU thread, 50 copies at 72x96 through the tactile-v1 trunk: 0.29 s against 0.45 s)
        self.net.to(self.device, memory_format=torch.channels_last)
        if settings.train_layers == "all" and settings.batch_norm != "running":
            for bn in self._batch_norms():
                bn.momentum = None  # cumulative average of the batches seen
        for module in self.net.modules():
            if hasattr(module, "generator"):
                module.generator = self.generator
        self.train_x: list[Tensor] = []  # per sample: [copies, 3, h, w]
        self.train_y: list[int] = []
        self.ref_x: list[Tensor] = []
        self.train_h: list[Tensor] = []  # cached trunk features (head mode)
        self.ref_h: list[Tensor] = []
        self.calibrated = False
        if settings.train_layers == "head":
            for p in self.net.parameters():
                p.requires_grad_(False)
            head = self._head_parameters()
            for p in head:
                p.requires_grad_(True)
            self.optimizer = torch.optim.Adam(head, lr=settings.head_lr)
        else:
            self.optimizer = torch.optim.Adam(self.net.parameters(), lr=settings.lr)

    # ---------------------------------------------------------------- data

    def _head_parameters(self) -> list[nn.Parameter]:
        names = set(self.net.stages[self.net.split:]) | {"fc"}
        return [p for n, p in self.net.named_parameters() if n.split(".")[0] in names]

    def _batch_norms(self) -> list[nn.BatchNorm2d]:
        return [m for m in self.net.modules() if isinstance(m, nn.BatchNorm2d)]

    def _copies(self, image: np.ndarray, n: int) -> Tensor:
        angles = self.rng.uniform(0.0, 360.0, size=n) if n > 1 or self.settings.augment else (
            np.zeros(1))
        x = to_tensor(image)
        if self.background is not None:
            x = x - self.background.cpu()  # (image - frame) / 127.5, as the trunk was trained
        return rotated_crops(x, angles, self.settings.input_size).to(self.device)

    def observe(self, platform: int, image: np.ndarray) -> None:
        """Add one touch: platform 0 = reference, 1-4 = a labelled comparison sample."""
        if platform == 0:
            self.ref_x.append(self._copies(image, self.settings.reference_copies))
        elif platform in (1, 2, 3, 4):
            n = self.settings.rotations if self.settings.augment else 1
            self.train_x.append(self._copies(image, n))
            self.train_y.append(platform - 1)
        else:
            raise ValueError(f"platform must be 0-4, got {platform}")

    def _features(self, batch: Tensor) -> Tensor:
        with torch.no_grad(), mc_dropout(self.net):
            return self.net.features(batch)

    def _calibrate(self) -> None:
        """Set the trunk's batch-norm statistics from every image seen so far (head mode).

        One pass in training mode over all copies: each batch-norm layer
        normalises with the batch's statistics and keeps them (cumulative
        average of one batch), and the pass's output is those images' features.
        Pretrained weights (``inception-pt``) keep their ImageNet statistics.
        """
        images = torch.cat(self.train_x + self.ref_x)
        if self.settings.weights is None:  # pretrained weights keep their own statistics
            for bn in self._batch_norms():
                bn.reset_running_stats()
                bn.momentum = None
            self.net.train()
        else:
            self.net.eval()
        with torch.no_grad():
            features = self.net.features(images)
        self.net.eval()
        sizes = [len(x) for x in self.train_x + self.ref_x]
        chunks = list(torch.split(features, sizes))
        self.train_h = chunks[:len(self.train_x)]
        self.ref_h = chunks[len(self.train_x):]
        self.calibrated = True

    def _sync_features(self) -> None:
        if not self.calibrated:
            self._calibrate()
        while len(self.train_h) < len(self.train_x):
            self.train_h.append(self._features(self.train_x[len(self.train_h)]))
        while len(self.ref_h) < len(self.ref_x):
            self.ref_h.append(self._features(self.ref_x[len(self.ref_h)]))

    # ---------------------------------------------------------------- update

    def update(self, epochs: int) -> None:
        """Train ``epochs`` more epochs on every comparison copy so far (continued training)."""
        if not self.train_x:
            return
        head = self.settings.train_layers == "head"
        if head:
            self._sync_features()
            inputs = torch.cat(self.train_h)
        else:
            inputs = torch.cat(self.train_x)
        labels = torch.cat([torch.full((len(x),), y, dtype=torch.long, device=self.device)
                            for x, y in zip(self.train_x, self.train_y, strict=True)])
        n = len(labels)
        size = self.settings.batch_size
        self.net.train()
        if head:
            self.net.eval()
            for d in self.net.dropouts.values():
                d.train()
        for _ in range(epochs):
            order = torch.randperm(n, generator=self.generator, device=self.device)
            for start in range(0, n, size):
                idx = order[start:start + size]
                if not head and len(idx) < 2:  # batch norm needs two samples
                    continue
                batch = inputs[idx]
                logits = self.net.stochastic(batch) if head else self.net(batch)
                loss = F.cross_entropy(logits, labels[idx])
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                self.optimizer.step()
        self.net.eval()

    # ---------------------------------------------------------------- prediction

    def predict(self) -> np.ndarray:
        """MC-dropout probabilities of the reference copies: ``[mc_samples, n_ref, 4]``."""
        if not self.ref_x:
            raise ValueError("no reference touch yet")
        if self.settings.train_layers == "head":
            self._sync_features()
            features = torch.cat(self.ref_h)
        else:
            if self.settings.batch_norm == "recalibrate":
                self._recalibrate_batch_norm()
            features = self._features(torch.cat(self.ref_x))
        samples = self.settings.mc_samples if self.settings.dropout > 0 else 1
        probs = stochastic_head(self.net, features, samples, self.generator)
        return probs.double().cpu().numpy()

    def _recalibrate_batch_norm(self) -> None:
        """Batch-norm statistics of the current weights, from every image of the trial.

        ``all`` mode trains every layer for only ~10-90 steps per trial, so a
        running average with PyTorch's momentum (0.1) still remembers the
        random initialisation and the early weights when the model predicts:
        its variances were 2-4× the real ones in the early layers, and the
        prediction collapsed onto one platform. Before each prediction this
        resets the statistics and recomputes them, in inference conditions
        (dropout on, as in MC sampling), with one pass over the training set
        (the comparison copies) — "precise BN" (Wu & Johnson 2021, "Rethinking
        'Batch' in BatchNorm"). The reference copies are left out: including
        them (as the head mode's calibration does) gave smaller margins on
        separable gratings (p(match) 0.47-0.56 against 0.59-0.85), and it keeps
        the sample being classified out of its own normalisation.
        """
        for bn in self._batch_norms():
            bn.reset_running_stats()
            bn.momentum = None
        images = torch.cat(self.train_x)
        chunk = 4 * self.settings.batch_size
        with torch.no_grad(), mc_dropout(self.net, self.generator):
            for bn in self._batch_norms():
                bn.train()  # normalise with, and accumulate, the batch's statistics
            for start in range(0, len(images), chunk):
                part = images[start:start + chunk]
                if len(part) > 1:  # batch norm needs two samples
                    self.net(part)
        self.net.eval()

    @property
    def n_train(self) -> int:
        """Comparison samples seen (touches, not copies)."""
        return len(self.train_y)


def epochs_for(settings: LearnerSettings, round_index: int) -> int:
    """Epochs to train after a round (round 0: the initial phase)."""
    return settings.epochs_initial if round_index == 0 else settings.epochs_per_round


def make_learner(settings: LearnerSettings, seed: int, *,
                 background: Callable[[], np.ndarray | None] | None = None) -> Any:
    """The trial's learner for ``settings.name``: the model's own (the registry's
    ``learner``, e.g. :class:`~robot.model.plda.PldaLearner`) or the MC-dropout
    :class:`Learner`. Both observe touches, update and predict ``[M, K, 4]``."""
    own = model_spec(settings.name).learner_class()
    return (own or Learner)(settings, seed, background=background)
