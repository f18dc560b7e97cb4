"""Random fabrics of every registered structure, within the ranges real cloth spans.

For pretraining: a trunk pretrained on touches needs many more fabrics than a catalogue
lists. :func:`random_fabric` draws one fabric of a structure from plausible
ranges; :func:`random_catalogue` draws many, as an in-memory
:class:`~robot.fabrics.catalogue.Catalogue` that :class:`~robot.sensors.synthetic.SyntheticSensor`
renders and caches like any other (a fabric's cache key is the hash of its
parameters, so the same seed reuses the same touches).

Each structure's own ranges live with its family, in the sampler it registers
(:class:`robot.fabrics.structures.Structure`'s ``sample``; e.g.
:func:`robot.fabrics.knits.sample_jersey`): they follow textile practice
rather than the packaged catalogues' values, and couple the parameters that
real cloth couples (a yarn's diameter follows its spacing, a knit's courses
and loop length its wales). Every fabric then also draws its ``seed``,
hairiness (0.002–0.02 mm, log-uniform) and waviness (0.005–0.02 mm). A draw
the family's model refuses (a loop too short to knit) is drawn again, so
every returned fabric is valid.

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

from collections.abc import Sequence

import numpy as np
from pydantic import ValidationError

from robot.fabrics.catalogue import AnyFabric, Catalogue
from robot.fabrics.structures import SAMPLED_STRUCTURES, get_structure, log_uniform, uniform

__all__ = ["SAMPLED_STRUCTURES", "random_catalogue", "random_fabric"]

_MAX_TRIES = 50


def random_fabric(structure: str, rng: np.random.Generator, *, fabric_id: str = "R0",
                  name: str = "") -> AnyFabric:
    """Draw one valid fabric of ``structure`` (its ranges: its family module's sampler).

    Parameters
    ----------
    structure : str
        A registered structure (a key of :data:`robot.fabrics.structures.STRUCTURES`).
    rng : numpy.random.Generator
        The generator to draw from (the fabric's own ``seed`` is drawn from it too).
    fabric_id : str
        The fabric's id (letters and digits).
    name : str
        Its description.

    Raises
    ------
    ValueError
        ``structure`` is not registered.
    """
    entry = get_structure(structure)
    for _ in range(_MAX_TRIES):
        values = entry.sample(rng)
        values.update(id=fabric_id, name=name or f"random {structure}",
                      seed=int(rng.integers(2 ** 31)),
                      hairiness_mm=log_uniform(rng, 0.002, 0.02),
                      waviness_mm=uniform(rng, 0.005, 0.02))
        if "structure" in entry.params.model_fields:
            values["structure"] = structure
        try:
            return entry.params.model_validate(values)
        except ValidationError:
            continue
    raise RuntimeError(f"no valid {structure} in {_MAX_TRIES} draws")  # pragma: no cover


def random_catalogue(structures: Sequence[str], per_structure: int, seed: int) -> Catalogue:
    """``per_structure`` random fabrics of each structure, ids ``<structure><index>``.

    Parameters
    ----------
    structures : Sequence[str]
        Structures to draw (registered ones, e.g. :data:`SAMPLED_STRUCTURES`).
    per_structure : int
        Fabrics per structure.
    seed : int
        Seed; a structure's fabrics depend only on (seed, its registered
        ``stream``), not on the others asked for or registered.

    Raises
    ------
    ValueError
        A structure is not registered.
    """
    fabrics = []
    for structure in structures:
        entry = get_structure(structure)
        rng = np.random.default_rng([int(seed), entry.stream])
        fabrics += [random_fabric(structure, rng, fabric_id=f"{structure}{i:04d}")
                    for i in range(per_structure)]
    return Catalogue(fabrics, name=f"random-{seed}")
