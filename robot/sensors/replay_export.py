"""Write synthetic touches as a replay data set: a stand-in for a lab's recordings.

:func:`write_synthetic_dataset` renders ``touches_per_fabric`` touches of every
fabric of a catalogue at random poses (yaw, offset, depth drawn as a trial draws
them) and writes them in the replay sensor's default layout,
``<folder>/<fabric>/<index>.png``, with the no-contact frame as
``background.png`` and a ``dataset.json`` saying what was rendered. Read back
with :class:`~robot.sensors.replay.ReplaySensor` (``tart robot dataset`` checks it), a
run on it goes through exactly the code path of a recorded data set: the
leave-one-family-out benchmark evaluates that way.

The folder is written under a temporary name and renamed when complete, so an
interrupted run never leaves a half data set under the final name.

Examples
--------
>>> from robot.fabrics.sampler import random_catalogue
>>> folder = write_synthetic_dataset(random_catalogue(["felt"], 4, seed=2),
...                                  "felt-set", touches_per_fabric=20, seed=2)  # doctest: +SKIP
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
from PIL import Image

from robot.fabrics.catalogue import Catalogue, fabric_family
from robot.sensors.interface import PoseLimits, sample_pose

__all__ = ["write_synthetic_dataset"]


def write_synthetic_dataset(catalogue: Catalogue, folder: str | Path, *,
                            touches_per_fabric: int, seed: int,
                            limits: PoseLimits | None = None,
                            cache_dir: str | Path | None = None) -> Path:
    """Render and write a replay data set of every fabric of ``catalogue``.

    Parameters
    ----------
    catalogue
        The fabrics (their ids become the data set's fabric folders).
    folder
        The data set's folder; it must not exist yet.
    touches_per_fabric
        Touches rendered per fabric (a trial draws without replacement, so at
        least the most touches one fabric can get in a trial).
    seed
        Seeds the poses: fabric ``i``'s touches depend only on ``(seed, i)``.
    limits
        Pose ranges (:class:`~robot.sensors.interface.PoseLimits`; the trial's defaults if
        ``None``).
    cache_dir
        The synthetic sensor's touch cache.

    Returns
    -------
    Path
        ``folder``.
    """
    from robot.sensors.synthetic import SyntheticSensor, no_contact_image

    folder = Path(folder)
    if folder.exists():
        raise FileExistsError(f"{folder}: exists; remove it or choose another folder")
    partial = folder.with_name(folder.name + ".partial")
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    sensor = SyntheticSensor(catalogue, cache_dir=cache_dir)
    families = {}
    for i, fabric in enumerate(catalogue):
        rng = np.random.default_rng([int(seed), i, 0xDA7A])
        poses = [sample_pose(rng, limits) for _ in range(touches_per_fabric)]
        (partial / fabric).mkdir()
        for k, reading in enumerate(sensor.touch_many([(fabric, p) for p in poses])):
            Image.fromarray(reading.image).save(partial / fabric / f"{k:03d}.png")
        families[fabric] = fabric_family(catalogue[fabric])
    Image.fromarray(no_contact_image(catalogue.render)).save(partial / "background.png")
    card = {"source": "tart synthetic sensor", "catalogue": catalogue.name, "seed": int(seed),
            "touches_per_fabric": int(touches_per_fabric), "families": families}
    (partial / "dataset.json").write_text(json.dumps(card, indent=2) + "\n", encoding="utf-8")
    os.replace(partial, folder)
    return folder
