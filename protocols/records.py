"""The record types of the suite: design, trials, touches and rounds.

Each record is a frozen dataclass whose fields are the TSV columns, in order,
exactly as docs/architecture.md lists them. A field's metadata holds its
:class:`Column` (type, range, description), so the dataclass is the one
source of truth for the readers, the writers, the validation and the JSON
sidecars' column descriptions.

Examples
--------
>>> [c.name for c in TOUCHES.columns]  # doctest: +NORMALIZE_WHITESPACE
['onset', 'duration', 'agent', 'session', 'trial', 'object', 'source', 'force_n',
 'peak_force_n', 'force_threshold_n', 'depth_mm']
>>> TOUCHES.suffix
'events'
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, Literal

import numpy as np
import pandas as pd

__all__ = [
    "CLASSIFY",
    "CLASSIFY_COLUMNS",
    "CLASSIFY_SUFFIX",
    "DESIGN",
    "INITIAL_TOUCHES",
    "OBJECTS",
    "PARTICIPANTS",
    "ROUNDS",
    "SCHEMAS",
    "TASK",
    "TOUCHES",
    "TRIALS",
    "ClassifyRecord",
    "Column",
    "DesignRow",
    "ParticipantRow",
    "RoundRecord",
    "TableSchema",
    "TouchRecord",
    "TrialRecord",
    "records_from_frame",
    "records_to_frame",
]

Kind = Literal["label", "fabric", "ident", "subject", "int", "float", "enum"]

TASK = "fabric4afc"
"""The BIDS task label of every record (``task-fabric4afc``)."""
TASK_DESCRIPTION = (
    "Four-alternative forced choice by touch: the agent touches a reference fabric (platform "
    "0) and four comparison fabrics (platforms 1-4), exactly one of which is the reference's "
    "fabric, and says which; humans blindfolded, with one fingertip, no feedback.")
LABEL_PATTERN = r"[0-9a-zA-Z]+"
FABRIC_PATTERN = r"[A-Za-z0-9]+"
IDENT_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.-]*"
SUBJECT_PATTERN = r"sub-[0-9a-zA-Z]+"
N_COMPARISONS = 4
OBJECTS = tuple(range(N_COMPARISONS + 1))  # 0 = reference, 1-4 = comparisons
INITIAL_TOUCHES = len(OBJECTS)
"""Touches of a trial's initial phase: every object once, so a robot budget is never
below it and round 0 comes after it (docs/architecture.md: "rounds = budget − 5")."""


@dataclass(frozen=True)
class Column:
    """One TSV column: its type, allowed values and meaning."""

    name: str
    kind: Kind
    description: str
    nullable: bool = False
    minimum: float | None = None
    maximum: float | None = None
    levels: tuple[str, ...] = ()
    """The values an ``enum`` column may hold."""
    meanings: tuple[tuple[str, str], ...] = ()
    """What each value of a categorical column (an enum, or a whole-number code such as
    ``object``) means: the sidecar's ``Levels``."""
    units: str | None = None
    optional: bool = False
    """A later addition (nullable): a file written before it existed, without the column,
    reads as ``n/a`` throughout."""

    def sidecar(self) -> dict[str, Any]:
        """The BIDS data-dictionary entry of this column (``Description``, ``Levels``,
        ``Units``; ``Minimum``/``Maximum``, the names BIDS 1.10 gives a range).

        >>> TOUCHES.column("object").sidecar()["Levels"]["0"]
        'the reference (platform 0, leftmost)'
        """
        entry: dict[str, Any] = {"Description": self.description}
        if self.meanings:
            entry["Levels"] = dict(self.meanings)
        if self.units:
            entry["Units"] = self.units
        if self.minimum is not None:
            entry["Minimum"] = self.minimum
        if self.maximum is not None:
            entry["Maximum"] = self.maximum
        return entry


def _col(kind: Kind, description: str, **options: Any) -> Any:
    """A record field that is a column; ``levels`` may map each value to its meaning."""
    levels = options.pop("levels", None)
    if levels is not None:
        meanings = levels if isinstance(levels, dict) else {str(v): str(v) for v in levels}
        options["meanings"] = tuple((str(k), str(v)) for k, v in meanings.items())
        if kind == "enum":
            options["levels"] = tuple(str(k) for k in meanings)
    if options.get("optional"):
        options["nullable"] = True
        return field(default=None, metadata={"column": (kind, description, options)})
    return field(metadata={"column": (kind, description, options)})


# A row check takes the typed frame and returns a boolean mask of bad rows,
# the column to blame and a message.
RowCheck = Callable[[pd.DataFrame], tuple[pd.Series, str, str]]


@dataclass(frozen=True)
class TableSchema:
    """A record table: its columns, BIDS suffix, unique key and cross-column rules."""

    name: str
    suffix: str
    record_type: type
    key: tuple[str, ...]
    row_checks: tuple[RowCheck, ...] = ()
    former_orders: tuple[tuple[str, ...], ...] = ()
    """Column orders that earlier versions of the suite wrote: still read (the columns are
    put in the current order), never written."""
    bids_fields: tuple[tuple[str, str], ...] = ()
    """BIDS fields every sidecar of the table carries besides its columns (``TaskName``)."""

    @property
    def columns(self) -> tuple[Column, ...]:
        out = []
        for f in fields(self.record_type):
            kind, description, options = f.metadata["column"]
            out.append(Column(f.name, kind, description, **options))
        return tuple(out)

    @property
    def column_names(self) -> list[str]:
        return [c.name for c in self.columns]

    def column(self, name: str) -> Column:
        for c in self.columns:
            if c.name == name:
                return c
        raise KeyError(name)


_PLATFORMS = {str(i): f"comparison {i} (platform {i}"
              + (", leftmost)" if i == 1 else ", rightmost)" if i == N_COMPARISONS else ")")
              for i in range(1, N_COMPARISONS + 1)}
_POSITION = {"minimum": 1, "maximum": N_COMPARISONS, "levels": _PLATFORMS}
_OBJECT = {"minimum": 0, "maximum": N_COMPARISONS,
           "levels": {"0": "the reference (platform 0, leftmost)", **_PLATFORMS}}
_BINARY = {"minimum": 0, "maximum": 1, "levels": {"0": "wrong", "1": "right"}}
_COUNT = {"minimum": 1}
AGENT_KINDS = {"human": "a person taking part in the study",
               "robot": "a robot strategy run (tart robot run)",
               "simulated": "a model-made participant (tart simulate participants), not a person"}


@dataclass(frozen=True)
class DesignRow:
    """One trial of a participant's design, in presentation order."""

    participant: str = _col("label", "Participant label (sub-<label>), or 'canonical'")
    trial: int = _col("int", "Presentation order within the session, from 1", **_COUNT)
    design_trial: int = _col("int", "Id of the trial in the canonical design", **_COUNT)
    reference: str = _col("fabric", "Fabric on platform 0 (the reference)")
    comparison_1: str = _col("fabric", "Fabric on platform 1 (leftmost comparison)")
    comparison_2: str = _col("fabric", "Fabric on platform 2")
    comparison_3: str = _col("fabric", "Fabric on platform 3")
    comparison_4: str = _col("fabric", "Fabric on platform 4 (rightmost comparison)")
    match_position: int = _col("int", "Platform (1-4) holding the reference's fabric", **_POSITION)


@dataclass(frozen=True)
class TrialRecord:
    """One completed trial, by a participant or a robot strategy run."""

    agent: str = _col("label", "Participant label or robot run agent label")
    agent_kind: str = _col("enum", "Who did the trial: a person, a robot run, or a simulated "
                           "(model-made) participant", levels=AGENT_KINDS)
    strategy: str | None = _col(
        "ident", "Robot acquisition strategy (n/a for humans)", nullable=True
    )
    matched_to: str | None = _col(
        "label", "Participant whose touch budget this robot trial used", nullable=True
    )
    session: str = _col("label", "Session label (ses-<label>) or robot run label")
    trial: int = _col("int", "Presentation order within the session, from 1", **_COUNT)
    design_trial: int | None = _col(
        "int", "Id of the trial in the canonical design", nullable=True, **_COUNT
    )
    reference: str = _col("fabric", "Fabric on platform 0 (the reference)")
    comparison_1: str = _col("fabric", "Fabric on platform 1")
    comparison_2: str = _col("fabric", "Fabric on platform 2")
    comparison_3: str = _col("fabric", "Fabric on platform 3")
    comparison_4: str = _col("fabric", "Fabric on platform 4")
    match_position: int = _col("int", "Platform (1-4) holding the reference's fabric", **_POSITION)
    response: int | None = _col("int", "Chosen platform (1-4)", nullable=True, **_POSITION)
    correct: int = _col("int", "1 if response == match_position else 0", **_BINARY)
    n_touches: int = _col("int", "Touches in the trial, the initial five included", minimum=0)
    response_time: float | None = _col(
        "float", "Time from trial start to the response", nullable=True, minimum=0, units="s"
    )


@dataclass(frozen=True)
class TouchRecord:
    """One touch: a human visit to an object, or one robot press.

    ``onset`` and ``duration`` come first, as BIDS asks of an events file; the files of
    earlier versions of the suite had them after ``agent, session, trial``, and still read.
    """

    onset: float = _col("float", "Start of the touch, in seconds from the start of its trial "
                        "(the trial column; not from the start of the session)", minimum=0,
                        units="s")
    duration: float = _col("float", "Length of the touch", minimum=0, units="s")
    agent: str = _col("label", "Participant label or robot run agent label")
    session: str = _col("label", "Session label or robot run label")
    trial: int = _col("int", "Trial (presentation order) the touch belongs to", **_COUNT)
    object: int = _col("int", "Touched object: 0 = reference, 1-4 = comparisons", **_OBJECT)
    source: str = _col("enum", "How the touch was recorded", levels={
        "live": "keyed live by the experimenter during the session (tart session)",
        "video": "coded afterwards from a video of the session (tart coding import)",
        "robot": "one press of the robot's tactile sensor"})
    force_n: float | None = _col(
        "float", "Robot on hardware: contact force when the tactile image was captured (n/a for "
        "human, synthetic and replay touches)", units="N", optional=True)
    peak_force_n: float | None = _col(
        "float", "Robot on hardware: largest contact force during the press (n/a for human, "
        "synthetic and replay touches)", units="N", optional=True)
    force_threshold_n: float | None = _col(
        "float", "Robot on hardware: the sampled contact force the press stopped at (n/a for "
        "human, synthetic and replay touches)", units="N", optional=True)
    depth_mm: float | None = _col(
        "float", "Robot on hardware: depth of the sensor below the calibrated contact at capture "
        "(negative: above it; n/a for human, synthetic and replay touches)", units="mm",
        optional=True)


@dataclass(frozen=True)
class RoundRecord:
    """The robot model's state after one round of a trial."""

    agent: str = _col("label", "Robot run agent label")
    trial: int = _col("int", "Trial (presentation order)", **_COUNT)
    round: int = _col("int", "Round: 0 = just after the initial five touches", minimum=0)
    n_touches: int = _col("int", "Touches so far, the initial five included", minimum=0)
    touched: int | None = _col(
        "int", "Object touched in this round (n/a in round 0)", nullable=True, **_OBJECT)
    prediction: int = _col("int", "Predicted match platform (argmax of p)", **_POSITION)
    p_1: float = _col("float", "Mean predicted probability of platform 1", minimum=0, maximum=1)
    p_2: float = _col("float", "Mean predicted probability of platform 2", minimum=0, maximum=1)
    p_3: float = _col("float", "Mean predicted probability of platform 3", minimum=0, maximum=1)
    p_4: float = _col("float", "Mean predicted probability of platform 4", minimum=0, maximum=1)
    var_1: float = _col("float", "MC-dropout variance score of platform 1", minimum=0)
    var_2: float = _col("float", "MC-dropout variance score of platform 2", minimum=0)
    var_3: float = _col("float", "MC-dropout variance score of platform 3", minimum=0)
    var_4: float = _col("float", "MC-dropout variance score of platform 4", minimum=0)
    entropy: float = _col("float", "Entropy of the mean prediction (nats)", minimum=0)
    correct: int = _col("int", "1 if prediction is the match platform", **_BINARY)
    compute_s: float | None = _col(
        "float", "This round's decision latency: the strategy's choice, the model update and "
        "the prediction (round 0: the initial update and prediction)", optional=True,
        minimum=0, units="s")


@dataclass(frozen=True)
class ClassifyRecord:
    """One evaluation of the supervised experiment (``tart robot classify``, the paper's Fig. 2).

    The record (``*_classify.tsv``, e.g. ``robot/classify/fig2_classify.tsv``) has
    one row per model, run, step and split; its JSON sidecar holds the settings the
    runs were made with, not column descriptions.
    """

    model: str = _col("ident", "Model name as tart robot classify knows it")
    run: int = _col("int", "Run (weights' initialisation), from 0", minimum=0)
    step: int = _col("int", "Training step of the evaluation (0 = before training)", minimum=0)
    split: str = _col("enum", "Touches evaluated: the training or the validation set",
                      levels={"train": "the touches the model was trained on",
                              "val": "the held-out validation touches"})
    accuracy: float = _col("float", "Share of the split's touches classified correctly",
                           minimum=0, maximum=1)


@dataclass(frozen=True)
class ParticipantRow:
    """One participant of a data folder (``participants.tsv``, BIDS), written by the suite.

    A lab may add its own columns (age, handedness, ...): the suite keeps them.
    """

    participant_id: str = _col("subject", "Participant: sub-<label>, the folder of their records")
    agent_kind: str | None = _col(
        "enum", "Who the participant is (n/a: a row the lab added, not recorded by tart)",
        nullable=True, levels={k: AGENT_KINDS[k] for k in ("human", "simulated")})
    screening: str | None = _col(
        "enum", "The screening of the participant's sessions (tart session): its record, and "
        "an override's reason, are in each session's _beh.json (Screening)", nullable=True,
        levels={"passed": "every recorded screening was passed",
                "overridden": "a screening was failed and the session run anyway, with a "
                              "reason"})


# --- cross-column rules -------------------------------------------------------------------

COMPARISONS = [f"comparison_{i}" for i in range(1, N_COMPARISONS + 1)]


def _match_holds_reference(frame: pd.DataFrame) -> tuple[pd.Series, str, str]:
    layout = frame[COMPARISONS].to_numpy(dtype=object)
    positions = frame["match_position"].to_numpy(dtype=np.int64)
    chosen = layout[np.arange(len(frame)), positions - 1]
    bad = chosen != frame["reference"].to_numpy(dtype=object)
    return pd.Series(bad, index=frame.index), "match_position", (
        "the comparison at match_position is not the reference's fabric"
    )


def _one_match_only(frame: pd.DataFrame) -> tuple[pd.Series, str, str]:
    layout = frame[COMPARISONS].to_numpy(dtype=object)
    hits = (layout == frame["reference"].to_numpy(dtype=object)[:, None]).sum(axis=1)
    return pd.Series(hits > 1, index=frame.index), "reference", (
        "the reference's fabric lies on more than one comparison platform"
    )


def _correct_matches_response(frame: pd.DataFrame) -> tuple[pd.Series, str, str]:
    response = frame["response"].astype("float64").to_numpy()
    expected = np.where(np.isnan(response), 0, response == frame["match_position"].to_numpy())
    bad = expected.astype(np.int64) != frame["correct"].to_numpy(dtype=np.int64)
    message = "does not equal (response == match_position)"
    return pd.Series(bad, index=frame.index), "correct", message


PARTICIPANT_KINDS = ("human", "simulated")
"""Agent kinds that are participants (people, or model-made stand-ins for them)."""


def _strategy_by_kind(frame: pd.DataFrame) -> tuple[pd.Series, str, str]:
    participant = np.isin(frame["agent_kind"].to_numpy(dtype=object), PARTICIPANT_KINDS)
    has_strategy = frame["strategy"].notna().to_numpy()
    bad = participant == has_strategy
    return pd.Series(bad, index=frame.index), "strategy", (
        "must be n/a for a (simulated) participant and set for a robot"
    )


def _humans_are_not_matched(frame: pd.DataFrame) -> tuple[pd.Series, str, str]:
    participant = np.isin(frame["agent_kind"].to_numpy(dtype=object), PARTICIPANT_KINDS)
    bad = participant & frame["matched_to"].notna().to_numpy()
    return pd.Series(bad, index=frame.index), "matched_to", (
        "must be n/a for a (simulated) participant")


def _probabilities_sum_to_one(frame: pd.DataFrame) -> tuple[pd.Series, str, str]:
    total = frame[[f"p_{i}" for i in range(1, N_COMPARISONS + 1)]].to_numpy(dtype=float).sum(1)
    bad = np.abs(total - 1.0) > 1e-3
    return pd.Series(bad, index=frame.index), "p_1", "p_1..p_4 must sum to 1 (within 0.001)"


DESIGN = TableSchema("design", "design", DesignRow, ("participant", "trial"),
                     (_match_holds_reference, _one_match_only))
TRIALS = TableSchema("trials", "beh", TrialRecord, ("agent", "session", "trial"),
                     (_match_holds_reference, _one_match_only, _correct_matches_response,
                      _strategy_by_kind, _humans_are_not_matched),
                     bids_fields=(("TaskName", TASK),
                                  ("TaskDescription", TASK_DESCRIPTION)))
TOUCHES = TableSchema("touches", "events", TouchRecord, (), former_orders=(
    ("agent", "session", "trial", "onset", "duration", "object", "source", "force_n",
     "peak_force_n", "force_threshold_n", "depth_mm"),))
ROUNDS = TableSchema("rounds", "rounds", RoundRecord, ("agent", "trial", "round"),
                     (_probabilities_sum_to_one,))

SCHEMAS: dict[str, TableSchema] = {s.name: s for s in (DESIGN, TRIALS, TOUCHES, ROUNDS)}

PARTICIPANTS = TableSchema("participants", "participants", ParticipantRow, ("participant_id",))
"""The data folder's ``participants.tsv`` (:mod:`protocols.dataset` keeps it). Not in
:data:`SCHEMAS`: it is one file per data folder, not a record of trials."""

CLASSIFY = TableSchema("classify", "classify", ClassifyRecord, ("model", "run", "step", "split"))
"""The supervised experiment's record: read with ``read_table(path, CLASSIFY)``. Not in
:data:`SCHEMAS` (so :func:`protocols.find_records` does not list it): it belongs to no
trial, and its sidecar is a settings file, not a column description."""

CLASSIFY_SUFFIX = f"_{CLASSIFY.suffix}.tsv"
"""File ending of the supervised experiment's record (``tart robot classify``: Fig. 2)."""
CLASSIFY_COLUMNS = tuple(CLASSIFY.column_names)
"""Columns of the supervised experiment's record: one row per model, run, step and split
(``train`` or ``val``), with that split's accuracy (those of :data:`CLASSIFY`)."""


# --- records <-> frames -------------------------------------------------------------------

def records_to_frame(records: list[Any], schema: TableSchema) -> pd.DataFrame:
    """Turn a list of record dataclasses (or dicts) into a frame with the schema's columns."""
    names = schema.column_names
    rows = [r if isinstance(r, dict) else {n: getattr(r, n) for n in names} for r in records]
    frame = pd.DataFrame(rows, columns=names)
    return frame


def _plain(value: Any) -> Any:
    if value is None or value is pd.NA:
        return None
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def records_from_frame(frame: pd.DataFrame, schema: TableSchema) -> list[Any]:
    """Turn a validated frame back into record dataclasses (``None`` for n/a)."""
    names = schema.column_names
    out = []
    for row in frame[names].itertuples(index=False, name=None):
        out.append(schema.record_type(*(_plain(v) for v in row)))
    return out
