"""Random fabrics of every family, within the ranges real cloth spans (for pretraining).

A trunk pretrained on touches needs many more fabrics than a catalogue
lists. :func:`random_fabric` draws one fabric of a structure from plausible
ranges; :func:`random_catalogue` draws many, as an in-memory
:class:`~robot.fabrics.catalogue.Catalogue` that :class:`~robot.sensors.synthetic.SyntheticSensor`
renders and caches like any other (a fabric's cache key is the hash of its
parameters, so the same seed reuses the same touches).

The ranges follow textile practice rather than the packaged catalogues'
values, and couple the parameters that real cloth couples:

- **woven**: any weave of :data:`robot.fabrics.catalogue.WEAVES`; 14–50 ends/cm, picks
  0.5–1.0 × ends; each yarn's diameter 0.55–0.95 × its spacing (the cover);
- **jersey / rib / interlock**: 8–18 wales/cm (interlock 12–20);
  courses = wales × U(1.2, 1.45) (Munden's k_c / k_w ≈ 1.3); loop length
  ``ℓ = k_c / courses`` with k_c ~ U(4.5, 5.5) (interlock U(4.2, 5.0));
  yarn 0.25–0.40 × the wale spacing; ribs 1x1, 2x2, 2x1 or 3x1;
- **velvet**: 25–60 tufts/cm, tuft 0.7–1.1 × their spacing, pile 0.6–2.0 mm,
  lean 0–50°, any lay direction; **corduroy**: 1.5–7 wales/cm, fill 0.7–0.9,
  rib 0.4–1.3 mm high; **terry**: 7–13 loops/cm, rows 0.8–1.1 × loops, yarn
  0.3–0.55 mm, loop 0.7–1.3 mm wide, 1.5–3 mm high;
- **felt**: fibres 0.02–0.05 mm, runs 1–3.5 mm, coverage 2–5, curl 0.2–0.8
  rad/mm, loft 0.05–0.25 mm;
- **leno**: 4–12 pairs/cm, picks 0.8–1.3 × pairs, yarns 0.15–0.30 × the pair spacing.

Every fabric also draws its ``seed``, hairiness (0.002–0.02 mm, log-uniform)
and waviness (0.005–0.02 mm). A draw the family's model refuses (a loop too
short to knit) is drawn again, so every returned fabric is valid.

Examples
--------
>>> import numpy as np
>>> f = random_fabric("rib", np.random.default_rng(0), fabric_id="R1")
>>> f.structure, f.id
('rib', 'R1')
>>> cat = random_catalogue(["jersey", "felt"], per_structure=3, seed=1)
>>> len(cat), sorted({cat[k].structure for k in cat})
(6, ['felt', 'jersey'])
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from pydantic import ValidationError

from robot.fabrics.catalogue import STRUCTURES, WEAVES, AnyFabric, Catalogue

__all__ = ["SAMPLED_STRUCTURES", "random_catalogue", "random_fabric"]

_MAX_TRIES = 50


def _u(rng: np.random.Generator, low: float, high: float) -> float:
    return float(rng.uniform(low, high))


def _log_u(rng: np.random.Generator, low: float, high: float) -> float:
    return float(np.exp(rng.uniform(np.log(low), np.log(high))))


def _woven(rng: np.random.Generator) -> dict[str, Any]:
    ends = _u(rng, 14, 50)
    picks = ends * _u(rng, 0.5, 1.0)
    return {"weave": str(rng.choice(list(WEAVES))), "direction": str(rng.choice(["Z", "S"])),
            "face": str(rng.choice(["warp", "weft"], p=[0.8, 0.2])),
            "ends_per_cm": ends, "picks_per_cm": picks,
            "warp_diameter_mm": 10 / ends * _u(rng, 0.55, 0.95),
            "weft_diameter_mm": 10 / picks * _u(rng, 0.55, 0.95),
            "flattening": _u(rng, 0.15, 0.45), "crimp": _u(rng, 0.3, 0.7),
            "twist_angle_deg": _u(rng, 15, 35), "slub_amplitude": _u(rng, 0.0, 0.15),
            "spacing_jitter": _u(rng, 0.02, 0.12)}


def _knit(rng: np.random.Generator, wales: tuple[float, float], kc: tuple[float, float]
          ) -> dict[str, Any]:
    w = _u(rng, *wales)
    courses = w * _u(rng, 1.2, 1.45)
    return {"wales_per_cm": w, "courses_per_cm": courses,
            "loop_length_mm": 10 * _u(rng, *kc) / courses,
            "yarn_diameter_mm": 10 / w * _u(rng, 0.25, 0.40),
            "spacing_jitter": _u(rng, 0.02, 0.08)}


def _jersey(rng: np.random.Generator) -> dict[str, Any]:
    return {**_knit(rng, (8, 18), (4.5, 5.5)), "dive": _u(rng, 0.5, 1.0)}


def _rib(rng: np.random.Generator) -> dict[str, Any]:
    face, back = [(1, 1), (2, 2), (2, 1), (3, 1)][int(rng.integers(4))]
    return {**_jersey(rng), "face_wales": face, "back_wales": back,
            "rib_depth_mm": _u(rng, 0.15, 0.4)}


def _interlock(rng: np.random.Generator) -> dict[str, Any]:
    return {**_knit(rng, (12, 20), (4.2, 5.0)), "dive": _u(rng, 0.2, 0.6)}


def _velvet(rng: np.random.Generator) -> dict[str, Any]:
    tufts = _u(rng, 25, 60)
    return {"tufts_per_cm": tufts, "tuft_diameter_mm": 10 / tufts * _u(rng, 0.7, 1.1),
            "pile_height_mm": _u(rng, 0.6, 2.0), "lay_lean_deg": _u(rng, 0.0, 50.0),
            "lay_angle_deg": _u(rng, 0.0, 360.0), "height_cv": _u(rng, 0.02, 0.12),
            "spacing_jitter": _u(rng, 0.15, 0.35)}


def _corduroy(rng: np.random.Generator) -> dict[str, Any]:
    return {"wales_per_cm": _u(rng, 1.5, 7.0), "cord_fill": _u(rng, 0.7, 0.9),
            "pile_height_mm": _u(rng, 0.4, 1.3), "tufts_per_cm": _u(rng, 30, 50),
            "lay_lean_deg": _u(rng, 5, 30), "height_cv": _u(rng, 0.02, 0.08)}


def _terry(rng: np.random.Generator) -> dict[str, Any]:
    loops = _u(rng, 7, 13)
    return {"loops_per_cm": loops, "rows_per_cm": loops * _u(rng, 0.8, 1.1),
            "yarn_diameter_mm": _u(rng, 0.3, 0.55), "loop_width_mm": _u(rng, 0.7, 1.3),
            "pile_height_mm": _u(rng, 1.5, 3.0), "loop_sag_mm": _u(rng, 0.1, 0.3),
            "height_cv": _u(rng, 0.02, 0.06), "angle_sd_deg": _u(rng, 20, 50)}


def _felt(rng: np.random.Generator) -> dict[str, Any]:
    return {"fibre_diameter_mm": _u(rng, 0.02, 0.05), "fibre_run_mm": _u(rng, 1.0, 3.5),
            "coverage": _u(rng, 2.0, 5.0), "curl_per_mm": _u(rng, 0.2, 0.8),
            "loft_mm": _u(rng, 0.05, 0.25)}


def _leno(rng: np.random.Generator) -> dict[str, Any]:
    pairs = _u(rng, 4, 12)
    picks = pairs * _u(rng, 0.8, 1.3)
    pitch = 10 / pairs
    return {"pairs_per_cm": pairs, "picks_per_cm": picks,
            "warp_diameter_mm": pitch * _u(rng, 0.15, 0.3),
            "doup_diameter_mm": pitch * _u(rng, 0.15, 0.3),
            "weft_diameter_mm": 10 / picks * _u(rng, 0.15, 0.3)}


_SAMPLERS: dict[str, Callable[[np.random.Generator], dict[str, Any]]] = {
    "woven": _woven, "jersey": _jersey, "rib": _rib, "interlock": _interlock,
    "velvet": _velvet, "corduroy": _corduroy, "terry": _terry, "felt": _felt, "leno": _leno,
}

SAMPLED_STRUCTURES = tuple(_SAMPLERS)
"""The structures :func:`random_fabric` can draw (every one of
:data:`robot.fabrics.catalogue.STRUCTURES`)."""


def random_fabric(structure: str, rng: np.random.Generator, *, fabric_id: str = "R0",
                  name: str = "") -> AnyFabric:
    """Draw one valid fabric of ``structure`` (ranges in the module docstring).

    Parameters
    ----------
    structure
        A key of :data:`robot.fabrics.catalogue.STRUCTURES`.
    rng
        The generator to draw from (the fabric's own ``seed`` is drawn from it too).
    fabric_id
        The fabric's id (letters and digits).
    name
        Its description.
    """
    if structure not in _SAMPLERS:
        raise ValueError(f"unknown structure {structure!r} (known: {', '.join(_SAMPLERS)})")
    model = STRUCTURES[structure][0]
    for _ in range(_MAX_TRIES):
        values = _SAMPLERS[structure](rng)
        values.update(id=fabric_id, name=name or f"random {structure}",
                      seed=int(rng.integers(2 ** 31)),
                      hairiness_mm=_log_u(rng, 0.002, 0.02), waviness_mm=_u(rng, 0.005, 0.02))
        if structure != "woven":
            values["structure"] = structure
        try:
            return model.model_validate(values)  # type: ignore[return-value]
        except ValidationError:
            continue
    raise RuntimeError(f"no valid {structure} in {_MAX_TRIES} draws")  # pragma: no cover


def random_catalogue(structures: Sequence[str], per_structure: int, seed: int) -> Catalogue:
    """``per_structure`` random fabrics of each structure, ids ``<structure><index>``.

    Parameters
    ----------
    structures
        Structures to draw (keys of :data:`robot.fabrics.catalogue.STRUCTURES`).
    per_structure
        Fabrics per structure.
    seed
        Seed; a structure's fabrics depend only on (seed, structure), not on the others asked for.
    """
    fabrics = []
    for structure in structures:
        if structure not in _SAMPLERS:
            raise ValueError(f"unknown structure {structure!r} (known: {', '.join(_SAMPLERS)})")
        rng = np.random.default_rng([int(seed), SAMPLED_STRUCTURES.index(structure)])
        fabrics += [random_fabric(structure, rng, fabric_id=f"{structure}{i:04d}")
                    for i in range(per_structure)]
    return Catalogue(fabrics, name=f"random-{seed}")
