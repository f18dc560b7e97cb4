"""Reading a trunk file written by ``tart robot pretrain`` into an Inception-S network.

:func:`build_with_trunk` is the registry's builder of the Inception-S kinds
(:mod:`robot.model.registry`): ``inception-s`` (a trunk optional) and
``inception-tactile`` (a trunk required).

The writer is :func:`robot.training.pretrain.save_trunk`; the reader lives here, in the
model layer, because the trial's learner loads trunks and must not depend on training.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import torch
from torch import Tensor

from robot.core.pickle_scan import weights_only_refusal
from robot.model.inception import InceptionNet, ModelError
from robot.model.registry import BuiltModel, ModelSpec

__all__ = ["build_with_trunk", "load_trunk"]


@functools.lru_cache(maxsize=8)
def _read_trunk(path: str, mtime_ns: int, size: int) -> tuple[dict[str, Tensor], dict[str, Any]]:
    """One trunk file's weights and card, read once per process (every trial of a run
    loads the same trunk; the key changes when the file does)."""
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        return blob["state_dict"], blob["card"]
    except Exception as exc:
        raise ModelError(f"{path}: not a tart trunk file ({weights_only_refusal(exc)})") from None


def load_trunk(net: InceptionNet, path: str | Path) -> dict[str, Any]:
    """Load a :func:`save_trunk` file into an Inception-S ``net`` (``fc`` untouched);
    returns the file's card. ``path`` may name a packaged trunk (:mod:`robot.model.trunks`).
    A file of another format or shape is an error naming it."""
    from robot.model.trunks import packaged_trunks, trunk_path

    path = trunk_path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such trunk weights file (packaged trunks: "
                         f"{', '.join(packaged_trunks()) or 'none'})")
    stat = path.stat()
    state, card = _read_trunk(str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if card.get("format") != "tart-trunk-1" or net.variant != "s":
        raise ModelError(f"{path}: a {card.get('model', '?')} trunk of format "
                         f"{card.get('format', '?')}; this learner is inception-{net.variant}")
    own = net.state_dict()
    wrong = [k for k in own if not k.startswith("fc.") and (
        k not in state or tuple(state[k].shape) != tuple(own[k].shape))]
    if wrong:
        raise ModelError(f"{path}: does not fit inception-s ({len(wrong)} parameter(s), "
                         f"e.g. {wrong[0]})")
    net.load_state_dict({k: v.float() if v.is_floating_point() else v
                         for k, v in state.items()}, strict=False)
    return dict(card)


def build_with_trunk(spec: ModelSpec, *, num_classes: int, dropout: float,
                     dropout_after: tuple[str, ...], weights: str | Path | None) -> BuiltModel:
    """Inception-S, with the trunk ``weights`` loaded if given; the card says whether the
    trunk expects background-subtracted touches."""
    net = InceptionNet("s", num_classes=num_classes, dropout=dropout,
                       dropout_after=dropout_after)
    if weights is None:
        return BuiltModel(net)
    card = load_trunk(net, weights)
    return BuiltModel(net, bool(card.get("settings", {}).get("background")), card)
