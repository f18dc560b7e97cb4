"""Trunks shipped with the suite, loaded by name (``model: {weights: tactile-v1}``).

Each packaged trunk is a file ``<name>.pt`` written by ``tart robot pretrain``
(:func:`robot.training.pretrain.save_trunk`) with its model card ``<name>.json`` beside it
(data, families, objective, seed, command, SHA-256). :func:`trunk_path` turns a
``model.weights`` value into a file: a packaged name, or a path as given.

Kept free of torch, so protocols and sweeps can be checked without it.

Examples
--------
>>> "tactile-v1" in packaged_trunks()
True
>>> trunk_path("tactile-v1").name
'tactile-v1.pt'
>>> str(trunk_path("lab/trunk.pt"))
'lab/trunk.pt'
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["TRUNK_DIR", "is_packaged_trunk", "packaged_trunks", "prior_path", "trunk_path"]

TRUNK_DIR = Path(__file__).resolve().parent
"""The folder of the packaged trunk files."""


def packaged_trunks() -> tuple[str, ...]:
    """Names of the packaged trunks (the ``.pt`` files of :data:`TRUNK_DIR`)."""
    return tuple(sorted(p.stem for p in TRUNK_DIR.glob("*.pt")))


def is_packaged_trunk(weights: str | Path) -> bool:
    """Whether ``weights`` names a packaged trunk rather than a file path."""
    text = str(weights)
    return "/" not in text and "\\" not in text and text in packaged_trunks()


def trunk_path(weights: str | Path) -> Path:
    """The file of ``weights``: a packaged trunk's if it is one's name, else the path itself."""
    return TRUNK_DIR / f"{weights}.pt" if is_packaged_trunk(weights) else Path(weights)


def prior_path(weights: str | Path) -> Path:
    """The fabric prior of a trunk (``model: plda``, :mod:`robot.model.plda`):
    ``<trunk>.prior.npz`` beside the trunk's file.

    >>> prior_path("tactile-v1").name, str(prior_path("lab/trunk.pt"))
    ('tactile-v1.prior.npz', 'lab/trunk.prior.npz')
    """
    return trunk_path(weights).with_suffix(".prior.npz")
