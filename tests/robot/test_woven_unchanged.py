"""The woven fabrics F01–F25 are frozen: the study's default 8 and every figure depend on them.

The hashes below were computed on main *before* the fabric families were added
(issue 11), so a change to the woven model, its defaults or the catalogue
loader that moves a single byte of a woven height map, or any woven fabric's
cache key, fails here. If the change is intended, bump
``robot.sensors.synthetic.RENDERER_VERSION`` and recompute them.
"""

from __future__ import annotations

import hashlib

import pytest

from robot.fabrics.catalogue import load_catalogue, swatch

pytestmark = pytest.mark.recorded  # compared with numbers stored on one machine

# sha256(swatch(cat[f]).tobytes())[:16] at the packaged SWATCH_PX, one per weave kind
HEIGHT_MAP_SHA256 = {
    "F01": "f41a368cdcc31f15",  # 3/1 twill
    "F04": "69b05e06af6aac50",  # broken twill, hairy
    "F09": "5405bd02939f025a",  # herringbone
    "F15": "ea5ce0c449ed82da",  # basket
    "F16": "104a73e542170d4c",  # oxford
    "F18": "46527284565f4c68",  # weft-faced satin
}

# FabricParams.param_hash: part of every cached touch's key
PARAM_HASH = {
    "F01": "83567c76b06dd5e3", "F02": "018346daf5384d9a", "F03": "3eaed444849a5eff",
    "F04": "ad923784288f91cb", "F05": "137f556708ff014b", "F06": "b86bdef9ca77cb82",
    "F07": "fe7ab0d3f55928bd", "F08": "6ffe9b2ef7fae3f9", "F09": "ce3cda81356f4c5c",
    "F10": "0b456a7c6f9120b0", "F11": "c06ecdb872c78b36", "F12": "bb2bf059dfe786ef",
    "F13": "d21227aa7b4198b3", "F14": "8b92a2cfc3b0bfa1", "F15": "8b9602c285766456",
    "F16": "1c02d88fa97e8f92", "F17": "7c875277fd2f7114", "F18": "b6be494b0029603b",
    "F19": "4c9e82b6d072a710", "F20": "c06fcd4a8f7dc7c2", "F21": "ec9ee126fdbb74f1",
    "F22": "162f54a1b1fb58ef", "F23": "e288412a6d62f9a4", "F24": "74910de4900516b6",
    "F25": "b0d52a99e57dd9a0",
}


def test_woven_cache_keys_are_unchanged():
    cat = load_catalogue()
    assert {f: cat[f].param_hash for f in PARAM_HASH} == PARAM_HASH


@pytest.mark.parametrize("fabric", sorted(HEIGHT_MAP_SHA256))
def test_woven_height_maps_are_byte_identical(fabric):
    h = swatch(load_catalogue()[fabric])
    assert hashlib.sha256(h.tobytes()).hexdigest()[:16] == HEIGHT_MAP_SHA256[fabric]
