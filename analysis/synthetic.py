"""A small synthetic record set: participants, matched robot strategies and a sweep.

For tests, the benchmark and trying ``tart analyze`` without a study. Every
file is written with :func:`protocols.write_table`, so it is a valid record.
The numbers are made up (no model is run): each trial's correctness is drawn
with a per-group probability — or assigned so that a group has exactly ``k``
correct trials — and the touches are built so that the most-touched comparison
is (or is not) the chosen one as drawn.

What is written under ``root``:

- ``sub-XX/ses-01/beh/``: each participant's trials (the 32-trial design in a
  shuffled order) and touches (visits of 0.5–4 s).
- ``derivatives/tart-robot/sub-<strategy>matched/``: one run per strategy, matched to every
  participant's trials (same layout, the participant's touch budget; YOTO
  always the initial touches alone), with touches and rounds, configuration
  ``configurations[0]``. Each run's sidecar names the ``strategies`` in the
  order given (``Provenance.strategies``), the order the analysis shows them in.
- ``derivatives/tart-robot/sub-<strategy><conf>s<k>/``: the sweep — for each configuration,
  strategy and seed ``k`` a run of the 32 design trials with ``rounds`` rounds,
  its sidecar naming the configuration.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from protocols import ROUNDS, TOUCHES, TRIALS, human_path, robot_path, write_table
from protocols.records import INITIAL_TOUCHES, N_COMPARISONS, OBJECTS

__all__ = ["design_layouts", "write_synthetic_records"]

_HIT = {"humans": 0.67, "variance": 0.9, "entropy": 0.88, "random": 0.89, "yoto": 0.8}
_MOST = {"humans": 0.64, "variance": 0.56, "entropy": 0.33, "random": 0.3, "yoto": 0.25}
_POSITIONS = range(1, N_COMPARISONS + 1)  # the comparison platforms


def design_layouts(n_fabrics: int = 8, rng: np.random.Generator | None = None) -> pd.DataFrame:
    """The canonical design: each fabric is the reference once at each match position.

    Returns ``design_trial``, ``reference``, ``comparison_1..4``, ``match_position``
    (``4 * n_fabrics`` rows).

    Examples
    --------
    >>> d = design_layouts(8, np.random.default_rng(0))
    >>> len(d), sorted(d["match_position"].value_counts().tolist())
    (32, [8, 8, 8, 8])
    """
    rng = rng or np.random.default_rng(0)
    fabrics = [f"F{i:02d}" for i in range(1, n_fabrics + 1)]
    rows = []
    for ref in fabrics:
        for match in _POSITIONS:
            others = [f for f in fabrics if f != ref]
            picks = list(rng.choice(others, size=3, replace=False))
            layout = [*picks[:match - 1], ref, *picks[match - 1:]]
            rows.append({"design_trial": len(rows) + 1, "reference": ref,
                         **{f"comparison_{i}": layout[i - 1] for i in _POSITIONS},
                         "match_position": match})
    return pd.DataFrame(rows)


def _outcomes(n: int, group: str, rng: np.random.Generator,
              exact: Mapping[str, int] | None, rates: Mapping[str, float]) -> np.ndarray:
    if exact is not None and group in exact:
        flags = np.zeros(n, dtype=bool)
        flags[rng.choice(n, size=int(exact[group]), replace=False)] = True
        return flags
    return rng.random(n) < rates.get(group, 0.5)


def _response(match: int, correct: bool, rng: np.random.Generator) -> int:
    if correct:
        return match
    return int(rng.choice([p for p in _POSITIONS if p != match]))


def _human_visits(target: int, extra: int, rng: np.random.Generator) -> list[int]:
    """Visit order: the reference, then ``target`` ``extra + 1`` times between the others."""
    others = [int(o) for o in rng.permutation([p for p in _POSITIONS if p != target])]
    fillers = others + [0] * max(0, extra - len(others))
    seq = [0]
    for i in range(extra + 1):
        seq.append(target)
        if i < len(fillers):
            seq.append(fillers[i])
    seq += fillers[extra + 1:]
    return seq


def _round_probs(match: int, strength: float, forced: int | None,
                 rng: np.random.Generator) -> np.ndarray:
    logits = rng.gumbel(size=N_COMPARISONS)
    logits[match - 1] += strength
    # math's scalar exp and log, not numpy's: numpy's float64 exp/log take AVX-512 code
    # where the CPU has it, and its last bits differ, so one seed wrote other records
    p = np.array([math.exp(v) for v in logits - logits.max()])
    p /= p.sum()
    if forced is not None:
        best = int(np.argmax(p))
        p[[best, forced - 1]] = p[[forced - 1, best]]
    return p


def _robot_trial(agent: str, session: str, trial: int, layout: Mapping, strategy: str,
                 matched_to: str | None, budget: int, n_rounds: int, correct: bool | None,
                 hit: bool, strength: tuple[float, float], rng: np.random.Generator,
                 ) -> tuple[dict, list[dict], list[dict]]:
    match = int(layout["match_position"])
    forced_response = None if correct is None else _response(match, correct, rng)
    rows = []
    for r in range(n_rounds + 1):
        last = r == n_rounds
        p = _round_probs(match, strength[0] + strength[1] * r, forced_response if last else None,
                         rng)
        var = rng.uniform(0.0, 0.04, size=N_COMPARISONS) / (1.0 + 0.25 * r)
        rows.append({"agent": agent, "trial": trial, "round": r,
                     "n_touches": min(budget, INITIAL_TOUCHES + r), "touched": None,
                     "prediction": int(np.argmax(p)) + 1,
                     **{f"p_{i}": float(p[i - 1]) for i in _POSITIONS},
                     **{f"var_{i}": float(var[i - 1]) for i in _POSITIONS},
                     "entropy": -sum(float(q) * math.log(q) for q in p),
                     "correct": int(np.argmax(p)) + 1 == match})
    response = rows[-1]["prediction"]
    target = response if hit else int(rng.choice([q for q in _POSITIONS if q != response]))
    objects = [*OBJECTS] + [target] * (budget - INITIAL_TOUCHES)
    for r, row in enumerate(rows):
        if r >= 1 and INITIAL_TOUCHES + r <= budget:
            row["touched"] = objects[INITIAL_TOUCHES - 1 + r]
        row["correct"] = int(row["correct"])
    onset, touches = 0.0, []
    for obj in objects:
        duration = float(round(rng.uniform(1.0, 1.5), 3))
        touches.append({"agent": agent, "session": session, "trial": trial,
                        "onset": round(onset, 3), "duration": duration, "object": obj,
                        "source": "robot"})
        onset += duration + 0.25
    record = {"agent": agent, "agent_kind": "robot", "strategy": strategy,
              "matched_to": matched_to, "session": session, "trial": trial,
              **{k: layout[k] for k in ("design_trial", "reference", "comparison_1",
                                        "comparison_2", "comparison_3", "comparison_4",
                                        "match_position")},
              "response": response, "correct": int(response == match),
              "n_touches": budget, "response_time": round(onset, 3)}
    return record, touches, rows


def write_synthetic_records(
    root: str | Path,
    participants: int = 10,
    strategies: Sequence[str] = ("variance", "entropy", "random", "yoto"),
    rounds: int = 20,
    seeds: int = 5,
    configurations: Sequence[str] = ("default",),
    n_fabrics: int = 8,
    seed: int = 0,
    n_correct: Mapping[str, int] | None = None,
    n_most_touched: Mapping[str, int] | None = None,
) -> list[Path]:
    """Write a synthetic record set under ``root``; return the TSV paths written.

    Parameters
    ----------
    participants : int
        Human participants, each doing the ``4 * n_fabrics`` design trials.
    strategies : sequence of str
        Robot strategies; each gets a run matched to all participants.
    rounds, seeds, configurations
        The sweep: ``seeds`` runs per configuration and strategy, ``rounds``
        rounds each (``seeds=0`` writes no sweep).
    seed : int
        Seed of the one random generator; the same seed writes the same bytes.
    n_correct, n_most_touched : mapping, optional
        Exact totals over the matched comparison (``"humans"`` or a strategy →
        number of trials correct / whose most-touched comparison is the chosen
        one, with no ties) instead of drawing them.

    Examples
    --------
    >>> import tempfile
    >>> paths = write_synthetic_records(tempfile.mkdtemp(), participants=2, seeds=0)
    >>> sum(p.name.endswith("_beh.tsv") for p in paths)
    6
    """
    rng = np.random.default_rng(seed)
    root = Path(root)
    design = design_layouts(n_fabrics, rng).to_dict("records")
    n_design = len(design)
    written: list[Path] = []
    humans: list[dict] = []
    labels = [f"{i:02d}" for i in range(1, participants + 1)]
    human_correct = _outcomes(participants * n_design, "humans", rng, n_correct, _HIT)
    human_hit = _outcomes(participants * n_design, "humans", rng, n_most_touched, _MOST)
    for pi, label in enumerate(labels):
        trials, touches = [], []
        for t, d in enumerate(rng.permutation(n_design), start=1):
            layout = design[int(d)]
            i = pi * n_design + t - 1
            match = int(layout["match_position"])
            response = _response(match, bool(human_correct[i]), rng)
            target = response if human_hit[i] else int(
                rng.choice([q for q in _POSITIONS if q != response]))
            visits = _human_visits(target, int(rng.integers(1, 5)), rng)
            if rng.random() < 0.4 and visits[-1] != 0:
                visits.append(0)  # a last check of the reference
            onset = 0.0
            for obj in visits:
                duration = float(round(rng.uniform(0.5, 4.0), 3))
                touches.append({"agent": label, "session": "01", "trial": t,
                                "onset": round(onset, 3), "duration": duration,
                                "object": obj, "source": "video"})
                onset += duration + float(round(rng.uniform(0.1, 0.6), 3))
            trials.append({"agent": label, "agent_kind": "human", "strategy": None,
                           "matched_to": None, "session": "01", "trial": t, **layout,
                           "response": response, "correct": int(response == match),
                           "n_touches": len(visits), "response_time": round(onset + 0.5, 3)})
        humans.extend(trials)
        provenance = {"seed": seed, "generator": "analysis.synthetic"}
        written.append(write_table(human_path(root, label, "01", "beh"), trials, TRIALS,
                                   provenance))
        written.append(write_table(human_path(root, label, "01", "events"), touches, TOUCHES,
                                   provenance))

    def write_run(run: str, conf: str, trials: list, touches: list, rows: list) -> None:
        # the experiment's strategies in order: the order of every table and figure
        provenance = {"seed": seed, "generator": "analysis.synthetic",
                      "strategies": list(strategies)}
        extra = {"configuration": conf}
        written.append(write_table(robot_path(root, run, "beh"), trials, TRIALS, provenance,
                                   extra))
        written.append(write_table(robot_path(root, run, "events"), touches, TOUCHES,
                                   {**provenance, **extra}))  # BIDS: events keys are objects
        written.append(write_table(robot_path(root, run, "rounds"), rows, ROUNDS, provenance,
                                   extra))

    for s_index, strategy in enumerate(strategies):
        agent = re.sub(r"[^0-9A-Za-z]", "", strategy) or f"s{s_index}"
        run = f"{agent}matched"
        correct = (_outcomes(len(humans), strategy, rng, n_correct, _HIT)
                   if n_correct is not None and strategy in n_correct else None)
        hits = _outcomes(len(humans), strategy, rng, n_most_touched, _MOST)
        trials, touches, rows = [], [], []
        for i, h in enumerate(humans):
            budget = (INITIAL_TOUCHES if strategy == "yoto" else
                      max(INITIAL_TOUCHES, int(h["n_touches"])))
            want = None if correct is None else bool(correct[i])
            strength = (1.5, 0.35) if want is None else (0.0, 0.0)
            record, tch, rnd = _robot_trial(agent, run, i + 1, h, strategy, h["agent"], budget,
                                            budget - INITIAL_TOUCHES, want, bool(hits[i]),
                                            strength, rng)
            trials.append(record)
            touches += tch
            rows += rnd
        write_run(run, configurations[0], trials, touches, rows)

    for c_index, conf in enumerate(configurations):
        slug = re.sub(r"[^0-9A-Za-z]", "", conf) or f"c{c_index}"
        for strategy in strategies:
            agent_base = re.sub(r"[^0-9A-Za-z]", "", strategy)
            gain = 0.05 if strategy == "yoto" else 0.12 + 0.03 * c_index
            for k in range(seeds):
                run = f"{agent_base}{slug}s{k}"
                trials, touches, rows = [], [], []
                for t, layout in enumerate(design, start=1):
                    budget = INITIAL_TOUCHES + (0 if strategy == "yoto" else rounds)
                    record, tch, rnd = _robot_trial(
                        run, run, t, layout, strategy, None, budget, rounds, None,
                        bool(rng.random() < _MOST.get(strategy, 0.3)),
                        (0.8 - 0.2 * c_index, gain), rng)
                    trials.append(record)
                    touches += tch
                    rows += rnd
                write_run(run, conf, trials, touches, rows)
    return written
