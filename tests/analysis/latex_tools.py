"""Compiling the report's LaTeX tables with ``pdflatex`` and reading PDFs' fonts with ``pdffonts``.

Both tools are outside Python (TeX Live, poppler-utils); the tests that use them are
skipped with :data:`NO_PDFLATEX` / :data:`NO_PDFFONTS` where they are not installed.
``.ci/run`` installs them.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

PDFLATEX = shutil.which("pdflatex")
PDFFONTS = shutil.which("pdffonts")
PDFTOTEXT = shutil.which("pdftotext")
NO_PDFLATEX = ("pdflatex is not installed (Debian: apt-get install texlive-latex-base "
               "texlive-latex-recommended; .ci/run installs them)")
NO_PDFFONTS = "pdffonts is not installed (Debian: apt-get install poppler-utils)"

ENCODINGS = {
    "OT1": "",  # LaTeX's default: article, IEEEtran, elsarticle
    "T1": "\\usepackage[T1]{fontenc}\n\\usepackage{lmodern}",  # Latin Modern: Type 1 fonts
}
"""Font setups a journal template may load before the tables: none (OT1), or T1."""


def has_latex_file(name: str) -> bool:
    """Whether TeX finds ``name`` (``kpsewhich``), e.g. ``lmodern.sty``."""
    kpsewhich = shutil.which("kpsewhich")
    if kpsewhich is None:
        return False
    found = subprocess.run([kpsewhich, name], capture_output=True, text=True, check=False)
    return found.returncode == 0 and bool(found.stdout.strip())


def compile_tables(tables: list[Path], folder: Path, preamble: str = ""
                   ) -> tuple[dict[str, list[str]], int, Path]:
    """``\\input`` each table on a page of its own of a plain ``article`` with ``booktabs``.

    Parameters
    ----------
    tables : list of Path
        The ``.tex`` files.
    folder : Path
        An empty folder to compile in (the tables are copied there).
    preamble : str
        Lines after ``\\usepackage{booktabs}`` (a font encoding).

    Returns
    -------
    errors : dict
        Table name → the error lines of the log (``!`` lines, and missing characters,
        which ``\\tracinglostchars=3`` makes errors), for the tables that had any.
    pages : int
        Pages written (one a table when all went well).
    pdf : Path
        The document.
    """
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for table in tables:
        shutil.copy(table, folder / table.name)
        names.append(table.stem)
    body = "".join(f"\\typeout{{TART-TABLE {name}}}\n\\input{{{name}}}\n\\clearpage\n"
                   for name in names)
    (folder / "tables.tex").write_text(
        "\\documentclass{article}\n\\usepackage{booktabs}\n" + preamble + "\n"
        "\\tracinglostchars=3\n\\begin{document}\n" + body + "\\end{document}\n",
        encoding="ascii")
    env = {**os.environ, "max_print_line": "100000"}  # one log line per message
    subprocess.run([PDFLATEX, "-interaction=nonstopmode", "-no-shell-escape", "tables.tex"],
                   cwd=folder, env=env, capture_output=True, timeout=300, check=False)
    log = (folder / "tables.log").read_text(encoding="utf-8", errors="replace")
    errors: dict[str, list[str]] = {}
    current = "(preamble)"
    for line in log.splitlines():
        if line.startswith("TART-TABLE "):
            current = line.split(" ", 1)[1]
        elif line.startswith("!") or line.startswith("Missing character"):
            errors.setdefault(current, []).append(line)
    written = re.search(r"Output written on tables\.pdf \((\d+) pages?", log)
    return errors, int(written.group(1)) if written else 0, folder / "tables.pdf"


def pdf_fonts(pdf: Path) -> list[dict[str, str]]:
    """The fonts ``pdffonts`` lists for ``pdf``: name, type, encoding, emb, sub, uni.

    Its columns are fixed-width, as wide as the dashes under the header (a type has spaces:
    ``Type 3``, ``CID TrueType``).
    """
    out = subprocess.run([PDFFONTS, str(pdf)], capture_output=True, text=True, timeout=60,
                         check=True).stdout.splitlines()
    header, rule, *rows = out
    spans = [m.span() for m in re.finditer(r"-+", rule)]
    keys = [header[a:b].strip().split()[0] if header[a:b].strip() else "" for a, b in spans]
    last = len(spans) - 1
    return [{key: row[a:(None if k == last else spans[k + 1][0])].strip()
             for k, (key, (a, _)) in enumerate(zip(keys, spans, strict=True))}
            for row in rows if row.strip()]
