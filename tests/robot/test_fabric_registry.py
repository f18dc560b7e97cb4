"""The registry of fabric structures: behaviour unchanged, and a family added from one file.

The digests below were computed on main *before* the structures moved into a
registry (issue 22, with the same code as the tests below), so a move that changes one
random draw of :func:`robot.fabrics.sampler.random_catalogue` or one byte of a
packaged fabric's height map fails here.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any, Literal

import numpy as np
import pytest
from pydantic import Field

from robot.core.errors import CatalogueError
from robot.fabrics.catalogue import FAMILIES, STRUCTURES, fabric_family, load_catalogue, swatch
from robot.fabrics.sampler import SAMPLED_STRUCTURES, random_catalogue
from robot.fabrics.structures import (
    get_structure,
    register_structure,
    structure_of,
    uniform,
    unregister_structure,
)
from robot.fabrics.textile import MM_PER_PX, FamilyParams
from robot.fabrics.woven import FabricParams, woven_height

# sha256 of the params JSON (one ``model_dump_json`` per line, catalogue order) of
# random_catalogue(SAMPLED_STRUCTURES, 3, seed=5)
RANDOM_CATALOGUE_SHA256 = "126750b8fd68a71408bc491185d0ed4eba1fff30355a33564a62bc25e4535c84"

# sha256(swatch(fabric).tobytes()) at the packaged SWATCH_PX (640) of the first fabric
# of each structure in the packaged catalogues
FIRST_OF_STRUCTURE = {
    ("wovens", "woven"): "F01", ("families", "jersey"): "K01", ("families", "rib"): "K04",
    ("families", "interlock"): "K06", ("families", "velvet"): "P01",
    ("families", "corduroy"): "P04", ("families", "terry"): "P07", ("families", "felt"): "N01",
    ("families", "leno"): "L01",
}
SWATCH_SHA256 = {
    "F01": "f41a368cdcc31f15f17e837a5678b2e78c0df4faf844ee7e44d6c32d30c375c6",
    "K01": "5ff0e9f92166a9a2e4b15fc132aba50282cb5a6fe9ed8cbfc5d4bdeb429dea72",
    "K04": "84703fb07b4e18b8991e099d48a0ef464f5f7db66ced1683321ede1516e26bf9",
    "K06": "ea560f6c5f5a362de091c3d4dfa573ced90ac1c049f6811f158b05e6a7082ca8",
    "P01": "db8ec87c5ed3406c3afcff7ea02a3f4fd64b9628cf4e404d04cfbeaed58c7734",
    "P04": "b5b5542f9b1f1a6e449006c86991911c9175f397d4724efbbf7f0623e557b640",
    "P07": "9d85782b82adb370372c87cd5d308f790d01e62e1113be3f5784c6bdcbac836c",
    "N01": "19981bf8528d96341c3a2db535ff1208fced30bb950aa5f97b6c5f2c375d51d9",
    "L01": "bd8d5d641d7948ff92dfa278362ad0a912cc356822968176286f184996aa6391",
}


def _random_digest() -> str:
    cat = random_catalogue(SAMPLED_STRUCTURES, 3, seed=5)
    text = "\n".join(cat[k].model_dump_json() for k in cat)
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.recorded
def test_random_catalogue_is_unchanged():
    # the order of the structures, hence each one's random stream, is today's
    assert tuple(SAMPLED_STRUCTURES) == ("woven", "jersey", "rib", "interlock", "velvet",
                                         "corduroy", "terry", "felt", "leno")
    assert _random_digest() == RANDOM_CATALOGUE_SHA256


@pytest.mark.recorded
def test_first_fabric_of_each_structure_is_the_recorded_one():
    firsts: dict[tuple[str, str], str] = {}
    for name in ("wovens", "families"):
        cat = load_catalogue(name)
        for fabric in cat:
            firsts.setdefault((name, getattr(cat[fabric], "structure", "woven")), fabric)
    assert firsts == FIRST_OF_STRUCTURE


@pytest.mark.slow
@pytest.mark.recorded
@pytest.mark.parametrize(("catalogue", "fabric"),
                         [(name, fabric) for (name, _), fabric in FIRST_OF_STRUCTURE.items()])
def test_packaged_height_maps_are_unchanged(catalogue, fabric):
    h = swatch(load_catalogue(catalogue)[fabric])
    assert hashlib.sha256(h.tobytes()).hexdigest() == SWATCH_SHA256[fabric]


def test_built_in_structures_keep_their_streams_and_families():
    assert {name: (get_structure(name).stream, get_structure(name).family)
            for name in STRUCTURES} == {
        "woven": (0, "woven"), "jersey": (1, "knit"), "rib": (2, "knit"),
        "interlock": (3, "knit"), "velvet": (4, "pile"), "corduroy": (5, "pile"),
        "terry": (6, "pile"), "felt": (7, "nonwoven"), "leno": (8, "mesh")}
    assert dict(FAMILIES) == {"woven": ("woven",), "knit": ("jersey", "rib", "interlock"),
                              "pile": ("velvet", "corduroy", "terry"),
                              "nonwoven": ("felt",), "mesh": ("leno",)}
    assert STRUCTURES["woven"] == (FabricParams, woven_height)
    assert structure_of(FabricParams(id="x")).name == "woven"


# --------------------------------------------------------------------------- a toy family


class ToyParams(FamilyParams):
    """Straight ridges along y: ``h(x) = ridge_height_mm cos(2 pi x ridges_per_cm / 10)``."""

    structure: Literal["toy"] = "toy"
    ridges_per_cm: float = Field(4.0, gt=0.5, le=20.0)
    ridge_height_mm: float = Field(0.2, gt=0.0, le=1.0)


def toy_height(params: ToyParams, size: int) -> np.ndarray:
    x_mm = np.arange(size) * MM_PER_PX
    row = params.ridge_height_mm * np.cos(2 * np.pi * x_mm * params.ridges_per_cm / 10.0)
    return np.broadcast_to(row[None, :], (size, size)).astype(np.float32)


def sample_toy(rng: np.random.Generator) -> dict[str, Any]:
    return {"ridges_per_cm": uniform(rng, 2.0, 6.0), "ridge_height_mm": uniform(rng, 0.1, 0.3)}


TOY_STREAM = 100


@contextmanager
def toy_family() -> Iterator[None]:
    """The toy structure registered for the ``with`` block only."""
    register_structure("toy", ToyParams, toy_height, family="toy", sample=sample_toy,
                       stream=TOY_STREAM)
    try:
        yield
    finally:
        unregister_structure("toy")


TOY_CATALOGUE = """\
kind: fabric-catalogue
name: toys
defaults: {hairiness_mm: 0.0, waviness_mm: 0.0}
fabrics:
  - id: T1
    structure: toy
    ridges_per_cm: 4.0
    ridge_height_mm: 0.25
  - id: T2
    like: T1
    ridges_per_cm: 5.0
  - id: W1
    weave: plain
"""


def test_a_toy_family_added_from_this_file_alone(tmp_path):
    path = tmp_path / "toys.yaml"
    path.write_text(TOY_CATALOGUE, encoding="utf-8")
    with toy_family():
        assert "toy" in STRUCTURES and "toy" in SAMPLED_STRUCTURES
        assert FAMILIES["toy"] == ("toy",)
        assert list(FAMILIES)[-1] == "toy"          # after the built-ins (stream 100 > 8)

        cat = load_catalogue(path)
        t1, t2 = cat["T1"], cat["T2"]
        assert isinstance(t1, ToyParams) and t1.structure == "toy"
        assert (t2.ridges_per_cm, t2.ridge_height_mm) == (5.0, 0.25)   # like: T1, one override
        assert t1.hairiness_mm == 0.0                                  # the catalogue's defaults
        assert isinstance(cat["W1"], FabricParams)                     # no structure: woven
        assert [fabric_family(cat[f]) for f in cat] == ["toy", "toy", "woven"]

        h = swatch(t1, size_px=64)
        assert h.shape == (64, 64) and h.dtype == np.float32 and not h.flags.writeable
        # column 5: x = 5 * 0.0634 = 0.317 mm; 0.25 cos(2 pi 0.317 * 4 / 10) = 0.25 cos(0.79671)
        # = 0.25 * 0.69906 = 0.17477; every row the same (ridges along y)
        assert h[0, 0] == pytest.approx(0.25)
        assert h[7, 5] == pytest.approx(0.25 * math.cos(2 * math.pi * 0.317 * 0.4), abs=1e-6)
        assert h[7, 5] == pytest.approx(0.17477, abs=1e-5)
        assert (h == h[0]).all()

        drawn = random_catalogue(["toy"], per_structure=3, seed=1)
        assert list(drawn) == ["toy0000", "toy0001", "toy0002"]
        assert all(isinstance(drawn[f], ToyParams) for f in drawn)
        assert all(2.0 <= drawn[f].ridges_per_cm <= 6.0 for f in drawn)
        # its own stream: default_rng([seed, 100]) draws the ridges first
        first = np.random.default_rng([1, TOY_STREAM]).uniform(2.0, 6.0)
        assert drawn["toy0000"].ridges_per_cm == first
        # and adding it changes no other structure's draws
        both = random_catalogue(["felt", "toy"], per_structure=2, seed=1)
        alone = random_catalogue(["felt"], per_structure=2, seed=1)
        assert [both[f].param_hash for f in alone] == [alone[f].param_hash for f in alone]
        assert swatch(drawn["toy0001"], size_px=32).std() > 0

    assert "toy" not in STRUCTURES and "toy" not in FAMILIES and "toy" not in SAMPLED_STRUCTURES
    with pytest.raises(CatalogueError, match=r"line 5: fabrics\[0\] \(T1\): structure: "
                                             r"unknown 'toy' \(known: woven, jersey"):
        load_catalogue(path)


@pytest.mark.sim
def test_the_synthetic_sensor_touches_a_toy(tmp_path):
    pytest.importorskip("taxim")
    pytest.importorskip("jax")
    from robot.sensors.interface import TouchPose
    from robot.sensors.synthetic import SyntheticSensor

    path = tmp_path / "toys.yaml"
    path.write_text(TOY_CATALOGUE, encoding="utf-8")
    with toy_family():
        sensor = SyntheticSensor(catalogue=load_catalogue(path), cache_dir=tmp_path / "cache")
        image = sensor.touch("T1", TouchPose(yaw_deg=0, x_mm=0, y_mm=0, depth_mm=0.5)).image
    assert image.shape == (240, 320, 3) and image.std() > 0


def test_the_registry_refuses_a_clash():
    with pytest.raises(ValueError, match="structure 'felt' is already registered "
                                         r"\(by robot.fabrics.nonwovens\)"):
        register_structure("felt", ToyParams, toy_height, family="toy", sample=sample_toy,
                           stream=TOY_STREAM)
    with pytest.raises(ValueError, match="stream 7 is already 'felt'"):
        register_structure("toy", ToyParams, toy_height, family="toy", sample=sample_toy,
                           stream=7)
    with pytest.raises(ValueError, match="FabricParams has no structure field and is "
                                         "already 'woven'"):
        register_structure("toy", FabricParams, woven_height, family="woven",
                           sample=sample_toy, stream=TOY_STREAM)
    with pytest.raises(ValueError, match="'Toy' must be lower-case"):
        register_structure("Toy", ToyParams, toy_height, family="toy", sample=sample_toy,
                           stream=TOY_STREAM)
    with pytest.raises(TypeError, match="params must be a FabricIdentity model"):
        register_structure("toy", dict, toy_height, family="toy",  # type: ignore[arg-type]
                           sample=sample_toy, stream=TOY_STREAM)
    with pytest.raises(KeyError, match="'toy' is not registered"):
        unregister_structure("toy")
    assert "toy" not in STRUCTURES
