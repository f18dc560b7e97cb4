"""A set of rendered touches of many fabrics, for pretraining and probing a trunk.

A :class:`TouchSet` holds ``n`` touches as the learner sees them before its
rotate-then-crop (the 240 × 320 image box-filtered 2× to 120 × 160, which is what
:func:`robot.model.learner.rotated_crops` does first at the default input size), each
with its fabric and the fabric's family (:data:`robot.fabrics.catalogue.FAMILIES`), plus the
sensor's no-contact frame (for background subtraction).

:func:`synthetic_touchset` renders one from a catalogue (e.g.
:func:`robot.fabrics.sampler.random_catalogue`) through the synthetic sensor, fabric
by fabric (so a fabric's height map is built once), with random yaw, offset and
depth; :func:`replay_touchset` reads a lab's recordings (a replay folder, read
by :class:`~robot.sensors.replay.ReplaySensor`). Both are pure functions of their arguments and
seed.

Examples
--------
>>> from robot.fabrics.sampler import random_catalogue
>>> cat = random_catalogue(["felt"], per_structure=2, seed=0)
>>> ts = synthetic_touchset(cat, touches_per_fabric=2, seed=0)  # doctest: +SKIP
>>> ts.images.shape, ts.families  # doctest: +SKIP
((4, 120, 160, 3), ('nonwoven', 'nonwoven', 'nonwoven', 'nonwoven'))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robot.fabrics.catalogue import Catalogue, fabric_family
from robot.sensors.interface import PoseLimits, sample_pose

__all__ = ["POOL", "TouchSet", "pooled", "replay_touchset", "synthetic_touchset"]

POOL = 2
"""Box-filter factor applied to every stored image (240 × 320 → 120 × 160)."""


def pooled(image: np.ndarray) -> np.ndarray:
    """``uint8 [240, 320, 3]`` → ``float32 [120, 160, 3]``: the mean of each 2 × 2 block."""
    h, w, c = image.shape
    return image.reshape(h // POOL, POOL, w // POOL, POOL, c).mean(axis=(1, 3),
                                                                    dtype=np.float32)


@dataclass(frozen=True)
class TouchSet:
    """Touches of several fabrics.

    Attributes
    ----------
    images
        ``float32 [n, 120, 160, 3]`` in grey levels (0-255), 2 × 2 box-filtered.
    fabrics
        The fabric of each touch.
    families
        The family of each touch's fabric (``woven``, ``knit``, ``pile``, ...).
    background
        The no-contact frame, pooled the same way (``float32 [120, 160, 3]``).
    """

    images: np.ndarray
    fabrics: tuple[str, ...]
    families: tuple[str, ...]
    background: np.ndarray

    def __len__(self) -> int:
        return len(self.fabrics)

    def subset(self, keep: np.ndarray | Sequence[bool]) -> TouchSet:
        """The touches where ``keep`` is true."""
        keep = np.asarray(keep, dtype=bool)  # names stay Python str (they go into model cards)
        return TouchSet(self.images[keep], tuple(np.asarray(self.fabrics)[keep].tolist()),
                        tuple(np.asarray(self.families)[keep].tolist()), self.background)

    def labels(self) -> tuple[np.ndarray, tuple[str, ...]]:
        """Integer fabric labels and the fabric names they index (sorted)."""
        names = tuple(sorted(set(self.fabrics)))
        index = {name: i for i, name in enumerate(names)}
        return np.array([index[f] for f in self.fabrics], dtype=np.int64), names

    def save(self, path: str | Path) -> None:
        np.savez(path, images=self.images.astype(np.float16), fabrics=np.array(self.fabrics),
                 families=np.array(self.families), background=self.background)

    @classmethod
    def load(cls, path: str | Path) -> TouchSet:
        with np.load(path) as data:
            return cls(data["images"].astype(np.float32), tuple(data["fabrics"].tolist()),
                       tuple(data["families"].tolist()), data["background"].astype(np.float32))


def synthetic_touchset(catalogue: Catalogue, touches_per_fabric: int, seed: int, *,
                       limits: PoseLimits | None = None,
                       cache_dir: str | Path | None = None) -> TouchSet:
    """Render ``touches_per_fabric`` random touches of every fabric of ``catalogue``.

    Poses are drawn as a trial draws them (:func:`robot.sensors.interface.sample_pose`), from a
    generator seeded by ``(seed, fabric index)``: a fabric's touches do not depend on
    the other fabrics of the catalogue.
    """
    from robot.sensors.synthetic import SyntheticSensor, no_contact_image

    sensor = SyntheticSensor(catalogue, cache_dir=cache_dir)
    images, fabrics, families = [], [], []
    for i, fabric in enumerate(catalogue):
        rng = np.random.default_rng([int(seed), i, 0x70E7])
        poses = [sample_pose(rng, limits) for _ in range(touches_per_fabric)]
        for reading in sensor.touch_many([(fabric, pose) for pose in poses]):
            images.append(pooled(reading.image))
        family = fabric_family(catalogue[fabric])
        fabrics += [fabric] * touches_per_fabric
        families += [family] * touches_per_fabric
    return TouchSet(np.stack(images), tuple(fabrics), tuple(families),
                    pooled(no_contact_image(catalogue.render)))


def replay_touchset(folder: str | Path, *, pattern: str | None = None, resize: bool = False,
                    family: str = "lab", background: str | Path | None = None) -> TouchSet:
    """A lab's recordings, read as the replay sensor reads them (same layout and checks).

    The no-contact frame is ``background`` (an image file) if given, else the
    per-pixel median of all touches (the gel's unpressed shading dominates it).
    """
    from robot.sensors.replay import DEFAULT_PATTERN, ReplaySensor

    sensor = ReplaySensor(folder, pattern=pattern or DEFAULT_PATTERN, resize=resize)
    images, fabrics = [], []
    for fabric in sensor.fabrics:
        for path in sensor.samples(fabric):
            images.append(pooled(sensor.load(path)))
            fabrics.append(fabric)
    stack = np.stack(images)
    if background is not None:
        frame = pooled(sensor.load(Path(background)))
    else:
        frame = np.median(stack, axis=0).astype(np.float32)
    return TouchSet(stack, tuple(fabrics), (family,) * len(fabrics), frame)
