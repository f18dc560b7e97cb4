"""The fabric catalogue, the weaves and the height maps."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from robot.core.errors import CatalogueError
from robot.fabrics.catalogue import (
    MM_PER_PX,
    WEAVES,
    FabricParams,
    default_catalogue_path,
    load_catalogue,
    swatch,
    weave_repeat,
)


def test_default_catalogue_has_25_distinct_fabrics():
    cat = load_catalogue()
    assert len(cat) == 25
    assert list(cat) == [f"F{i:02d}" for i in range(1, 26)]
    assert all(re.fullmatch(r"[A-Za-z0-9]+", f) for f in cat)
    hashes = {cat[f].param_hash for f in cat}
    assert len(hashes) == 25, "two fabrics have identical parameters"
    assert {cat[f].weave for f in cat} >= {"plain", "twill-3/1", "twill-2/1", "satin-5",
                                             "basket-2/2", "broken-twill"}


def test_like_copies_the_base_and_overrides():
    cat = load_catalogue()
    f01, f03 = cat["F01"], cat["F03"]
    # F03 is written "like: F01" with only direction and seed changed
    assert f03.direction == "S" and f01.direction == "Z"
    differing = {k for k, v in f03.physical().items() if f01.physical()[k] != v}
    assert differing == {"direction", "seed"}


def test_param_hash_follows_physical_parameters_only():
    a = FabricParams(id="A1", name="one")
    assert FabricParams(id="B2", name="two").param_hash == a.param_hash
    assert FabricParams(id="A1", ends_per_cm=25.0).param_hash != a.param_hash
    assert FabricParams(id="A1", seed=1).param_hash != a.param_hash


def _repeat(weave, **kw):
    return weave_repeat(FabricParams(id="x", weave=weave, **kw)).astype(int)


def test_plain_weave_is_a_checkerboard():
    np.testing.assert_array_equal(_repeat("plain"), [[1, 0], [0, 1]])


@pytest.mark.parametrize("weave, over, n", [("twill-2/1", 2, 3), ("twill-3/1", 3, 4),
                                            ("twill-2/2", 2, 4)])
def test_twill_floats_and_diagonal(weave, over, n):
    w = _repeat(weave)
    assert w.shape == (n, n)
    assert (w.sum(axis=1) == over).all() and (w.sum(axis=0) == over).all()
    # each pick is the previous one shifted by one end: the twill line
    for i in range(1, n):
        np.testing.assert_array_equal(w[i], np.roll(w[i - 1], 1))


def test_s_twill_is_the_mirror_of_z_twill():
    np.testing.assert_array_equal(_repeat("twill-3/1", direction="S"),
                                  _repeat("twill-3/1")[:, ::-1])


def test_satin_interlacings_never_touch():
    w = _repeat("satin-5")
    assert (w.sum(axis=1) == 4).all() and (w.sum(axis=0) == 4).all()
    downs = np.argwhere(w == 0)
    # in a 5-end satin with move 2 no two interlacings are adjacent (also diagonally)
    for (r1, c1) in downs:
        for (r2, c2) in downs:
            if (r1, c1) != (r2, c2) and abs(r1 - r2) in (1, 4):
                assert min(abs(c1 - c2), 5 - abs(c1 - c2)) > 1


def test_weft_face_inverts_the_weave():
    np.testing.assert_array_equal(_repeat("satin-5", face="weft"), 1 - _repeat("satin-5"))


def test_basket_and_oxford_pair_their_threads():
    np.testing.assert_array_equal(_repeat("basket-2/2"),
                                  [[1, 1, 0, 0], [1, 1, 0, 0], [0, 0, 1, 1], [0, 0, 1, 1]])
    np.testing.assert_array_equal(_repeat("oxford"), [[1, 1, 0, 0], [0, 0, 1, 1]])


def test_every_weave_builds_a_swatch():
    for weave in WEAVES:
        h = swatch(FabricParams(id="x", weave=weave), size_px=96)
        assert h.shape == (96, 96) and np.isfinite(h).all() and h.std() > 0


@pytest.mark.parametrize("ends_per_cm", [16.0, 28.0])
def test_swatch_yarn_spacing_matches_the_thread_count(ends_per_cm):
    """The dominant period across the warp equals 10 / ends_per_cm mm (by hand)."""
    params = FabricParams(id="x", weave="plain", ends_per_cm=ends_per_cm, picks_per_cm=60,
                          warp_diameter_mm=10 / ends_per_cm * 0.9, weft_diameter_mm=0.1,
                          spacing_jitter=0.0, hairiness_mm=0.0, waviness_mm=0.0,
                          slub_amplitude=0.0, twist_depth=0.0)
    h = swatch(params, size_px=512)
    profile = h.mean(axis=0) - h.mean()
    power = np.abs(np.fft.rfft(profile)) ** 2
    freqs = np.fft.rfftfreq(len(profile), d=MM_PER_PX)  # cycles per mm
    peak = freqs[1 + np.argmax(power[1:])]
    assert peak == pytest.approx(ends_per_cm / 10.0, rel=0.03)


def test_swatch_is_deterministic_and_seeded():
    a = FabricParams(id="x", weave="twill-3/1", seed=4)
    np.testing.assert_array_equal(swatch(a, size_px=64), swatch(a.model_copy(), size_px=64))
    b = FabricParams(id="x", weave="twill-3/1", seed=5)
    assert not np.array_equal(swatch(a, size_px=64), swatch(b, size_px=64))


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cat.yaml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD = """kind: fabric-catalogue
fabrics:
  - id: A1
    weave: plain
  - id: B2
    like: A1
    ends_per_cm: 30
"""


def test_small_catalogue_loads(tmp_path):
    cat = load_catalogue(_write(tmp_path, GOOD))
    assert list(cat) == ["A1", "B2"]
    assert cat["B2"].weave == "plain" and cat["B2"].ends_per_cm == 30


@pytest.mark.parametrize("text, expected", [
    (GOOD.replace("    ends_per_cm: 30", "    ends_per_cm: -3"),
     r"cat\.yaml: line 5: fabrics\[1\] \(B2\): ends_per_cm: Input should be greater than 2"),
    (GOOD.replace("    weave: plain", "    weave: velvet"),
     r"line 3: fabrics\[0\] \(A1\): weave: Input should be"),
    (GOOD.replace("    weave: plain", "    colour: blue"),
     r"line 3: fabrics\[0\] \(A1\): colour: unknown key"),
    (GOOD.replace("id: B2", "id: A1"), r"line 5: fabrics\[1\] \(A1\): duplicate fabric id"),
    (GOOD.replace("like: A1", "like: Z9"), r"like: 'Z9' is not a fabric defined above"),
    (GOOD.replace("id: B2", "id: B-2"), r"id: Value error, fabric id 'B-2' must be letters"),
    (GOOD.replace("kind: fabric-catalogue", "kind: fabric-catalogue\nrender: {noise_sd: -1}"),
     r"cat\.yaml: line 2: render\.noise_sd"),
    ("kind: fabric-catalogue\nfabrics: [\n", r"cat\.yaml: line \d+: not valid YAML"),
    (GOOD.replace("fabrics:", "defaults: {thickness: 2}\nfabrics:"),
     r"cat\.yaml: line 2: defaults: Value error, not fabric parameters: thickness"),
])
def test_bad_catalogue_names_file_line_and_field(tmp_path, text, expected):
    with pytest.raises(CatalogueError, match=expected):
        load_catalogue(_write(tmp_path, text))


def test_missing_catalogue_is_a_catalogue_error(tmp_path):
    with pytest.raises(CatalogueError, match="no such protocol file"):
        load_catalogue(tmp_path / "none.yaml")


def test_packaged_catalogue_path_exists():
    assert default_catalogue_path().is_file()
