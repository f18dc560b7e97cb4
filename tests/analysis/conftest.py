"""Shared builders for the analysis tests: tiny hand-made frames and synthetic record sets."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pandas as pd
import pytest

from analysis.load import prepare_trials
from analysis.synthetic import write_synthetic_records
from protocols import TOUCHES, read_table, records_from_frame, write_table

LAYOUT = {"reference": "A", "comparison_1": "A", "comparison_2": "B", "comparison_3": "C",
          "comparison_4": "D", "match_position": 1}


def trial(agent: str, design_trial: int, correct: int, *, kind: str = "human",
          strategy: str | None = None, matched_to: str | None = None, trial: int | None = None,
          session: str = "01", response: int | None = None, n_touches: int = 5,
          **layout) -> dict:
    """One trials row; ``response`` defaults to the match (correct) or platform 2 (wrong)."""
    lay = {**LAYOUT, **layout}
    if response is None:
        response = lay["match_position"] if correct else (lay["match_position"] % 4) + 1
    return {"agent": agent, "agent_kind": kind, "strategy": strategy, "matched_to": matched_to,
            "session": session, "trial": trial if trial is not None else design_trial,
            "design_trial": design_trial, **lay, "response": response, "correct": correct,
            "n_touches": n_touches, "response_time": 1.0}


def frame(rows: list[dict]) -> pd.DataFrame:
    """Trials rows as the loader would type them, with group/participant/unit added."""
    df = pd.DataFrame(rows)
    for col in ("agent", "agent_kind", "strategy", "matched_to", "session"):
        df[col] = df[col].astype("string")
    df["response"] = df["response"].astype("Int64")
    df["design_trial"] = df["design_trial"].astype("Int64")
    return prepare_trials(df)


@pytest.fixture(scope="session")
def small_records(tmp_path_factory) -> str:
    """3 participants, 4 matched strategies and a 2-configuration sweep (2 runs, 4 rounds)."""
    root = tmp_path_factory.mktemp("small") / "data"
    write_synthetic_records(root, participants=3, rounds=4, seeds=2,
                            configurations=("DA", "noDA"), n_fabrics=4, seed=3)
    return str(root)


DATA = Path(__file__).resolve().parent / "data"


def press_forces(data: Path, touches: int = 3) -> str:
    """Give the first ``touches`` touches of one robot run under ``data`` a recorded force
    (as the hardware arm writes them); return that run's session label."""
    robot = next(p for p in sorted(data.rglob("*_events.tsv")) if "robot" in p.parts)
    rows = records_from_frame(read_table(robot), TOUCHES)
    run = rows[0].session
    pressed = [dataclasses.replace(r, force_n=3.0 + k, peak_force_n=4.0 + k,
                                   force_threshold_n=3.0 + k, depth_mm=0.5)
               if r.session == run and k < touches else r for k, r in enumerate(rows)]
    write_table(robot, pressed, TOUCHES)
    return run


@pytest.fixture(scope="session")
def full_records(small_records, tmp_path_factory) -> str:
    """Records from which every section of the report writes its tables and figures.

    Humans with live and video touches, every strategy of the paper matched to them and a
    2-configuration sweep with rounds (``small_records``); simulated participants with
    their matched Variance, Random and YOTO runs (``data/demo-small``, what ``tart demo``
    wrote); a supervised experiment (``data/classify``); and one run whose touches
    recorded press forces.
    """
    data = tmp_path_factory.mktemp("full") / "data"
    shutil.copytree(small_records, data)
    shutil.copytree(DATA / "demo-small" / "data", data, dirs_exist_ok=True)
    shutil.copytree(DATA / "classify", data / "robot" / "classify")
    press_forces(data)
    return str(data)
