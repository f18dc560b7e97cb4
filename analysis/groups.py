"""Groups: who a trial belongs to in every table and figure, their names and their order.

A trial's ``group`` is ``"humans"`` for a person's trial, ``"simulated"`` for a
simulated (model-made) participant's, and the robot's ``strategy`` otherwise
(with ``@<budget>`` when one configuration holds several budgets, see
:func:`analysis.load.split_budgets`). Participants come first everywhere; the
strategies follow in the order the *records* give them — the order their
protocol lists them in, else the order in which they first appear (see
:func:`analysis.load.load_records`). No strategy name is listed here: a strategy
added to the robot appears in every table and figure, in its place, without an
edit of the analysis.

Examples
--------
>>> group_order(["random", "variance@9", "humans", "variance@7"], order=["variance", "random"])
['humans', 'variance@7', 'variance@9', 'random']
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd

__all__ = [
    "HUMANS",
    "LEGIBLE_AGENTS",
    "PALETTE",
    "PARTICIPANT_GROUPS",
    "PARTICIPANT_KINDS",
    "SIMULATED",
    "first_appearance",
    "group_colours",
    "group_order",
    "group_title",
    "is_participant",
]

HUMANS = "humans"
SIMULATED = "simulated"
PARTICIPANT_GROUPS = (HUMANS, SIMULATED)
"""Groups of participants: people, and model-made participants (``tart simulate``)."""
PARTICIPANT_KINDS = {"human": HUMANS, "simulated": SIMULATED}
"""``agent_kind`` of a participant's trial → its group."""

LEGIBLE_AGENTS = 30
"""The most agents a matrix of the report shows cell by cell, each cell written out (a
30 × 30 heatmap's numbers are 6.5 pt on an A4-wide figure). A larger matrix is drawn
without numbers, ordered by clustering, beside the distribution of its distances, and its
table shows each agent's summary; its CSV keeps every cell."""

_TITLES = {HUMANS: "Humans", SIMULATED: "Simulated participants", "variance": "Variance",
           "entropy": "Entropy", "random": "Random", "yoto": "YOTO", "toptwo": "TopTwo",
           "human": "Human policy"}
"""How the paper prints the names it uses; any other group is shown as written (``human``,
the robot playing a participant's fitted exploration, is titled apart from the Humans)."""


PARTICIPANT_COLOURS = {HUMANS: "#555555", SIMULATED: "#a0a0a0"}
PALETTE = ("#e8871e", "#3a9a47", "#5aa9e6", "#d9649a", "#7b5ea7", "#8c6d31", "#1f77b4",
           "#bcbd22", "#17becf")
"""Colours of the strategies (and models), in their order: the paper's orange, green, light
blue and pink first, then others; participants are grey."""


def group_title(group: str) -> str:
    """Display name of a group: ``Humans``, ``Variance``, ... or the strategy as written.

    A budget suffix (see :func:`analysis.load.split_budgets`) is shown as a touch count.

    Parameters
    ----------
    group : str
        A group name (``humans``, ``simulated``, a strategy, ``strategy@budget``).

    Returns
    -------
    str
        The name a table or figure shows.

    Examples
    --------
    >>> group_title("yoto"), group_title("eig"), group_title("variance@9")
    ('YOTO', 'eig', 'Variance (9 touches)')
    """
    name, _, budget = str(group).partition("@")
    title = _TITLES.get(name.lower(), name)
    return f"{title} ({budget} touches)" if budget else title


def _base(group: str) -> tuple[str, int]:
    name, _, budget = str(group).partition("@")
    return name.lower(), int(budget) if budget.isdigit() else 0


def first_appearance(groups: Iterable[object]) -> list[str]:
    """The distinct groups of ``groups`` (e.g. a trials frame's column), as first met.

    Parameters
    ----------
    groups : iterable
        Group names, with repeats; missing values are skipped.

    Returns
    -------
    list of str

    Examples
    --------
    >>> first_appearance(["yoto", "variance", "yoto", None, "random"])
    ['yoto', 'variance', 'random']
    """
    values = pd.Series(list(groups) if not isinstance(groups, pd.Series) else groups,
                       dtype=object)
    return [str(g) for g in pd.unique(values.dropna())]


def group_order(groups: Iterable[object], order: Iterable[object] | None = None) -> list[str]:
    """The distinct ``groups`` in report order.

    Participants first (humans, then simulated participants), then the groups in
    ``order`` (the records' strategy order), then any other group in order of
    first appearance in ``groups``. The runs of one strategy at several budgets
    (``variance@7``, ``variance@9``) take the strategy's place, smallest budget
    first.

    Parameters
    ----------
    groups : iterable
        Group names (repeats allowed; a frame's column, an index or a list).
    order : iterable, optional
        Strategy names in the order they should take (e.g.
        :attr:`analysis.load.Records.strategies`); names not in ``groups`` are
        ignored.

    Returns
    -------
    list of str

    Examples
    --------
    >>> group_order(["random", "eig", "simulated", "humans", "variance"])
    ['humans', 'simulated', 'random', 'eig', 'variance']
    >>> group_order(["random", "eig", "variance"], order=["variance", "entropy", "random"])
    ['variance', 'random', 'eig']
    """
    unique = first_appearance(groups)
    rank: dict[str, int] = {}
    for name in [*PARTICIPANT_GROUPS, *(str(o) for o in (order or ())), *unique]:
        rank.setdefault(_base(name)[0], len(rank))

    def key(group: str) -> tuple[int, int]:
        name, budget = _base(group)
        return rank[name], budget

    return sorted(unique, key=key)


def group_colours(groups: Iterable[object]) -> dict[str, str]:
    """A colour for each group, by its place: the same group, the same colour in every figure.

    Parameters
    ----------
    groups : iterable
        Every group of the report (or of one figure), in report order
        (:func:`group_order`); participants get their greys, the others the
        :data:`PALETTE` in turn (repeating after its last colour).

    Returns
    -------
    dict
        Group → colour (``#rrggbb``).

    Examples
    --------
    >>> group_colours(["humans", "variance", "toptwo"])
    {'humans': '#555555', 'variance': '#e8871e', 'toptwo': '#3a9a47'}
    """
    out: dict[str, str] = {}
    for group in first_appearance(groups):
        if group in PARTICIPANT_COLOURS:
            out[group] = PARTICIPANT_COLOURS[group]
        else:
            out[group] = PALETTE[sum(g not in PARTICIPANT_COLOURS for g in out) % len(PALETTE)]
    return out


def is_participant(trials: pd.DataFrame) -> np.ndarray:
    """Which rows are a participant's (``agent_kind`` human or simulated), not a robot's.

    Parameters
    ----------
    trials : pandas.DataFrame
        Rows with ``agent_kind``.

    Returns
    -------
    numpy.ndarray of bool

    Examples
    --------
    >>> import pandas as pd
    >>> is_participant(pd.DataFrame({"agent_kind": ["human", "robot", "simulated"]})).tolist()
    [True, False, True]
    """
    return trials["agent_kind"].astype(object).isin(list(PARTICIPANT_KINDS)).to_numpy(bool)
