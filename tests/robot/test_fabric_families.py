"""The fabric families beyond weaves: knits, piles, felt, leno; their catalogue and geometry.

Expected values are the families' defining geometry computed by hand from
their parameters at the GelSight Mini's scale (MM_PER_PX = 0.0634 mm/px),
e.g. a jersey's course spacing ``10 / courses_per_cm`` mm; the measured value
comes from an FFT (or a correlation) of the height map.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from robot.core.errors import CatalogueError
from robot.fabrics.catalogue import (
    MM_PER_PX,
    STRUCTURES,
    FabricParams,
    catalogue_path,
    load_catalogue,
    swatch,
)
from robot.fabrics.knits import InterlockParams, KnitParams, RibParams, leg_geometry
from robot.fabrics.nonwovens import FeltParams, LenoParams
from robot.fabrics.piles import CorduroyParams, TerryParams, VelvetParams
from robot.fabrics.textile import splat_segments

CLEAN = {"spacing_jitter": 0.0, "hairiness_mm": 0.0, "waviness_mm": 0.0}
"""No irregularity: the geometry alone."""

SIZE = 512
BIN = 1.0 / (SIZE * MM_PER_PX)   # FFT frequency resolution, cycles per mm


def dominant_frequency(profile: np.ndarray) -> float:
    """Frequency (cycles/mm) of the largest non-DC peak of a 1-D profile's power spectrum."""
    power = np.abs(np.fft.rfft(profile - profile.mean())) ** 2
    freqs = np.fft.rfftfreq(len(profile), d=MM_PER_PX)
    return float(freqs[1 + np.argmax(power[1:])])


def orientation_histogram(height: np.ndarray, bins: int = 8, low: float = 0.04,
                          high: float = 0.3) -> np.ndarray:
    """Mean radially-whitened spectral power per orientation bin over [0, π), mean 1.

    Each frequency's power is divided by the mean power at its radius, so every
    frequency of the annulus ``low < |f| < high`` (cycles/px) counts alike.
    """
    h = height.astype(np.float64) - height.mean()
    window = np.hanning(h.shape[0])[:, None] * np.hanning(h.shape[1])[None, :]
    power = np.abs(np.fft.fft2(h * window)) ** 2
    fy = np.fft.fftfreq(h.shape[0])[:, None]
    fx = np.fft.fftfreq(h.shape[1])[None, :]
    radius = np.hypot(fx, fy)
    ring = np.minimum((radius / (1.0 / h.shape[0])).astype(int), h.shape[0])
    radial_mean = np.bincount(ring.ravel(), power.ravel()) / np.maximum(
        np.bincount(ring.ravel()), 1)
    white = power / np.maximum(radial_mean[ring], 1e-300)
    theta = np.mod(np.arctan2(fy, fx), np.pi) * np.ones_like(radius)
    mask = (radius > low) & (radius < high)
    index = (theta[mask] / np.pi * bins).astype(int) % bins
    hist = np.bincount(index, weights=white[mask], minlength=bins) / np.bincount(
        index, minlength=bins)
    return hist / hist.mean()


# --------------------------------------------------------------------------- every family

EXAMPLES = {
    "jersey": KnitParams(id="x"),
    "rib": RibParams(id="x"),
    "interlock": InterlockParams(id="x"),
    "velvet": VelvetParams(id="x"),
    "corduroy": CorduroyParams(id="x"),
    "terry": TerryParams(id="x"),
    "felt": FeltParams(id="x", coverage=1.5),
    "leno": LenoParams(id="x"),
}


def test_the_registry_has_the_families_of_the_issue():
    assert set(STRUCTURES) == {"woven", *EXAMPLES}
    for structure, params in EXAMPLES.items():
        assert isinstance(params, STRUCTURES[structure][0])


@pytest.mark.parametrize("structure", sorted(EXAMPLES))
def test_each_family_builds_a_read_only_float32_height_map(structure):
    params = EXAMPLES[structure]
    h = swatch(params, size_px=160)
    assert h.shape == (160, 160) and h.dtype == np.float32
    assert np.isfinite(h).all() and h.std() > 0
    assert not h.flags.writeable
    # heights in mm at the Mini's scale: cloth relief is tenths of a mm to a few mm
    assert 0.02 < float(h.max() - h.min()) < 6.0
    # deterministic for the parameters, seeded
    np.testing.assert_array_equal(h, swatch(params.model_copy(), size_px=160))
    other = params.model_copy(update={"seed": params.seed + 1})
    assert not np.array_equal(h, swatch(other, size_px=160))


def test_family_hashes_follow_physical_parameters_and_structure():
    a = KnitParams(id="A1", name="one")
    assert KnitParams(id="B2", name="two").param_hash == a.param_hash
    assert KnitParams(id="A1", courses_per_cm=17).param_hash != a.param_hash
    # same numbers, another structure: another fabric
    assert InterlockParams(id="A1", dive=a.dive).param_hash != a.param_hash


# --------------------------------------------------------------------------- knits


@pytest.mark.parametrize("courses_per_cm", [14.0, 20.0])
def test_jersey_courses_repeat_at_courses_per_cm(courses_per_cm):
    """Every course is a row of identical Vs: the profile along the wales (y) repeats
    every 10 / courses_per_cm mm."""
    params = KnitParams(id="x", wales_per_cm=12, courses_per_cm=courses_per_cm,
                        yarn_diameter_mm=0.25, loop_length_mm=50 / courses_per_cm, **CLEAN)
    h = swatch(params, size_px=SIZE).astype(np.float64)
    assert abs(dominant_frequency(h.mean(axis=1)) - courses_per_cm / 10) <= BIN


def test_jersey_shows_two_legs_per_wale():
    """Across the wales (x) each V shows two legs, ``p_w/2`` apart: the profile's
    dominant frequency is 2 wales_per_cm / 10 cycles per mm."""
    params = KnitParams(id="x", wales_per_cm=12, courses_per_cm=16, loop_length_mm=3.0,
                        **CLEAN)
    h = swatch(params, size_px=SIZE).astype(np.float64)
    assert abs(dominant_frequency(h.mean(axis=0)) - 2 * 12 / 10) <= BIN


def test_leg_geometry_by_hand():
    # p_w = 10/14 mm; L = (2.7 - pi p_w / 2) / 2; du = p_w / 2 - 0.6 * 0.22
    pw = 10 / 14
    leg = (2.7 - math.pi * pw / 2) / 2
    du = pw / 2 - 0.132
    got = leg_geometry(KnitParams(id="x", wales_per_cm=14, courses_per_cm=19,
                                  yarn_diameter_mm=0.22, loop_length_mm=2.7))
    assert got == pytest.approx((leg, du, math.sqrt(leg ** 2 - du ** 2)))


@pytest.mark.parametrize("face, back", [(1, 1), (2, 2), (3, 1)])
def test_rib_repeats_every_face_plus_back_wales(face, back):
    params = RibParams(id="x", wales_per_cm=12, courses_per_cm=16, loop_length_mm=3.0,
                       face_wales=face, back_wales=back, rib_depth_mm=0.3, **CLEAN)
    h = swatch(params, size_px=SIZE).astype(np.float64)
    expected = 12 / 10 / (face + back)   # cycles per mm
    assert abs(dominant_frequency(h.mean(axis=0)) - expected) <= BIN


def _neighbour_wale_lag(params: KnitParams) -> float:
    """Lag (px, in [0, p_c)) that best aligns the profile along a wale with its right
    neighbour's, averaged over wale pairs (2m, 2m + 1)."""
    h = swatch(params, size_px=SIZE).astype(np.float64)
    pw = 10 / params.wales_per_cm / MM_PER_PX
    pc = 10 / params.courses_per_cm / MM_PER_PX
    lags = np.arange(0, int(np.ceil(pc)))
    score = np.zeros(len(lags))
    # with no jitter wale m's centre is at m p_w (robot.fabrics.textile.centres); wale index j = m
    # + 2
    for m in range(2, int(SIZE / pw) - 2, 2):
        a = h[:, round(m * pw)] - h[:, round(m * pw)].mean()
        b = h[:, round((m + 1) * pw)] - h[:, round((m + 1) * pw)].mean()
        score += [np.dot(a[: SIZE - 20], np.roll(b, -lag)[: SIZE - 20]) for lag in lags]
    return float(lags[int(np.argmax(score))])


def test_interlock_offsets_alternate_wales_by_half_a_course():
    """Interlock's second rib is knitted on the other feeder: wale j + 1's stitches sit
    half a course (p_c / 2) from wale j's; in jersey they are level."""
    kw = dict(wales_per_cm=12, courses_per_cm=16, loop_length_mm=3.0, **CLEAN)
    pc = 10 / 16 / MM_PER_PX   # 9.86 px
    assert _neighbour_wale_lag(KnitParams(id="x", **kw)) in (0.0, float(np.ceil(pc) - 1))
    assert abs(_neighbour_wale_lag(InterlockParams(id="x", **kw)) - pc / 2) <= 1.0


def test_interlock_is_smoother_than_jersey_of_the_same_gauge():
    kw = dict(wales_per_cm=16, courses_per_cm=22, yarn_diameter_mm=0.2, loop_length_mm=2.2,
              **CLEAN)
    jersey = swatch(KnitParams(id="x", **kw), size_px=256)
    interlock = swatch(InterlockParams(id="x", **kw), size_px=256)
    assert interlock.std() < jersey.std()


# --------------------------------------------------------------------------- piles


@pytest.mark.parametrize("wales_per_cm", [1.6, 4.3])
def test_corduroy_ribs_repeat_at_wales_per_cm(wales_per_cm):
    params = CorduroyParams(id="x", wales_per_cm=wales_per_cm, **CLEAN)
    h = swatch(params, size_px=SIZE).astype(np.float64)
    assert abs(dominant_frequency(h.mean(axis=0)) - wales_per_cm / 10) <= BIN
    # along the ribs (y) there is no repeat at the rib spacing: the ribs are straight
    along = h.mean(axis=1)
    assert along.std() < 0.05 * h.mean(axis=0).std()


def test_velvet_tips_stand_at_the_pile_height_and_lie_with_the_lay():
    """With level tips, the highest point is a tip's top: H cos(lean) + d / 2."""
    params = VelvetParams(id="x", pile_height_mm=1.2, lay_lean_deg=30, tuft_diameter_mm=0.3,
                          height_cv=0.0, **CLEAN)
    h = swatch(params, size_px=256)
    assert float(h.max()) == pytest.approx(1.2 * math.cos(math.radians(30)) + 0.15, abs=1e-4)
    # tufts lying along x are long along x: smaller height gradients along x than y
    along_x = swatch(params.model_copy(update={"lay_angle_deg": 0.0}), size_px=256)
    along_y = swatch(params.model_copy(update={"lay_angle_deg": 90.0}), size_px=256)
    gx = lambda a: float(np.mean(np.diff(a.astype(np.float64), axis=1) ** 2))  # noqa: E731
    gy = lambda a: float(np.mean(np.diff(a.astype(np.float64), axis=0) ** 2))  # noqa: E731
    assert gx(along_x) < 0.8 * gy(along_x)
    assert gy(along_y) < 0.8 * gx(along_y)


def test_terry_loop_crowns_stand_at_the_pile_height():
    params = TerryParams(id="x", pile_height_mm=2.0, yarn_diameter_mm=0.4, height_cv=0.0,
                         **CLEAN)
    h = swatch(params, size_px=256)
    assert float(h.max()) == pytest.approx(2.0 + 0.2, abs=1e-4)
    assert float(h.min()) == pytest.approx(0.0)   # the ground shows between loops


# --------------------------------------------------------------------------- felt, leno


@pytest.mark.parametrize("seed", [1, 2])
def test_felt_is_isotropic(seed):
    """A random fibre mat has no preferred direction: its whitened power spectrum is
    flat over orientation (8 bins of 22.5° within ±12 %; over seeds 0-5 the largest
    deviation seen was 8 %, sampling noise: the bins that deviate change with the
    seed), where a corduroy's and a jersey's are not."""
    felt = swatch(FeltParams(id="x", seed=seed), size_px=SIZE)
    hist = orientation_histogram(felt)
    assert hist.max() < 1.12 and hist.min() > 0.88
    for other in (CorduroyParams(id="x", seed=seed), KnitParams(id="x", seed=seed)):
        hist = orientation_histogram(swatch(other, size_px=SIZE))
        assert hist.max() > 1.3 and hist.min() < 0.8   # the same measure sees the structure


def _roughness(height: np.ndarray) -> float:
    """SD of the height map's detail finer than ~4 px (0.25 mm), mm."""
    h = height.astype(np.float64)
    return float((h - gaussian_filter(h, 4.0)).std())


def test_felt_is_smoother_than_knits_and_piles_and_its_loft_sets_how_smooth():
    """Fibres of 0.03 mm in a 0.12 mm surface layer, against yarns of 0.3 mm: the
    felt's fine relief is a fraction of a jersey's or a velvet's."""
    felt = _roughness(swatch(FeltParams(id="x"), size_px=256))
    assert felt < 0.5 * _roughness(swatch(KnitParams(id="x"), size_px=256))
    assert felt < 0.5 * _roughness(swatch(VelvetParams(id="x"), size_px=256))
    lofty = _roughness(swatch(FeltParams(id="x", loft_mm=0.3), size_px=256))
    pressed = _roughness(swatch(FeltParams(id="x", loft_mm=0.04), size_px=256))
    assert pressed < felt < lofty


def test_leno_pairs_and_picks_repeat_at_their_counts():
    params = LenoParams(id="x", pairs_per_cm=6, picks_per_cm=8, **CLEAN)
    h = swatch(params, size_px=SIZE).astype(np.float64)
    assert abs(dominant_frequency(h.mean(axis=0)) - 0.6) <= BIN
    assert abs(dominant_frequency(h.mean(axis=1)) - 0.8) <= BIN
    # open cells: part of the sample is the table beneath, 2 max(r) below the axes
    assert np.mean(h <= -0.32 + 1e-6) > 0.3


def test_splat_segments_is_a_cylinder_by_hand():
    """A segment along x at height z with radius r: surface z + sqrt(r² - δ²)."""
    r = 4 * MM_PER_PX
    h = np.full((21, 41), -1.0)
    splat_segments(h, np.array([5.0]), np.array([10.0]), np.array([0.2]),
                   np.array([35.0]), np.array([10.0]), np.array([0.2]), np.array([r]))
    for delta in range(4):
        assert h[10 + delta, 20] == pytest.approx(0.2 + math.sqrt(r ** 2 - (delta
                                                                        * MM_PER_PX) ** 2))
    assert h[15, 20] == -1.0 and h[10, 0] == -1.0
    # its end is a hemisphere: beyond x1 by 2 px, height z + sqrt(r^2 - (2 px)^2)
    assert h[10, 37] == pytest.approx(0.2 + math.sqrt(r ** 2 - (2 * MM_PER_PX) ** 2))


# --------------------------------------------------------------------------- catalogue


def test_packaged_families_catalogue():
    cat = load_catalogue("families")
    assert catalogue_path("families").is_file()
    assert len(cat) == 20 and len({cat[f].param_hash for f in cat}) == 20
    assert all(re.fullmatch(r"[KPNL]\d\d", f) for f in cat)   # no clash with F01-F25
    structures = {cat[f].structure for f in cat}
    assert structures == set(EXAMPLES)
    # `like:` keeps the base's structure and its parameters
    assert cat["K05"].structure == "rib" and (cat["K05"].face_wales, cat["K05"].back_wales) \
        == (2, 2) and cat["K05"].loop_length_mm == cat["K04"].loop_length_mm
    # the catalogue's defaults reach every family
    assert all(cat[f].hairiness_mm == 0.004 for f in cat if f != "N02")


def test_every_packaged_family_fabric_builds():
    cat = load_catalogue("families")
    for fabric in cat:
        h = swatch(cat[fabric], size_px=96)
        assert h.shape == (96, 96) and np.isfinite(h).all() and h.std() > 0, fabric


def test_the_woven_catalogue_is_still_the_default():
    assert list(load_catalogue()) == [f"F{i:02d}" for i in range(1, 26)]
    assert list(load_catalogue("wovens")) == list(load_catalogue())


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cat.yaml"
    path.write_text(text, encoding="utf-8")
    return path


GOOD = """kind: fabric-catalogue
defaults: {hairiness_mm: 0.01, crimp: 0.4}
fabrics:
  - id: W1
    weave: plain
  - id: J1
    structure: jersey
    wales_per_cm: 12
  - id: R1
    like: J1
    structure: rib
    back_wales: 2
"""


def test_a_mixed_catalogue_loads(tmp_path):
    cat = load_catalogue(_write(tmp_path, GOOD))
    assert isinstance(cat["W1"], FabricParams) and cat["W1"].crimp == 0.4
    assert isinstance(cat["J1"], KnitParams) and cat["J1"].hairiness_mm == 0.01
    assert isinstance(cat["R1"], RibParams) and cat["R1"].wales_per_cm == 12
    assert cat["R1"].back_wales == 2


@pytest.mark.parametrize("text, expected", [
    (GOOD.replace("structure: jersey", "structure: velour"),
     r"cat\.yaml: line 6: fabrics\[1\] \(J1\): structure: unknown 'velour' \(known: woven, "),
    (GOOD.replace("    wales_per_cm: 12", "    weave: plain"),
     r"line 6: fabrics\[1\] \(J1\): weave: unknown key"),
    (GOOD.replace("    wales_per_cm: 12", "    wales_per_cm: 0"),
     r"line 6: fabrics\[1\] \(J1\): wales_per_cm: Input should be greater than 2"),
    (GOOD.replace("    back_wales: 2", "    back_wales: 0"),
     r"line 9: fabrics\[2\] \(R1\): back_wales: Input should be greater than or equal to 1"),
    (GOOD.replace("    wales_per_cm: 12", "    loop_length_mm: 0.5"),
     r"line 6: fabrics\[1\] \(J1\): \(entry\): Value error, loop_length_mm 0.5 is too short"),
    (GOOD.replace("    wales_per_cm: 12", "    face_wales: 2"),
     r"line 6: fabrics\[1\] \(J1\): face_wales: unknown key"),
    (GOOD.replace("{hairiness_mm: 0.01, crimp: 0.4}", "{pile_colour: red}"),
     r"cat\.yaml: line 2: defaults: Value error, not fabric parameters: pile_colour"),
])
def test_bad_family_entries_name_file_line_and_field(tmp_path, text, expected):
    with pytest.raises(CatalogueError, match=expected) as info:
        load_catalogue(_write(tmp_path, text))
    assert "\n" not in str(info.value)


def test_every_structure_belongs_to_one_family_group():
    from robot.fabrics.catalogue import FAMILIES, fabric_family

    members = [s for group in FAMILIES.values() for s in group]
    assert sorted(members) == sorted(STRUCTURES)
    cat = load_catalogue("families")
    assert {f: fabric_family(cat[f]) for f in ("K01", "K04", "P04", "P07", "N02", "L01")} == {
        "K01": "knit", "K04": "knit", "P04": "pile", "P07": "pile", "N02": "nonwoven",
        "L01": "mesh"}
