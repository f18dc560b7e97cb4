"""A synthetic replay data set: written whole, readable by the replay sensor, never half."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robot.fabrics.sampler import random_catalogue
from robot.sensors.interface import TouchPose
from robot.sensors.replay import ReplaySensor
from robot.sensors.replay_export import write_synthetic_dataset

pytestmark = pytest.mark.sim


def test_a_synthetic_data_set_replays_like_a_recorded_one(tmp_path):
    catalogue = random_catalogue(["felt", "jersey"], 2, seed=5)
    folder = write_synthetic_dataset(catalogue, tmp_path / "set", touches_per_fabric=3, seed=5)
    sensor = ReplaySensor(folder)
    sensor.verify()
    assert sensor.fabrics == tuple(sorted(catalogue))
    assert all(len(sensor.samples(f)) == 3 for f in sensor.fabrics)
    frame = sensor.no_contact_frame()
    assert frame is not None and frame.shape == (240, 320, 3)
    card = json.loads((folder / "dataset.json").read_text())
    assert card["families"] == {"felt0000": "nonwoven", "felt0001": "nonwoven",
                                "jersey0000": "knit", "jersey0001": "knit"}
    # three touches of one fabric are three different poses, not one image thrice
    sensor.reset(seed=0)
    images = [sensor.touch("felt0000", TouchPose()).image for _ in range(3)]
    assert not np.array_equal(images[0], images[1])
    assert not np.array_equal(images[1], images[2])
    assert not (tmp_path / "set.partial").exists()


def test_an_existing_folder_is_refused_and_kept(tmp_path):
    (tmp_path / "set").mkdir()
    (tmp_path / "set" / "mine.txt").write_text("lab data")
    with pytest.raises(FileExistsError, match="set: exists"):
        write_synthetic_dataset(random_catalogue(["felt"], 1, seed=0), tmp_path / "set",
                                touches_per_fabric=2, seed=0)
    assert (tmp_path / "set" / "mine.txt").read_text() == "lab data"


def test_without_background_png_the_replay_frame_is_estimated_from_the_touches(tmp_path):
    # The estimate (per-pixel median of the data set's touches) must be far closer to the
    # true no-contact frame than the touches themselves are: it is what a background-
    # subtracting trunk subtracts when a lab did not record background.png.
    catalogue = random_catalogue(["felt", "jersey", "velvet"], 2, seed=3)
    folder = write_synthetic_dataset(catalogue, tmp_path / "set", touches_per_fabric=4, seed=3)
    truth = ReplaySensor(folder).no_contact_frame().astype(float)
    touches = np.stack([ReplaySensor(folder).load(p) for p in sorted(folder.glob("*/*.png"))])
    (folder / "background.png").unlink()
    estimate = ReplaySensor(folder).no_contact_frame().astype(float)
    touch_error = np.abs(touches - truth).mean()
    assert np.abs(estimate - truth).mean() < 0.5 * touch_error
