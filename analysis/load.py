"""Finding and joining the records under a data folder.

Every analysis starts from three tidy frames — trials, touches and rounds — read
with :func:`protocols.find_records` and :func:`protocols.read_table`, plus the
columns the analysis needs to treat a participant and a robot strategy alike:

``group``
    ``"humans"`` for a human trial, ``"simulated"`` for a simulated (model-made)
    participant's, the robot's ``strategy`` otherwise. Simulated participants
    are participants everywhere (robots are matched to them, they are paired in
    the tests) but never pooled with humans: their own group and label,
    "Simulated participants".
``configuration``
    For a robot trial, the ``configuration`` key of its trials file's JSON
    sidecar (top level, or inside ``Provenance``); ``"default"`` when the
    sidecar has none. Humans have ``n/a``. This is how a sweep (Table I) is
    told apart: one robot run (one ``*_beh.tsv``) per configuration and
    strategy, its sidecar naming the configuration.
``participant``
    The participant a trial belongs to: the agent for a (simulated) participant,
    ``matched_to``
    for a matched robot trial (``n/a`` for an unmatched one).
``unit``
    What "across agents" means for a standard deviation: a participant for
    humans; for a robot, the run (``agent``) and, for a matched run, the
    participant it was matched to — so a strategy matched to ten participants
    has ten units, like the humans (the paper's Table II does this).

The *comparison set* is what the human–robot comparisons (Table II, Jensen–
Shannon, most-touched object, confusion, statistics) use: all human trials plus
the robot trials of the *main configuration* — by default the most common
configuration among matched robot trials (among all robot trials if none is
matched) — keeping only the matched ones when that configuration has any.

The *sweep set* is what Table I and the learning curves use: the robot trials
that are not matched to a participant (runs made for the robot experiment and
its ablations), or every robot trial when all are matched.

The *strategy order* (:attr:`Records.strategies`) is the order every table and
figure gives the strategies (:func:`analysis.groups.group_order`). It is read
from the records, never from a list here: each robot run's trials sidecar, in
file order, may name its experiment's strategies in order — ``strategies`` in
``Provenance``, or else the ``strategies`` of the protocol file its
``protocol`` key names (read where it was, or beside the data folder, e.g. a
moved ``tart demo`` folder); a strategy named nowhere follows in order of first
appearance in the trials records.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from analysis.groups import PARTICIPANT_KINDS, first_appearance, is_participant
from analysis.sources import select_touch_source
from protocols import (
    ROUNDS,
    TOUCHES,
    TRIALS,
    RecordError,
    TartError,
    find_records,
    read_sidecar,
    read_table,
)
from protocols.records import INITIAL_TOUCHES
from protocols.tsv import parse_table

__all__ = [
    "SIMULATED_RULES",
    "Records",
    "comparison_set",
    "drop_replayed_trials",
    "load_records",
    "prepare_trials",
    "split_budgets",
    "strategy_order",
    "sweep_set",
]

DEFAULT_CONFIGURATION = "default"


@dataclass
class Records:
    """The records of a data folder, joined and checked.

    ``trials`` has the trials columns plus ``group``, ``configuration``,
    ``participant``, ``unit``, ``file`` and ``row`` (where the trial was read);
    ``touches`` and ``rounds`` keep their columns and only rows that belong to a
    trial in ``trials`` — ``touches`` only the one source per trial that
    ``touch_rule`` picks (:func:`analysis.sources.select_touch_source`), whose
    choice per trial is ``touch_sources``; ``notes`` says what was left out and why;
    ``strategies`` is the strategy order (see the module docstring).
    """

    trials: pd.DataFrame
    touches: pd.DataFrame
    rounds: pd.DataFrame
    notes: list[str] = field(default_factory=list)
    files: dict[str, list[Path]] = field(default_factory=dict)
    touch_sources: pd.DataFrame = field(default_factory=pd.DataFrame)
    touch_rule: str = "prefer-video"
    strategies: tuple[str, ...] = ()


def _provenance(sidecar: dict[str, Any]) -> dict[str, Any]:
    provenance = sidecar.get("Provenance")
    return provenance if isinstance(provenance, dict) else {}


def _configuration(path: Path, sidecar: dict[str, Any]) -> str:
    value = sidecar.get("configuration")
    if value is None:
        value = _provenance(sidecar).get("configuration")
    if value is None:
        return DEFAULT_CONFIGURATION
    if not isinstance(value, (str, int, float)) or isinstance(value, bool) or str(value) == "":
        raise RecordError([f"{path.with_suffix('.json')}: 'configuration' must be a short "
                           f"text label, not {value!r}"])
    return str(value)


def _budget(path: Path, sidecar: dict[str, Any]) -> int | None:
    value = _provenance(sidecar).get("budget")
    if value is None:
        return None
    if not isinstance(value, int) or isinstance(value, bool) or value < INITIAL_TOUCHES:
        raise RecordError([f"{path.with_suffix('.json')}: 'budget' must be a whole number of "
                           f"touches >= {INITIAL_TOUCHES}, not {value!r}"])
    return value


def _trajectories(sidecar: dict[str, Any], trials: pd.Series) -> pd.Series:
    """Each robot trial's trajectory id from its run's sidecar (``n/a`` when not recorded)."""
    ids = _provenance(sidecar).get("trajectories")
    if not isinstance(ids, dict):
        return pd.Series(pd.array([pd.NA] * len(trials), dtype="string"), index=trials.index)
    return pd.Series(pd.array([ids.get(str(int(t))) for t in trials], dtype="string"),
                     index=trials.index)


def _strategy_names(values: object) -> list[str] | None:
    """Names of a ``strategies`` list (a name, or a mapping with a ``name``); None if malformed."""
    if not isinstance(values, list):
        return None
    names = []
    for value in values:
        name = value.get("name") if isinstance(value, dict) else value
        if not isinstance(name, str) or not name:
            return None
        names.append(name)
    return names


def _protocol_strategies(named: object, root: Path, cache: dict[Path, list[str]]) -> list[str]:
    """The ``strategies`` of the protocol file a sidecar names (empty when it cannot be read).

    Looked for where it was recorded, then by its file name in the data folder and
    beside it. Only an order is taken from it, so an unreadable file is skipped.
    """
    if not isinstance(named, str) or not named:
        return []
    recorded = Path(named)
    for path in (recorded, root / recorded.name, root.parent / recorded.name):
        if path in cache:
            return cache[path]
        if path.is_file():
            import yaml

            from protocols.safe_yaml import load_yaml, read_yaml_text

            try:  # bounded: the path is one a sidecar names, the file may be anyone's
                spec = load_yaml(read_yaml_text(path))
            except (OSError, UnicodeDecodeError, yaml.YAMLError):
                spec = None
            names = _strategy_names(spec.get("strategies")) if isinstance(spec, dict) else None
            cache[path] = names or []
            return cache[path]
    return []


def _declared_strategies(path: Path, sidecar: dict[str, Any], root: Path,
                         cache: dict[Path, list[str]]) -> list[str]:
    provenance = _provenance(sidecar)
    if "strategies" in provenance:
        names = _strategy_names(provenance["strategies"])
        if names is None:
            raise RecordError([f"{path.with_suffix('.json')}: 'strategies' must be a list of "
                               f"strategy names, not {provenance['strategies']!r}"])
        return names
    return _protocol_strategies(provenance.get("protocol"), root, cache)


def strategy_order(declared: list[str], trials: pd.DataFrame) -> tuple[str, ...]:
    """The strategies of ``trials`` in order: those ``declared`` first, then as first met.

    Parameters
    ----------
    declared : list of str
        Strategy names in the order the records' sidecars (or protocols) give.
    trials : pandas.DataFrame
        Trials with ``strategy`` (budget suffixes, ``variance@9``, are dropped).

    Returns
    -------
    tuple of str
        Every strategy of ``trials`` once (and only those).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"strategy": pd.array([pd.NA, "yoto", "eig", "variance@9"],
    ...                                        dtype="string")})
    >>> strategy_order(["variance", "entropy", "yoto"], t)
    ('variance', 'yoto', 'eig')
    """
    present = [s.partition("@")[0] for s in first_appearance(trials["strategy"])]
    return tuple(s for s in dict.fromkeys([*declared, *present]) if s in set(present))


def drop_replayed_trials(trials: pd.DataFrame) -> tuple[pd.DataFrame, int]:
    """Count each robot trajectory once per configuration and strategy.

    Two robot trials with the same trajectory id (the run's sidecar records one
    per trial: a hash of its seeds, layout and strategy) replay each other: they
    are one sample, not two. Every such repeat after the first is dropped, so
    group sizes, SDs, intervals and tests count independent evidence only.
    Returns the kept trials and the number dropped.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent_kind": ["robot"] * 3, "configuration": ["c"] * 3,
    ...                   "strategy": ["yoto"] * 3, "trajectory": ["a", "a", "b"]})
    >>> kept, dropped = drop_replayed_trials(t)
    >>> len(kept), dropped
    (2, 1)
    """
    if "trajectory" not in trials:
        return trials, 0
    robot = (trials["agent_kind"] == "robot") & trials["trajectory"].notna()
    keys = trials.loc[robot, ["configuration", "strategy", "trajectory"]].astype(str)
    repeat = keys.duplicated(keep="first")
    drop = repeat[repeat].index
    return trials.drop(index=drop), len(drop)


def split_budgets(trials: pd.DataFrame) -> pd.DataFrame:
    """Name a robot strategy's runs by budget when one configuration holds several budgets.

    A protocol with ``budgets: [7, 9]`` writes one run per strategy and budget;
    pooling them would report a mix of budgets as one strategy. Such runs get
    the strategy ``<strategy>@<budget>`` (e.g. ``variance@9``) so every table
    keeps them apart. Runs without a budget (matched runs) are left as they are.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent_kind": ["robot"] * 3,
    ...                   "strategy": pd.array(["variance", "variance", "yoto"], dtype="string"),
    ...                   "configuration": pd.array(["c"] * 3, dtype="string"),
    ...                   "budget": pd.array([7, 9, 5], dtype="Int64")})
    >>> split_budgets(t)["strategy"].tolist()
    ['variance@7', 'variance@9', 'yoto']
    """
    if "budget" not in trials or trials["budget"].isna().all():
        return trials
    out = trials.copy()
    robot = (out["agent_kind"] == "robot") & out["budget"].notna()
    keys = out.loc[robot, ["configuration", "strategy"]].astype(str).agg("|".join, axis=1)
    several = out.loc[robot, "budget"].groupby(keys).transform("nunique") > 1
    rows = several[several].index
    out.loc[rows, "strategy"] = (out.loc[rows, "strategy"].astype(str) + "@"
                                 + out.loc[rows, "budget"].astype(int).astype(str))
    return out


def prepare_trials(trials: pd.DataFrame, configuration: str | None = None) -> pd.DataFrame:
    """Add ``group``, ``configuration``, ``participant`` and ``unit`` to a trials frame.

    ``configuration`` fills robot rows that have none yet (default ``"default"``).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent": ["01", "var"], "agent_kind": ["human", "robot"],
    ...                   "strategy": pd.array([pd.NA, "variance"], dtype="string"),
    ...                   "matched_to": pd.array([pd.NA, "01"], dtype="string")})
    >>> prepare_trials(t)[["group", "participant", "unit"]].values.tolist()
    [['humans', '01', '01'], ['variance', '01', 'var:01']]
    """
    out = trials.copy()
    kind = out["agent_kind"].astype(object)
    human = is_participant(out)
    agent = out["agent"].astype("string")
    matched = out["matched_to"].astype("string")
    out["group"] = pd.array(np.where(human, kind.map(PARTICIPANT_KINDS),
                                     out["strategy"].astype(object)), dtype="string")
    if "configuration" not in out:
        out["configuration"] = pd.array([pd.NA] * len(out), dtype="string")
    conf = out["configuration"].astype("string")
    conf = conf.where(human | conf.notna(), configuration or DEFAULT_CONFIGURATION)
    out["configuration"] = conf.where(~human, pd.NA)
    out["participant"] = agent.where(human, matched)
    robot_unit = (agent + ":" + matched).fillna(agent)
    out["unit"] = agent.where(human, robot_unit)
    return out


def _text_rows(path: Path) -> tuple[tuple[str, ...], list[list[str]]] | None:
    """A TSV's header and rows as text, or None when it is not plain well-formed TSV."""
    try:
        lines = path.read_bytes().decode("utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or not lines[0].strip():
        return None
    header = tuple(lines[0].split("\t"))
    rows = [line.split("\t") for line in lines[1:] if line.strip()]
    if any(len(cells) != len(header) for cells in rows):
        return None
    return header, rows


def _read_all(paths: list[Path], schema) -> list[pd.DataFrame]:
    """Each file's rows, typed and checked as :func:`protocols.read_table` checks them.

    The files that share a header are checked together, in one
    :func:`protocols.tsv.parse_table` call: hundreds of small robot files read in
    one pass instead of hundreds. Should any file hold a fault, every file is read
    alone with :func:`protocols.read_table`, so the error names its file, row and
    column exactly as it would have.
    """
    texts = [_text_rows(path) for path in paths]
    typed: list[pd.DataFrame | None] = [None] * len(paths)
    headers: dict[tuple[str, ...], list[int]] = {}
    try:
        if any(t is None for t in texts):
            raise RecordError(["a file is not plain TSV"])
        for i, (header, _) in enumerate(texts):
            headers.setdefault(header, []).append(i)
        for header, members in headers.items():
            rows = [cells for i in members for cells in texts[i][1]]
            frame = parse_table(pd.DataFrame(rows, columns=list(header), dtype=object), schema)
            start = 0
            for i in members:
                n = len(texts[i][1])
                typed[i] = frame.iloc[start:start + n].reset_index(drop=True)
                start += n
    except RecordError:
        typed = [read_table(path, schema) for path in paths]
    frames = []
    for path, frame in zip(paths, typed, strict=True):
        frame["file"] = str(path)
        frame["row"] = np.arange(2, len(frame) + 2)
        frames.append(frame)
    return frames


def _empty(schema) -> pd.DataFrame:
    return pd.DataFrame({c: pd.Series([], dtype=object) for c in schema.column_names})


SIMULATED_RULES: tuple[str, ...] = ("include", "exclude", "only")


def load_records(root: str | Path, touches: str = "prefer-video",
                 simulated: str = "include") -> Records:
    """Read every record under ``root`` and join them.

    Parameters
    ----------
    root : path
        Data folder, searched recursively.
    touches : {"prefer-video", "video", "live"}
        Which touch source every touch-based number uses, per trial
        (:func:`analysis.sources.select_touch_source`).
    simulated : {"include", "exclude", "only"}
        Simulated participants: analysed beside the humans (in their own group),
        left out, or the only participants kept (human trials left out). Robot
        runs are kept either way.

    Raises :class:`protocols.TartError` when there is nothing to analyse or a
    record is malformed (naming the file, row and column). Touches or rounds of
    a trial with no completed trial record (a session cut short) are left out
    with a note; those of a trial left out on purpose (by ``simulated``, or as a
    replayed trajectory) go with it, under that trial's note.
    """
    if simulated not in SIMULATED_RULES:
        raise TartError(f"simulated {simulated!r} is not one of {', '.join(SIMULATED_RULES)}")
    root = Path(root)
    if not root.is_dir():
        raise TartError(f"{root}: no such data folder")
    files = find_records(root)
    if not files["trials"]:
        raise TartError(f"{root}: no trials records (*_beh.tsv) found under this folder")
    frames = []
    raised: set[tuple[str, int]] = set()  # (participant, trial) whose robot budget was raised
    raised_rows = 0
    declared: list[str] = []
    protocols: dict[Path, list[str]] = {}
    for path, frame in zip(files["trials"], _read_all(files["trials"], TRIALS), strict=True):
        robot = frame["agent_kind"] == "robot"
        if not robot.any():
            frame["configuration"] = pd.array([pd.NA] * len(frame), dtype="string")
            frame["budget"] = pd.array([pd.NA] * len(frame), dtype="Int64")
            frame["trajectory"] = pd.array([pd.NA] * len(frame), dtype="string")
            frames.append(frame)
            continue
        sidecar = read_sidecar(path)
        for t in _provenance(sidecar).get("raised_budgets", []) or []:
            rows = frame[robot & (frame["trial"] == int(t))]
            raised_rows += len(rows)
            raised.update((str(m), int(t)) for m in rows["matched_to"].dropna())
        frame["configuration"] = pd.array(
            np.where(robot, _configuration(path, sidecar), None), dtype="string")
        frame["budget"] = pd.array(np.where(robot, _budget(path, sidecar), None), dtype="Int64")
        frame["trajectory"] = _trajectories(sidecar, frame["trial"])
        declared += _declared_strategies(path, sidecar, root, protocols)
        frames.append(frame)
    trials = pd.concat(frames, ignore_index=True)
    _check_participant_labels(trials)
    key = ["agent", "session", "trial"]
    notes: list[str] = []
    left_out = []  # trials left out on purpose: their touches and rounds go with them
    drop = {"exclude": "simulated", "only": "human"}.get(simulated)
    if drop is not None and (trials["agent_kind"] == drop).any():
        gone = trials["agent_kind"] == drop
        what = "simulated-participant" if drop == "simulated" else "human"
        notes.append(f"{int(gone.sum())} {what} trial(s) left out (--simulated {simulated}).")
        left_out.append(trials.loc[gone, key])
        trials = trials[~gone].reset_index(drop=True)
        if trials.empty:
            raise TartError(f"{root}: no trials left after --simulated {simulated}")
    trials = split_budgets(trials)
    if raised:
        notes.append(f"{len(raised)} participant trial(s) had fewer than {INITIAL_TOUCHES} "
                     f"touches: the {raised_rows} robot trial(s) matched to them ran at budget "
                     f"{INITIAL_TOUCHES} (the initial touches: every object once)")
    kept, replayed = drop_replayed_trials(trials)
    if replayed:
        notes.append(f"{replayed} robot trial(s) replay a trajectory already counted (same "
                     "seeds, layout and strategy: runs copied from one another) and are "
                     "counted once")
        left_out.append(trials.loc[trials.index.difference(kept.index), key])
    trials = kept
    dup = trials.duplicated(key, keep="first")
    if dup.any():
        row = trials[dup].iloc[0]
        first = trials[(trials[key] == row[key]).all(axis=1)].iloc[0]
        raise RecordError([f"{row['file']}: row {row['row']}: trial agent={row['agent']}, "
                           f"session={row['session']}, trial={row['trial']} is also in "
                           f"{first['file']} (row {first['row']})"])
    robot = trials[trials["agent_kind"] == "robot"]
    dup = robot.duplicated(["agent", "trial"], keep="first")
    if dup.any() and files["rounds"]:
        row = robot[dup].iloc[0]
        raise RecordError([f"{row['file']}: row {row['row']}: robot agent {row['agent']} has "
                           f"trial {row['trial']} in two sessions, so its rounds (keyed by "
                           f"agent and trial) cannot be joined"])
    trials = prepare_trials(trials)
    gone = pd.concat(left_out, ignore_index=True) if left_out else trials[key].iloc[:0]

    every_touch = _join_children(files["touches"], TOUCHES, trials, key, "touches", notes, root,
                                 gone)
    chosen, sources = select_touch_source(every_touch, touches)
    rounds = _join_children(files["rounds"], ROUNDS, trials[trials["agent_kind"] == "robot"],
                            ["agent", "trial"], "rounds", notes, root, gone)
    return Records(trials=trials, touches=chosen.reset_index(drop=True), rounds=rounds,
                   notes=notes, files=files, touch_sources=sources, touch_rule=touches,
                   strategies=strategy_order(declared, trials))


def _check_participant_labels(trials: pd.DataFrame) -> None:
    """A label that is both a human's and a simulated participant's makes matching ambiguous."""
    kinds = trials[trials["agent_kind"].isin(list(PARTICIPANT_KINDS))].groupby(
        "agent")["agent_kind"].nunique()
    both = sorted(str(a) for a in kinds.index[kinds > 1])
    if both:
        first = trials[trials["agent"] == both[0]].iloc[0]
        raise RecordError([f"{first['file']}: participant label {both[0]!r} is used by a human "
                           "and by a simulated participant; give the simulated ones another "
                           "prefix (tart simulate participants --prefix)"])


def _join_children(paths: list[Path], schema, trials: pd.DataFrame, key: list[str],
                   what: str, notes: list[str], root: Path,
                   left_out: pd.DataFrame) -> pd.DataFrame:
    frames = _read_all(paths, schema)
    if not frames:
        return _empty(schema).assign(file=pd.Series([], dtype=object),
                                     row=pd.Series([], dtype=np.int64))
    table = pd.concat(frames, ignore_index=True)
    mine = pd.MultiIndex.from_frame(table[key].astype(object))
    if len(left_out):
        with_trial = mine.isin(pd.MultiIndex.from_frame(left_out[key].astype(object)))
        table, mine = table[~with_trial].reset_index(drop=True), mine[~with_trial]
    known = pd.MultiIndex.from_frame(trials[key].astype(object))
    orphan = ~mine.isin(known)
    if orphan.any():
        for file, part in table[orphan].groupby("file", sort=True):
            shown = Path(file).relative_to(root).as_posix()
            notes.append(f"{len(part)} {what} row(s) in {shown} belong to no completed trial "
                         f"(first: row {int(part['row'].iloc[0])}); left out")
        table = table[~orphan].reset_index(drop=True)
    return table


def comparison_set(trials: pd.DataFrame, configuration: str | None = None
                   ) -> tuple[pd.DataFrame, str | None]:
    """The trials the human–robot comparisons use, and the main configuration.

    See the module docstring for the rule. Returns ``(trials, configuration)``;
    the configuration is ``None`` when there are no robot trials.

    Examples
    --------
    >>> import pandas as pd
    >>> t = prepare_trials(pd.DataFrame({
    ...     "agent": ["01", "v", "v", "w"], "agent_kind": ["human", "robot", "robot", "robot"],
    ...     "strategy": pd.array([pd.NA, "variance", "variance", "variance"], dtype="string"),
    ...     "matched_to": pd.array([pd.NA, "01", pd.NA, pd.NA], dtype="string"),
    ...     "configuration": pd.array([pd.NA, "a", "a", "b"], dtype="string")}))
    >>> kept, conf = comparison_set(t)
    >>> conf, kept["agent"].tolist()
    ('a', ['01', 'v'])
    """
    human = pd.Series(is_participant(trials), index=trials.index)
    robot = trials[~human]
    if robot.empty:
        return trials[human], None
    if configuration is None:
        matched = robot[robot["matched_to"].notna()]
        pool = matched if not matched.empty else robot
        counts = pool["configuration"].astype(object).value_counts()
        best = counts.max()
        configuration = sorted(str(c) for c in counts.index[counts == best])[0]
    elif configuration not in set(robot["configuration"].astype(object)):
        known = ", ".join(sorted(set(robot["configuration"].astype(object))))
        raise TartError(f"configuration {configuration!r} is not in the records "
                        f"(they have: {known})")
    chosen = robot[robot["configuration"] == configuration]
    if chosen["matched_to"].notna().any():
        chosen = chosen[chosen["matched_to"].notna()]
    return pd.concat([trials[human], chosen]), configuration


def sweep_set(trials: pd.DataFrame) -> pd.DataFrame:
    """The robot trials Table I and the learning curves use (see the module docstring).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent_kind": ["human", "robot", "robot"],
    ...                   "matched_to": pd.array([pd.NA, "01", pd.NA], dtype="string")})
    >>> sweep_set(t).index.tolist()
    [2]
    """
    robot = trials[trials["agent_kind"] == "robot"]
    free = robot[robot["matched_to"].isna()]
    return free if not free.empty else robot
