"""``tart analyze``'s report: a list of sections, the page that holds them, and its files.

- :mod:`analysis.report.sections` — one module per section (accuracy, touches, dwell,
  ...), each registering itself in its place; a new section is one new file there.
- :mod:`analysis.report.items` — tables, figures, sections, the context every section
  reads, and the registry.
- :mod:`analysis.report.page` — :func:`build_report`, :func:`write_report` and
  :func:`analyze` (``analysis.analyze``), with the Jinja2 template ``report.html.j2``.
- :mod:`analysis.report.drawing` — the figures' PNG and PDF files, drawn by forked workers
  when CPUs are idle.
- :mod:`analysis.report.tables` — number formats and the CSV and Markdown files.
- :mod:`analysis.report.latex` — the LaTeX (booktabs) files, every cell escaped by one
  function, so each compiles with ``pdflatex`` and ``booktabs`` alone.
"""

from analysis.report.items import Plot, Report, Section, Table
from analysis.report.page import analyze, build_report, write_report

__all__ = ["Plot", "Report", "Section", "Table", "analyze", "build_report", "write_report"]
