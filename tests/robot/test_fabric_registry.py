"""The registry of fabric structures: behaviour unchanged, and a family added from one file.

The digests below were computed on main *before* the structures moved into a
registry (issue 22, with the same code as the tests below), so a move that changes one
random draw of :func:`robot.fabrics.sampler.random_catalogue` or one byte of a
packaged fabric's height map fails here.
"""

from __future__ import annotations

import hashlib

import pytest

from robot.fabrics.catalogue import load_catalogue, swatch
from robot.fabrics.sampler import SAMPLED_STRUCTURES, random_catalogue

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


def test_random_catalogue_is_unchanged():
    # the order of the structures, hence each one's random stream, is today's
    assert SAMPLED_STRUCTURES == ("woven", "jersey", "rib", "interlock", "velvet", "corduroy",
                                  "terry", "felt", "leno")
    assert _random_digest() == RANDOM_CATALOGUE_SHA256


def test_first_fabric_of_each_structure_is_the_recorded_one():
    firsts: dict[tuple[str, str], str] = {}
    for name in ("wovens", "families"):
        cat = load_catalogue(name)
        for fabric in cat:
            firsts.setdefault((name, getattr(cat[fabric], "structure", "woven")), fabric)
    assert firsts == FIRST_OF_STRUCTURE


@pytest.mark.slow
@pytest.mark.parametrize(("catalogue", "fabric"),
                         [(name, fabric) for (name, _), fabric in FIRST_OF_STRUCTURE.items()])
def test_packaged_height_maps_are_unchanged(catalogue, fabric):
    h = swatch(load_catalogue(catalogue)[fabric])
    assert hashlib.sha256(h.tobytes()).hexdigest() == SWATCH_SHA256[fabric]
