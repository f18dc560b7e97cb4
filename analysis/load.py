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

``site``
    The data folder a trial was read from, by its label (:func:`data_sites`: the
    folder's name, or the name given with it). Several folders are one analysis
    of a multi-site study: each is read as a folder alone would be, and when there
    are two or more every ``agent`` and ``matched_to`` is qualified by its site
    (``siteA/01``), so two sites' participants that share a label are two people,
    and a site's robot runs are matched to its own participants only. One folder
    keeps its labels as they are.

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

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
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
from protocols.records import COMPARISONS, INITIAL_TOUCHES
from protocols.tsv import parse_table

__all__ = [
    "SIMULATED_RULES",
    "SITE_SEPARATOR",
    "Records",
    "comparison_set",
    "data_sites",
    "drop_replayed_trials",
    "layouts",
    "load_records",
    "prepare_trials",
    "split_budgets",
    "strategy_order",
    "sweep_set",
]

DEFAULT_CONFIGURATION = "default"
SITE_SEPARATOR = "/"
"""Between a site and an agent's label in a qualified agent (``siteA/01``); a label never
holds it (labels are letters and digits), nor does a site (:data:`SITE_LABEL`)."""
SITE_LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
"""What a site label may be: a folder's name or the ``NAME`` of ``NAME=PATH``."""


@dataclass
class Records:
    """The records of a data folder, joined and checked.

    ``trials`` has the trials columns plus ``group``, ``configuration``,
    ``participant``, ``unit``, ``file`` and ``row`` (where the trial was read);
    ``touches`` and ``rounds`` keep their columns and only rows that belong to a
    trial in ``trials`` — ``touches`` only the one source per trial that
    ``touch_rule`` picks (:func:`analysis.sources.select_touch_source`), whose
    choice per trial is ``touch_sources``; ``notes`` says what was left out and why;
    ``strategies`` is the strategy order (see the module docstring); ``sites`` the data
    folders by site label, in the order given.
    """

    trials: pd.DataFrame
    touches: pd.DataFrame
    rounds: pd.DataFrame
    notes: list[str] = field(default_factory=list)
    files: dict[str, list[Path]] = field(default_factory=dict)
    touch_sources: pd.DataFrame = field(default_factory=pd.DataFrame)
    touch_rule: str = "prefer-video"
    strategies: tuple[str, ...] = ()
    sites: dict[str, Path] = field(default_factory=dict)

    @property
    def multi_site(self) -> bool:
        """Whether the records come from two or more data folders (sites)."""
        return len(self.sites) > 1


DataFolders = str | Path | Sequence[str | Path] | Mapping[str, str | Path]
"""One data folder, several (each a site named by its folder), or site label → folder."""


def data_sites(data: DataFolders) -> dict[str, Path]:
    """The data folders of one analysis, by site label, in the order given.

    Parameters
    ----------
    data : path, sequence of paths, or mapping
        One folder; several, each labelled by its folder's name; or site label →
        folder.

    Returns
    -------
    dict
        Site label → folder.

    Raises :class:`protocols.TartError` when a label is not a label (letters, digits,
    ``-`` and ``_``), two folders have one label, a folder is given twice or lies
    inside another (its records would be read twice), or a folder does not exist.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ("lab-a", "lab-b"): (root / name).mkdir()
    >>> list(data_sites([root / "lab-a", root / "lab-b"]))
    ['lab-a', 'lab-b']
    >>> list(data_sites({"A": root / "lab-a"}))
    ['A']
    """
    if isinstance(data, Mapping):
        given = [(str(k), Path(v), True) for k, v in data.items()]
    elif isinstance(data, (str, Path)):
        given = [(Path(data).resolve().name, Path(data), False)]
    else:
        given = [(Path(d).resolve().name, Path(d), False) for d in data]
    if not given:
        raise TartError("no data folder given")
    sites: dict[str, Path] = {}
    for label, folder, named in given:
        if not folder.is_dir():
            raise TartError(f"{folder}: no such data folder")
        if len(given) > 1 or named:
            if not SITE_LABEL.fullmatch(label):
                whose = "the site label" if named else "the folder's name, the site label,"
                raise TartError(f"{folder}: {whose} {label!r} is not a label (letters, digits, "
                                "'-' and '_'); name the site: NAME=PATH")
            if label in sites:
                raise TartError(f"{folder}: site {label!r} is also {sites[label]}; give each "
                                "site its own label: NAME=PATH")
        for other in sites.values():
            a, b = folder.resolve(), other.resolve()
            if a == b or a.is_relative_to(b) or b.is_relative_to(a):
                raise TartError(f"{folder}: overlaps {other} (a folder is read with every "
                                "folder under it): give each site's folder once")
        sites[label] = folder
    return sites


def qualified(site: str, labels: pd.Series) -> pd.Series:
    """Agent labels of one site qualified by it (``site/label``); missing values stay missing.

    Examples
    --------
    >>> qualified("A", pd.Series(["01", None], dtype="string")).tolist()
    ['A/01', <NA>]
    """
    return (site + SITE_SEPARATOR + labels.astype("string")).astype("string")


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


_OTHER_BREAKS = re.compile("[\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029\ufeff\x00]")
"""Characters :meth:`str.splitlines` breaks a line at (besides ``\\n``), a BOM and NUL
(where a C reader may stop): a file holding one is read line by line by
:func:`protocols.read_table`, as the suite's files never hold them."""
_BLANK_LINE = re.compile(r"^[^\S\n]*\n", re.MULTILINE)
"""A line of blanks (or none) before its end: :func:`protocols.read_table` skips it."""


def _text_body(path: Path) -> tuple[tuple[str, ...], str, int] | None:
    """A TSV's header, the text of its rows and their number, or None unless it is plain.

    Plain: UTF-8, lines ending in ``\\n``, a header of distinct names, no line of
    blanks (every row's length is checked when the rows are parsed). Anything else is
    left to :func:`protocols.read_table`, which names the fault.
    """
    try:
        text = path.read_bytes().decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    first, _, body = text.partition("\n")
    header = tuple(first.split("\t"))
    if (not first.strip() or _OTHER_BREAKS.search(text) or _BLANK_LINE.search(body)
            or len(set(header)) != len(header)):
        return None
    if body and not body.endswith("\n"):
        body += "\n"
    return header, body, body.count("\n")


def _text_cells(header: tuple[str, ...], bodies: list[str], rows: int) -> pd.DataFrame:
    """The cells of rows that share ``header``, as text, parsed at once by pandas' C reader;
    :class:`protocols.RecordError` when a row is not as long as the header."""
    import csv
    import io

    text = "\t".join(header) + "\n" + "".join(bodies)
    try:
        frame = pd.read_csv(io.StringIO(text), sep="\t", dtype=object, header=0,
                            keep_default_na=False, na_filter=False, quoting=csv.QUOTE_NONE,
                            skip_blank_lines=False, engine="c")
    except (ValueError, pd.errors.ParserError):
        raise RecordError(["a row longer than its header"]) from None
    if (tuple(frame.columns) != header or len(frame) != rows
            or frame.isna().to_numpy().any()):  # a short row: pandas fills it with NaN
        raise RecordError(["a row shorter than its header"])
    return frame


def _read_all(paths: list[Path], schema) -> list[pd.DataFrame]:
    """Each file's rows, typed and checked as :func:`protocols.read_table` checks them.

    The files that share a header are read and checked together, in one
    :func:`pandas.read_csv` and one :func:`protocols.tsv.parse_table` call:
    hundreds of small robot files read in one pass instead of hundreds. A key is
    unique within its file, as :func:`protocols.read_table` checks it (two sites' runs
    of one strategy share their keys, and so may two runs of one folder). Should any
    file hold a fault, every file is read alone with :func:`protocols.read_table`,
    so the error names its file, row and column exactly as it would have.
    """
    texts = [_text_body(path) for path in paths]
    typed: list[pd.DataFrame | None] = [None] * len(paths)
    headers: dict[tuple[str, ...], list[int]] = {}
    unkeyed = replace(schema, key=())
    try:
        if any(t is None for t in texts):
            raise RecordError(["a file is not plain TSV"])
        for i, (header, _, _) in enumerate(texts):
            headers.setdefault(header, []).append(i)
        for header, members in headers.items():
            sizes = [texts[i][2] for i in members]
            cells = _text_cells(header, [texts[i][1] for i in members], sum(sizes))
            frame = parse_table(cells, unkeyed)
            if schema.key:
                own = frame[list(schema.key)].assign(_file=np.repeat(np.arange(len(sizes)),
                                                                     sizes))
                if own.duplicated().any():
                    raise RecordError(["a key twice in one file"])
            start = 0
            for i, n in zip(members, sizes, strict=True):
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


def load_records(root: DataFolders, touches: str = "prefer-video",
                 simulated: str = "include") -> Records:
    """Read every record under ``root`` and join them.

    Parameters
    ----------
    root : path, sequence of paths, or mapping
        Data folder, searched recursively; or several, one per site (a sequence,
        each labelled by its folder's name, or site label → folder; see
        :func:`data_sites`), read alike and pooled, every agent qualified by its site.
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
    sites = data_sites(root)
    multi = len(sites) > 1
    found = {site: find_records(folder) for site, folder in sites.items()}
    for site, folder in sites.items():
        if not found[site]["trials"]:
            raise TartError(f"{folder}: no trials records (*_beh.tsv) found under this folder")
    files = {kind: [path for site in sites for path in found[site][kind]]
             for kind in next(iter(found.values()))}
    site_of = {path: site for site in sites for paths in found[site].values() for path in paths}
    frames = []
    raised: set[tuple[str, int]] = set()  # (participant, trial) whose robot budget was raised
    raised_rows = 0
    declared: list[str] = []
    protocols: dict[Path, list[str]] = {}
    for path, frame in zip(files["trials"], _read_all(files["trials"], TRIALS), strict=True):
        site = site_of[path]
        _label_site(frame, site, multi)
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
        declared += _declared_strategies(path, sidecar, sites[site], protocols)
        frames.append(frame)
    trials = pd.concat(frames, ignore_index=True)
    _check_participant_labels(trials)
    key = ["agent", "session", "trial"]
    notes: list[str] = []
    left_out = []  # trials left out on purpose: their touches and rounds go with them
    drop = {"exclude": "simulated", "only": "human"}.get(simulated)
    where = ", ".join(str(f) for f in sites.values())
    if drop is not None and (trials["agent_kind"] == drop).any():
        gone = trials["agent_kind"] == drop
        what = "simulated-participant" if drop == "simulated" else "human"
        notes.append(f"{int(gone.sum())} {what} trial(s) left out (--simulated {simulated}).")
        left_out.append(trials.loc[gone, key])
        trials = trials[~gone].reset_index(drop=True)
        if trials.empty:
            raise TartError(f"{where}: no trials left after --simulated {simulated}")
    trials = split_budgets(trials)
    if raised:
        notes.append(f"{len(raised)} participant trial(s) had fewer than {INITIAL_TOUCHES} "
                     f"touches: the {raised_rows} robot trial(s) matched to them ran at budget "
                     f"{INITIAL_TOUCHES} (the initial touches: every object once)")
    kept, replayed = drop_replayed_trials(trials)
    if replayed:
        across = multi and _replayed_across_sites(trials, kept)
        notes.append(f"{replayed} robot trial(s) replay a trajectory already counted (same "
                     "seeds, layout and strategy: runs copied from one another"
                     + (", or two sites' runs with the same seed matched to participants of "
                        "the same label" if across else "")
                     + ") and are counted once")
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
    trials["layout"] = layouts(trials)
    gone = pd.concat(left_out, ignore_index=True) if left_out else trials[key].iloc[:0]

    def children(kind: str) -> pd.DataFrame:
        frames = _read_all(files[kind], TOUCHES if kind == "touches" else ROUNDS)
        for path, frame in zip(files[kind], frames, strict=True):
            _label_site(frame, site_of[path], multi)
        return _join_children(frames, TOUCHES if kind == "touches" else ROUNDS,
                              *((trials, key) if kind == "touches" else
                                (trials[trials["agent_kind"] == "robot"], ["agent", "trial"])),
                              kind, notes, sites, gone)

    every_touch = children("touches")
    chosen, sources = select_touch_source(every_touch, touches)
    rounds = children("rounds")
    return Records(trials=trials, touches=chosen.reset_index(drop=True), rounds=rounds,
                   notes=notes, files=files, touch_sources=sources, touch_rule=touches,
                   strategies=strategy_order(declared, trials), sites=sites)


def layouts(trials: pd.DataFrame) -> pd.Series:
    """Each trial's layout: its design trial, or ``site/design trial`` where sites differ.

    A design trial is one layout for every site that ran it with the same fabrics at
    the same places (one protocol); where two sites' trials of one design trial differ,
    each site's is its own layout. What pairs trials across agents (Jensen–Shannon
    distances) and what the mixed model's layout intercepts are.

    Examples
    --------
    >>> t = pd.DataFrame({"site": ["A", "B", "A", "B"], "design_trial": [1, 1, 2, 2],
    ...                   "reference": ["F1", "F1", "F2", "F3"], "comparison_1": ["F1"] * 4,
    ...                   "comparison_2": ["F2"] * 4, "comparison_3": ["F3"] * 4,
    ...                   "comparison_4": ["F4"] * 4, "match_position": [1, 1, 2, 3]})
    >>> layouts(t).tolist()
    ['1', '1', 'A/2', 'B/2']
    """
    trial = trials["design_trial"].astype("string")
    if "site" not in trials or trials["site"].nunique() < 2:
        return trial
    columns = ["reference", *COMPARISONS, "match_position"]
    kinds = trials[columns].astype(str).agg("|".join, axis=1)
    differ = kinds.groupby(trials["design_trial"]).transform("nunique") > 1
    return trial.where(~differ, trials["site"].astype("string") + SITE_SEPARATOR + trial)


def _replayed_across_sites(trials: pd.DataFrame, kept: pd.DataFrame) -> bool:
    """Whether a dropped replay's first trial is another site's (the same seeds at two sites)."""
    keys = ["configuration", "strategy", "trajectory"]
    gone = trials.loc[trials.index.difference(kept.index)]
    first = kept[kept["trajectory"].notna() & (kept["agent_kind"] == "robot")]
    site = dict(zip(map(tuple, first[keys].astype(str).to_numpy()), first["site"], strict=True))
    return any(site.get(tuple(k)) != s for k, s in zip(gone[keys].astype(str).to_numpy(),
                                                      gone["site"], strict=True))


def _label_site(frame: pd.DataFrame, site: str, multi: bool) -> None:
    """Give one file's rows their site; with several sites, qualify their agents by it."""
    frame["site"] = pd.array([site] * len(frame), dtype="string")
    if multi:
        for column in ("agent", "matched_to"):
            if column in frame:
                frame[column] = qualified(site, frame[column])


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


def _join_children(frames: list[pd.DataFrame], schema, trials: pd.DataFrame,
                   key: list[str], what: str, notes: list[str], sites: dict[str, Path],
                   left_out: pd.DataFrame) -> pd.DataFrame:
    if not frames:
        return _empty(schema).assign(file=pd.Series([], dtype=object),
                                     row=pd.Series([], dtype=np.int64),
                                     site=pd.Series([], dtype="string"))
    table = pd.concat(frames, ignore_index=True)
    mine = pd.MultiIndex.from_frame(table[key].astype(object))
    if len(left_out):
        with_trial = mine.isin(pd.MultiIndex.from_frame(left_out[key].astype(object)))
        table, mine = table[~with_trial].reset_index(drop=True), mine[~with_trial]
    known = pd.MultiIndex.from_frame(trials[key].astype(object))
    orphan = ~mine.isin(known)
    if orphan.any():
        for (site, file), part in table[orphan].groupby(["site", "file"], sort=True):
            shown = Path(file).relative_to(sites[site]).as_posix()
            if len(sites) > 1:
                shown = f"{shown} (site {site})"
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
