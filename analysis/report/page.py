"""The report page: read the records, run every registered section, write the files.

:func:`build_report` computes everything in memory (reading and checking all
records first, so a bad record stops it before anything is written);
:func:`write_report` writes the tables (CSV, Markdown, LaTeX), the figures
(PNG, PDF) and the HTML into a temporary folder beside ``out`` and renames it
into place, so ``out`` is either the old report or the new one, never half.
Figures draw from the frames the tables were computed from: nothing is computed
twice.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from analysis.classify import read_classify
from analysis.groups import PARTICIPANT_GROUPS, group_colours, group_order
from analysis.load import DataFolders, comparison_set, data_sites, load_records
from analysis.report.drawing import draw_figures
from analysis.report.items import Context, Plot, Report, Section, Table, titles
from analysis.report.latex import to_latex
from analysis.report.sections import load_sections
from analysis.report.tables import to_csv, to_markdown
from protocols import TartError, __version__, find_records
from protocols.atomic import staged_directory

__all__ = ["TEMPLATE", "analyze", "build_report", "write_report"]

TEMPLATE = "report.html.j2"
"""The report's Jinja2 template, a file of the ``analysis.report`` package."""


def _run(sections, ctx: Context) -> list[Section]:
    built = [Section(spec.title, list(spec.build(ctx))) for spec in sections]
    return [s for s in built if s.items]


def _read_classify(sites: dict[str, Path]) -> pd.DataFrame:
    """The supervised experiment's records of every folder; with several sites, each site's
    runs numbered after the previous site's (a run is one initialisation: two sites' run 0
    are two runs)."""
    frames = [read_classify(folder) for folder in sites.values()]
    if len(frames) == 1:
        return frames[0]
    offset, numbered = 0, []
    for frame in frames:
        if frame.empty:
            continue
        numbered.append(frame.assign(run=frame["run"].astype("int64") + offset))
        offset = int(numbered[-1]["run"].max()) + 1
    return pd.concat(numbered, ignore_index=True) if numbered else frames[0]


def _shown(sites: dict[str, Path]) -> str:
    """The data folders as the report's first line names them."""
    if len(sites) == 1:
        return str(next(iter(sites.values())))
    return "; ".join(f"{label} = {folder}" for label, folder in sites.items())


def _classify_only(data_dir: str | Path, classify: pd.DataFrame) -> Report:
    """A folder holding only the supervised experiment (no trials records)."""
    notes = ["No trials records (*_beh.tsv): only the supervised experiment "
             "(tart robot classify) is reported."]
    ctx = Context(records=None, comparison=pd.DataFrame(), configuration=None,
                  classify=classify, notes=[])
    runs = classify[["model", "run"]].drop_duplicates()
    summary = (f"Supervised experiment: {runs['model'].nunique()} model(s), {len(runs)} runs, "
               f"up to step {int(classify['step'].max())}.")
    return Report(str(data_dir), _run([s for s in load_sections() if not s.needs_trials], ctx),
                  notes + ctx.notes, [summary])


def _kind_notes(comp: pd.DataFrame) -> tuple[list[str], list[str]]:
    """What the participants and robots of the comparison set are: the note said before all
    others (simulated participants), and those after the records' notes."""
    first, notes = [], []
    kinds = set(comp["agent_kind"].astype(str))
    if "simulated" in kinds:
        n_sim = comp.loc[comp["agent_kind"] == "simulated", "unit"].nunique()
        first.append(f"{n_sim} of the participants are SIMULATED (agent_kind = simulated, "
                     "made by tart simulate participants from a behavioural model, not "
                     "people): they are shown apart as 'Simulated participants' in every "
                     "table and figure and never pooled with humans. Leave them out with "
                     "tart analyze --simulated exclude.")
    if "human" not in kinds and "simulated" not in kinds:
        notes.append("No participant trials: the participants' columns, per-participant and "
                     "touches-per-design-trial tables, participant–robot distances and tests "
                     "are left out.")
    elif "human" not in kinds:
        notes.append("No human trials: the Humans column is left out (the comparison is with "
                     "simulated participants only).")
    if "robot" not in kinds:
        notes.append("No robot trials: strategy columns, Table I, learning curves and the "
                     "strategy tests are left out.")
    return first, notes


def build_report(
    data_dir: DataFolders,
    tie: str = "fractional",
    configuration: str | None = None,
    js_exclude: Sequence[str] = ("yoto",),
    touches: str = "prefer-video",
    simulated: str = "include",
) -> Report:
    """Read the records under ``data_dir`` and compute every table (figures are drawn later).

    Parameters
    ----------
    data_dir : path, sequence of paths, or mapping
        Folder searched (recursively) for record TSVs; or several, one per site
        (:func:`analysis.load.data_sites`), pooled with every agent qualified by its site.
    tie : str
        Tie rule of the most-touched object (see :func:`analysis.most_touched`).
    configuration : str, optional
        Robot configuration of the comparison set (default: the most common among
        matched robot trials).
    js_exclude : sequence of str
        Strategies left out of the Jensen–Shannon comparison (YOTO does not explore).
    touches : {"prefer-video", "video", "live"}
        The one touch source per trial of every touch-based number
        (:func:`analysis.sources.select_touch_source`).
    simulated : {"include", "exclude", "only"}
        Simulated participants beside the humans, left out, or alone.

    Returns
    -------
    Report
        The sections (in their registered order, empty ones left out), the notes
        and the summary lines.
    """
    sites = data_sites(data_dir)
    classify = _read_classify(sites)
    if not classify.empty and not any(find_records(f)["trials"] for f in sites.values()):
        return _classify_only(_shown(sites), classify)
    records = load_records(sites, touches=touches, simulated=simulated)
    comp, conf = comparison_set(records.trials, configuration)
    first, rest = _kind_notes(comp)
    notes = [*first, *records.notes, *rest]  # the simulated participants are said first
    groups = group_order(records.trials["group"], records.strategies)
    ctx = Context(records=records, comparison=comp, configuration=conf, classify=classify,
                  notes=notes, tie=tie, js_exclude=tuple(js_exclude),
                  colours=group_colours(groups), data_dir=str(data_dir))
    sections = _run(load_sections(), ctx)
    return Report(_shown(sites), sections, notes, _summary(records, comp, conf))


def _summary(records, comp: pd.DataFrame, conf: str | None) -> list[str]:
    n_h = int((records.trials["agent_kind"] == "human").sum())
    n_s = int((records.trials["agent_kind"] == "simulated").sum())
    strategies = group_order([g for g in comp["group"].astype(str).unique()
                              if g not in PARTICIPANT_GROUPS], records.strategies)
    units = {k: comp.loc[comp["agent_kind"] == k, "unit"].nunique()
             for k in ("human", "simulated")}
    lines = [
        f"{len(records.trials)} trials ({n_h} human, "
        + (f"{n_s} simulated-participant, " if n_s else "")
        + f"{len(records.trials) - n_h - n_s} robot), "
        f"{len(records.touches)} touches, {len(records.rounds)} rounds, from "
        f"{sum(len(v) for v in records.files.values())} record files.",
        f"Participants: {units['human']} human"
        + (f", {units['simulated']} simulated" if n_s else "") + "; "
        f"strategies: {', '.join(titles(strategies)) or 'none'}"
        + (f" (comparison configuration '{conf}')." if conf else "."),
    ]
    if records.multi_site:
        people = records.trials[records.trials["agent_kind"] != "robot"]
        count = people.groupby("site", sort=False)["agent"].nunique()
        lines.append(f"Sites ({len(records.sites)}, pooled; every participant is "
                     "site/label): " + ", ".join(
                         f"{site} ({int(count.get(site, 0))} participants)"
                         for site in records.sites) + ".")
    return lines


# --- writing ------------------------------------------------------------------------------

def _template() -> str:
    from importlib.resources import files

    return files("analysis.report").joinpath(TEMPLATE).read_text(encoding="utf-8")


def _cells(table: Table) -> tuple[list[str], list[list[str]]]:
    frame = table.display
    header = [str(c) for c in frame.columns]
    rows = [[str(v) for v in row] for row in frame.itertuples(index=False, name=None)]
    if table.index:
        header = [str(frame.index.name or ""), *header]
        rows = [[str(i), *r] for i, r in zip(frame.index, rows, strict=True)]
    return header, rows


def _write(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8", newline="\n")


def _write_table(folder: Path, table: Table) -> dict:
    _write(folder / f"{table.name}.csv",
           to_csv(table.data, index=table.index and not isinstance(table.data.index,
                                                                   pd.RangeIndex)))
    _write(folder / f"{table.name}.md",
           f"**{table.title}**\n\n{to_markdown(table.display, table.index)}\n{table.how}\n")
    _write(folder / f"{table.name}.tex", to_latex(table.display, table.index,
                                                  caption=table.title))
    header, rows = _cells(table)
    return {"kind": "table", "name": table.name, "title": table.title, "how": table.how,
            "header": header, "rows": rows}


def write_report(report: Report, out: str | Path, figures: bool = True,
                 workers: int | None = None) -> Path:
    """Write the report's files under ``out`` (replacing an earlier report there).

    Parameters
    ----------
    report : Report
        What :func:`build_report` computed.
    out : path
        The report folder. Refused when it is not empty and holds no ``report.html``
        (it is not an earlier report).
    figures : bool
        Draw the figures (PNG and PDF).
    workers : int, optional
        Processes drawing the figures (:func:`analysis.report.drawing.draw_figures`).

    Returns
    -------
    pathlib.Path
        The path of ``report.html``.
    """
    import jinja2

    out = Path(out)
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                              and not (out / "report.html").is_file())):
        raise TartError(f"{out}: exists and is not an earlier report (no report.html); "
                        "choose another --out")
    with staged_directory(out) as tmp:
        (tmp / "tables").mkdir()
        if figures:
            (tmp / "figures").mkdir()
        plots = [item for section in report.sections for item in section.items
                 if isinstance(item, Plot)] if figures else []
        tables: dict[int, dict] = {}

        def write_tables() -> None:  # while the figure workers draw
            for section in report.sections:
                for item in section.items:
                    if isinstance(item, Table):
                        tables[id(item)] = _write_table(tmp / "tables", item)

        widths = dict(zip(map(id, plots), draw_figures(plots, tmp / "figures", workers,
                                                       meanwhile=write_tables), strict=True))
        sections = []
        for section in report.sections:
            items = []
            for item in section.items:
                if isinstance(item, Table):
                    items.append(tables[id(item)])
                elif figures:
                    items.append({"kind": "figure", "name": item.name, "title": item.title,
                                  "how": item.how, "width": widths[id(item)]})
            anchor = "".join(ch if ch.isalnum() else "-" for ch in section.title.lower())
            sections.append({"title": section.title, "anchor": anchor, "entries": items})
        notes = list(report.notes)
        if not figures:
            notes.append("Figures were not drawn (--no-figures).")
        html = jinja2.Environment(autoescape=True).from_string(_template()).render(
            data_dir=report.data_dir, version=__version__, summary=report.summary,
            notes=notes, sections=sections)
        _write(tmp / "report.html", html)
    return out / "report.html"


def analyze(data_dir: DataFolders, out_dir: str | Path, *, figures: bool = True,
            simulated: str = "include", tie: str = "fractional",
            configuration: str | None = None, js_exclude: Sequence[str] = ("yoto",),
            touches: str = "prefer-video") -> Path:
    """Analyse the records under ``data_dir`` and write the report to ``out_dir``.

    What ``tart analyze`` and ``tart demo`` call.

    Parameters
    ----------
    data_dir : path, sequence of paths, or mapping
        Folder searched (recursively) for record TSVs, or one per site
        (:func:`build_report`).
    out_dir : path
        Report folder (replaced if it holds an earlier report).
    figures : bool
        Draw the figures (PNG and PDF).
    simulated, tie, configuration, js_exclude, touches
        As in :func:`build_report`.

    Returns
    -------
    pathlib.Path
        The path of ``report.html``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from analysis.synthetic import write_synthetic_records
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> _ = write_synthetic_records(root / "data", participants=2, seeds=0)
    >>> analyze(root / "data", root / "report", figures=False).name
    'report.html'
    """
    report = build_report(data_dir, tie=tie, configuration=configuration, js_exclude=js_exclude,
                          touches=touches, simulated=simulated)
    return write_report(report, out_dir, figures=figures)
