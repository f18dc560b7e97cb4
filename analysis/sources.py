"""One touch source per trial.

A human trial may carry touches coded live (``source = live``, the session
window) and touches coded afterwards from video (``source = video``,
``tart coding import``): two codings of the *same* visits. Every touch-based
number (dwell distributions, Jensen–Shannon distances, most-touched object,
the touch-count check) must use one of them, or each visit counts twice.
Robot touches (``source = robot``) are the only source of a robot trial.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis.groups import first_appearance, group_order
from protocols import TartError

__all__ = ["TOUCH_SOURCES", "select_touch_source", "touch_source_summary"]

TOUCH_SOURCES: tuple[str, ...] = ("prefer-video", "video", "live")
_KEY = ["agent", "session", "trial"]


def select_touch_source(touches: pd.DataFrame, rule: str = "prefer-video"
                        ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Keep one source of touches per trial.

    Parameters
    ----------
    touches : pandas.DataFrame
        Touch records (``agent``, ``session``, ``trial``, ``source``, ...).
    rule : {"prefer-video", "video", "live"}
        ``prefer-video``: a trial's video touches when it has any, else its live
        ones; ``video``: only video touches (trials coded live only have none);
        ``live``: only live touches. Robot touches are always kept.

    Returns
    -------
    (touches, sources)
        The kept touches (same columns, original order), and one row per trial
        with touches: the key, ``has_live``, ``has_video``, ``has_robot`` and
        ``used`` (``live``, ``video``, ``robot`` or ``none``).

    Examples
    --------
    >>> import pandas as pd
    >>> e = pd.DataFrame({"agent": ["a"] * 3 + ["b"], "session": ["1"] * 4,
    ...                   "trial": [1, 1, 1, 1], "object": [0, 0, 1, 2],
    ...                   "source": ["live", "video", "video", "live"]})
    >>> kept, used = select_touch_source(e)
    >>> kept["object"].tolist(), used["used"].tolist()
    ([0, 1, 2], ['video', 'live'])
    """
    if rule not in TOUCH_SOURCES:
        raise TartError(f"touch source {rule!r} is not one of {', '.join(TOUCH_SOURCES)}")
    columns = [*_KEY, "has_live", "has_video", "has_robot", "used"]
    if touches.empty:
        return touches, pd.DataFrame(columns=columns)
    source = touches["source"].astype(str)
    key = touches[_KEY].astype(object)
    flags = pd.DataFrame({**{k: key[k] for k in _KEY},
                          "has_live": source == "live", "has_video": source == "video",
                          "has_robot": source == "robot"})
    per_trial = flags.groupby(_KEY, sort=True, dropna=False)[
        ["has_live", "has_video", "has_robot"]].any().reset_index()
    if rule == "prefer-video":
        used = np.where(per_trial["has_video"], "video",
                        np.where(per_trial["has_live"], "live", "none"))
    elif rule == "video":
        used = np.where(per_trial["has_video"], "video", "none")
    else:
        used = np.where(per_trial["has_live"], "live", "none")
    used = np.where(per_trial["has_robot"], "robot", used)
    per_trial["used"] = used
    chosen = pd.MultiIndex.from_frame(per_trial[_KEY]).get_indexer(
        pd.MultiIndex.from_frame(key))
    keep = source.to_numpy(object) == per_trial["used"].to_numpy(object)[chosen]
    return touches[keep], per_trial[columns]


def touch_source_summary(sources: pd.DataFrame, trials: pd.DataFrame,
                         order: Sequence[str] | None = None) -> pd.DataFrame:
    """Trials per group by the touch source they used, and how many had both codings.

    Parameters
    ----------
    sources : pandas.DataFrame
        The second output of :func:`select_touch_source`.
    trials : pandas.DataFrame
        Trials with the key and ``group``.
    order : sequence of str, optional
        Strategies in the order the output gives them (e.g.
        :attr:`analysis.load.Records.strategies`); default: as first met in
        ``trials``. Participants come first (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame
        One row per group: ``n_trials``, ``video``, ``live``, ``robot``, ``none``
        (trials by the source used; ``none`` = no touch of the chosen source) and
        ``both`` (trials carrying live and video touches).

    Examples
    --------
    >>> import pandas as pd
    >>> s = pd.DataFrame({"agent": ["a", "a"], "session": ["1", "1"], "trial": [1, 2],
    ...                   "has_live": [True, True], "has_video": [True, False],
    ...                   "has_robot": [False, False], "used": ["video", "live"]})
    >>> t = pd.DataFrame({"agent": ["a", "a"], "session": ["1", "1"], "trial": [1, 2],
    ...                   "group": ["humans", "humans"]})
    >>> touch_source_summary(s, t)[["group", "video", "live", "both"]].values.tolist()
    [['humans', 1, 1, 1]]
    """
    left = trials[[*_KEY, "group"]].astype({"agent": object, "session": object,
                                            "trial": np.int64, "group": str})
    right = sources.astype({"agent": object, "session": object, "trial": np.int64})
    merged = left.merge(right, on=_KEY, how="left")
    used = merged["used"].fillna("none")
    both = (merged["has_live"].fillna(False).astype(bool)
            & merged["has_video"].fillna(False).astype(bool))
    frame = pd.DataFrame({"group": merged["group"], "used": used, "both": both})
    counts = pd.crosstab(frame["group"], frame["used"])
    out = pd.DataFrame(index=counts.index)
    out["n_trials"] = counts.sum(axis=1)
    for name in ("video", "live", "robot", "none"):
        out[name] = counts.get(name, 0)
    out["both"] = frame.groupby("group")["both"].sum().astype(np.int64)
    known = first_appearance(trials["group"]) if order is None else order
    out = out.reindex(group_order(out.index, known))
    out.index.name = "group"
    return out.reset_index()
