"""Sites: a report of several data folders says what each brought and how each did.

Shown only when the records come from two or more folders (``tart analyze SITE_A
SITE_B ...``); every other table pools the sites, its agents qualified by their site.
"""

from __future__ import annotations

from collections.abc import Iterator

import pandas as pd

from analysis.accuracy import accuracy
from analysis.report.items import Context, Table, mean_sd, section, titles
from analysis.report.tables import fmt_percent


def site_overview(trials: pd.DataFrame, touches: pd.DataFrame, sites: dict) -> pd.DataFrame:
    """What each site's folder holds: participants, robot runs, trials and touches.

    Parameters
    ----------
    trials, touches : pandas.DataFrame
        :class:`analysis.load.Records` frames (``site``, ``agent_kind``, ``agent``).
    sites : dict
        Site label → folder, in report order.

    Returns
    -------
    pandas.DataFrame
        One row per site: ``site``, ``folder``, ``humans``, ``simulated``
        (participants), ``robot_runs``, ``human_trials``, ``simulated_trials``,
        ``robot_trials`` and ``touches``.

    Examples
    --------
    >>> t = pd.DataFrame({"site": ["A", "A", "B"], "agent": ["A/01", "A/v", "B/01"],
    ...                   "agent_kind": ["human", "robot", "human"]})
    >>> e = pd.DataFrame({"site": ["A", "B", "B"]})
    >>> site_overview(t, e, {"A": "a", "B": "b"})[["site", "humans", "robot_trials",
    ...                                            "touches"]].values.tolist()
    [['A', 1, 1, 1], ['B', 1, 0, 2]]
    """
    rows = []
    for site, folder in sites.items():
        mine = trials[trials["site"] == site]
        kind = mine["agent_kind"].astype(str)
        rows.append({
            "site": site, "folder": str(folder),
            "humans": mine.loc[kind == "human", "agent"].nunique(),
            "simulated": mine.loc[kind == "simulated", "agent"].nunique(),
            "robot_runs": mine.loc[kind == "robot", "agent"].nunique(),
            "human_trials": int((kind == "human").sum()),
            "simulated_trials": int((kind == "simulated").sum()),
            "robot_trials": int((kind == "robot").sum()),
            "touches": int((touches["site"] == site).sum()) if "site" in touches else 0})
    return pd.DataFrame(rows)


@section(15, "Sites")
def sites_section(ctx: Context) -> Iterator[Table]:
    """Per site: what its folder holds, and the accuracy of each group there."""
    sites = ctx.sites
    if len(sites) < 2:
        return
    records = ctx.records
    overview = site_overview(records.trials, records.touches, sites)
    yield Table(
        "sites", "Sites — the data folders pooled in this report",
        "One row per data folder given to tart analyze (the site label is the folder's "
        "name unless given as NAME=PATH). Every participant and robot run is site/label, "
        "so participants of two sites that share a label are two people, and a robot run "
        "is matched to its own site's participants. Counts before the comparison set is "
        "chosen.", overview, pd.DataFrame({
            "Site": overview["site"], "Folder": overview["folder"],
            "Humans": overview["humans"], "Simulated": overview["simulated"],
            "Robot runs": overview["robot_runs"], "Human trials": overview["human_trials"],
            "Simulated trials": overview["simulated_trials"],
            "Robot trials": overview["robot_trials"], "Touches": overview["touches"]}))
    acc = accuracy(ctx.comparison, group=["site", "group"], order=ctx.order)
    acc["site"] = pd.Categorical(acc["site"].astype(str), categories=list(sites))
    acc = acc.sort_values("site", kind="stable").reset_index(drop=True)
    acc["site"] = acc["site"].astype(str)
    yield Table(
        "accuracy_sites", "Accuracy per site and group",
        "Table II within each site: the mean over the site's agents of each agent's share "
        "of correct trials ± SD across them (ddof = 1; a robot run matched to a participant "
        "is one agent per participant), and the pooled share. The report's other tables "
        "pool the sites; this one is each folder's own.", acc, pd.DataFrame({
            "Site": acc["site"], "Group": titles(acc["group"]), "Agents": acc["n_units"],
            "Trials": acc["n_trials"], "Correct": acc["n_correct"],
            "Mean ± SD": [mean_sd(m, s) for m, s in zip(acc["mean"], acc["sd"],
                                                          strict=True)],
            "Pooled": [fmt_percent(v) for v in acc["pooled"]]}))
