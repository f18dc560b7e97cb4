"""What a report is made of: tables, figures, sections, and the registry of sections.

A section is a function of a :class:`Context` (the records and the options of one
``tart analyze``) that returns its tables and figures; :func:`section` registers it
under a title and a place. Every module of :mod:`analysis.report.sections`
registers one, so a new section is one new file there.

Examples
--------
>>> @section(999, "Example")
... def _example(ctx):
...     return []
>>> [s.title for s in registered() if s.order == 999]
['Example']
>>> _ = SECTIONS.pop("Example")
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import pandas as pd

from analysis.groups import group_order, group_title
from analysis.load import Records
from analysis.report.tables import fmt_percent

__all__ = [
    "SECTIONS",
    "Context",
    "Plot",
    "Report",
    "Section",
    "SectionSpec",
    "Table",
    "figures",
    "mean_sd",
    "registered",
    "section",
    "titles",
]


@dataclass
class Table:
    """A table of the report: raw numbers for CSV, formatted cells for Markdown/LaTeX/HTML."""

    name: str
    title: str
    how: str
    data: pd.DataFrame
    display: pd.DataFrame
    index: bool = False


@dataclass
class Plot:
    """A figure of the report, drawn only when figures are asked for.

    ``weight`` is its drawing cost relative to a one-panel figure: the heaviest are
    drawn first when several processes share the figures.
    """

    name: str
    title: str
    how: str
    draw: Callable[[], object]
    weight: float = 1.0


@dataclass
class Section:
    """A titled part of the report and its tables and figures, in order."""

    title: str
    items: list[Table | Plot] = field(default_factory=list)


@dataclass
class Report:
    """Everything ``tart analyze`` shows, in order, with the notes on what was left out."""

    data_dir: str
    sections: list[Section]
    notes: list[str]
    summary: list[str]


@dataclass
class Context:
    """What every section reads: the records, the comparison set and the options.

    ``records`` is ``None`` for a folder holding only the supervised experiment;
    sections append to ``notes`` what they leave out and why. ``data_dir`` is the folder
    analysed (a section reading a derived file there, e.g. an exploration fit).
    """

    records: Records | None
    comparison: pd.DataFrame
    configuration: str | None
    classify: pd.DataFrame
    notes: list[str]
    tie: str = "fractional"
    js_exclude: tuple[str, ...] = ("yoto",)
    colours: dict[str, str] = field(default_factory=dict)
    data_dir: str | None = None

    @property
    def order(self) -> tuple[str, ...]:
        """The records' strategy order (:attr:`analysis.load.Records.strategies`)."""
        return self.records.strategies if self.records is not None else ()

    def groups(self, groups: Iterable[object]) -> list[str]:
        """``groups`` (distinct) in report order."""
        return group_order(groups, self.order)

    @property
    def sites(self) -> dict[str, Path]:
        """The data folders by site label (:attr:`analysis.load.Records.sites`)."""
        return self.records.sites if self.records is not None else {}

    @cached_property
    def _site_by_unit(self) -> dict[str, str]:
        trials = self.records.trials
        pairs = trials[["unit", "site"]].astype(str).drop_duplicates("unit")
        return dict(zip(pairs["unit"], pairs["site"], strict=True))

    def site_of(self, units: Iterable[object]) -> dict[str, str] | None:
        """Unit (a participant, a robot run's agent) → its site, or None from one site.

        Tables and figures show sites only when the records come from two or more.
        """
        if len(self.sites) < 2:
            return None
        known = self._site_by_unit
        return {str(u): known[str(u)] for u in units if str(u) in known}


@dataclass(frozen=True)
class SectionSpec:
    """A registered section: its place, title, builder and whether it needs trials."""

    order: int
    title: str
    build: Callable[[Context], Iterable[Table | Plot]]
    needs_trials: bool = True


SECTIONS: dict[str, SectionSpec] = {}
"""Every registered section by title (see :func:`registered` for the order)."""


def section(order: int, title: str, *, needs_trials: bool = True
            ) -> Callable[[Callable[[Context], Iterable[Table | Plot]]],
                          Callable[[Context], Iterable[Table | Plot]]]:
    """Register a section builder at place ``order`` (smaller first) under ``title``.

    Parameters
    ----------
    order : int
        Place in the report (the shipped sections use 10, 20, ...).
    title : str
        The section's heading; one section per title.
    needs_trials : bool
        False for a section that can be shown from a folder without trials records
        (the supervised experiment).

    Returns
    -------
    callable
        A decorator that registers the builder and returns it unchanged.
    """
    def register(build: Callable[[Context], Iterable[Table | Plot]]
                 ) -> Callable[[Context], Iterable[Table | Plot]]:
        SECTIONS[title] = SectionSpec(order, title, build, needs_trials)
        return build

    return register


def registered() -> list[SectionSpec]:
    """The registered sections in report order.

    Returns
    -------
    list of SectionSpec
    """
    return sorted(SECTIONS.values(), key=lambda s: (s.order, s.title))


def mean_sd(mean: float, sd: float) -> str:
    """``mean ± SD`` as percentages, as the tables show an accuracy.

    Examples
    --------
    >>> mean_sd(0.5, 0.25)
    '50.00% ± 25.00%'
    """
    return f"{fmt_percent(mean)} ± {fmt_percent(sd)}"


def titles(groups: Sequence[object]) -> list[str]:
    """Display names of groups (:func:`analysis.groups.group_title`), in the given order."""
    return [group_title(str(g)) for g in groups]


def figures():
    """:mod:`analysis.figures`, imported when a figure is first drawn (matplotlib is slow)."""
    import analysis.figures

    return analysis.figures
