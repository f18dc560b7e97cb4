"""Random fabrics of every family: valid, seeded, within the documented textile ranges."""

from __future__ import annotations

import numpy as np
import pytest

from robot.fabrics.catalogue import STRUCTURES, FabricParams, swatch
from robot.fabrics.sampler import SAMPLED_STRUCTURES, random_catalogue, random_fabric


def test_every_structure_can_be_drawn():
    assert set(SAMPLED_STRUCTURES) == set(STRUCTURES)


@pytest.mark.parametrize("structure", SAMPLED_STRUCTURES)
def test_draws_are_valid_and_build(structure):
    rng = np.random.default_rng(3)
    fabrics = [random_fabric(structure, rng, fabric_id=f"R{i}") for i in range(8)]
    model = STRUCTURES[structure][0]
    assert all(type(f) is model for f in fabrics)
    assert len({f.param_hash for f in fabrics}) == 8
    h = swatch(fabrics[0], size_px=128)
    assert np.isfinite(h).all() and h.std() > 0


def test_knits_follow_munden():
    """courses / wales in [1.2, 1.45]; k_c = courses_per_cm * loop_length_cm in [4.5, 5.5]."""
    rng = np.random.default_rng(0)
    for _ in range(40):
        f = random_fabric("jersey", rng)
        assert 1.2 <= f.courses_per_cm / f.wales_per_cm <= 1.45
        assert 4.5 <= f.courses_per_cm * f.loop_length_mm / 10 <= 5.5
        assert 8 <= f.wales_per_cm <= 18


def test_woven_cover_stays_below_one():
    rng = np.random.default_rng(1)
    for _ in range(40):
        f = random_fabric("woven", rng)
        assert isinstance(f, FabricParams)
        assert 0.55 <= f.warp_diameter_mm * f.ends_per_cm / 10 <= 0.95
        assert 0.55 <= f.weft_diameter_mm * f.picks_per_cm / 10 <= 0.95


def test_random_catalogue_is_seeded_and_per_structure():
    a = random_catalogue(["jersey", "felt"], per_structure=4, seed=7)
    b = random_catalogue(["felt"], per_structure=4, seed=7)
    assert list(a) == [f"jersey{i:04d}" for i in range(4)] + [f"felt{i:04d}" for i in range(4)]
    assert [b[k].param_hash for k in b] == [a[k].param_hash for k in a if k.startswith("felt")]
    c = random_catalogue(["felt"], per_structure=4, seed=8)
    assert {c[k].param_hash for k in c}.isdisjoint(b[k].param_hash for k in b)


def test_unknown_structure_is_refused():
    with pytest.raises(ValueError, match="unknown structure 'velour'"):
        random_fabric("velour", np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown structure 'velour'"):
        random_catalogue(["velour"], 1, 0)
