"""The printable setup sheet: what the person at the table places, trial by trial.

One HTML page per participant, laid out for A4 landscape: a row per trial with
the fabric for each platform in large type, the pieces that change since the
previous trial highlighted, and boxes to tick. Print it from any browser.
"""

from __future__ import annotations

from html import escape

import pandas as pd

from study.design import PLATFORMS, placement_changes

__all__ = ["setup_sheet_html"]

_CSS = """
@page { size: A4 landscape; margin: 12mm; }
body { font-family: "DejaVu Sans", Arial, sans-serif; color: #111; }
h1 { font-size: 18pt; margin: 0 0 4pt 0; }
p.meta { font-size: 10pt; margin: 0 0 8pt 0; color: #333; }
table { border-collapse: collapse; width: 100%; }
th, td { border: 1px solid #444; padding: 4pt 6pt; text-align: center; }
th { background: #eee; font-size: 10pt; }
td.fabric { font-size: 20pt; font-weight: bold; letter-spacing: 1pt; }
td.changed { background: #ffe9a8; }
td.ref { border-right: 3px solid #111; }
td.tick { width: 28pt; font-size: 18pt; }
td.note { width: 120pt; }
tr { page-break-inside: avoid; }
thead { display: table-header-group; }
.legend span { background: #ffe9a8; padding: 0 4pt; }
"""


def setup_sheet_html(design: pd.DataFrame, title: str = "", blinded: bool = False) -> str:
    """Render one participant's design (rows in presentation order) as a printable page.

    Parameters
    ----------
    design : DataFrame
        One participant's design table.
    title : str
        Extra text for the heading (study name, seed).
    blinded : bool
        Add a line that the sheet must not be shown to the experimenter who
        runs the session (blinded-experimenter mode).

    Returns
    -------
    str
        A complete HTML document.
    """
    rows = design.sort_values("trial").reset_index(drop=True)
    participant = escape(str(rows["participant"].iloc[0])) if len(rows) else ""
    changes = [5, *placement_changes(rows).tolist()] if len(rows) else []
    layout = rows[list(PLATFORMS)].to_numpy(dtype=object)
    body = []
    for i, row in rows.iterrows():
        cells = []
        for p, column in enumerate(PLATFORMS):
            fabric = escape(str(row[column]))
            classes = ["fabric"]
            if i == 0 or layout[i, p] != layout[i - 1, p]:
                classes.append("changed")
            if p == 0:
                classes.append("ref")
            cells.append(f'<td class="{" ".join(classes)}">{fabric}</td>')
        body.append(
            f"<tr><td>{int(row['trial'])}</td><td>{int(row['design_trial'])}</td>"
            + "".join(cells)
            + f'<td>{changes[i]}</td><td class="tick">&#9744;</td><td class="note"></td></tr>'
        )
    total = sum(changes[1:])
    blind = ("<p class=\"meta\"><b>Blinded session:</b> hand this sheet to the person who sets "
             "up the platforms; do not show it to the experimenter.</p>") if blinded else ""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>Setup sheet - participant {participant}</title>
<style>{_CSS}</style></head>
<body>
<h1>Setup sheet &mdash; participant {participant}</h1>
<p class="meta">{escape(title)} &middot; {len(rows)} trials &middot; platform 0 is the reference
(leftmost), 1&ndash;4 the comparisons from left to right &middot;
{total} placements change between trials.
<span class="legend"><span>highlighted</span> = piece changes from the previous trial.</span></p>
{blind}
<table>
<thead><tr><th>Trial</th><th>Design trial</th><th>0 (reference)</th><th>1</th><th>2</th>
<th>3</th><th>4</th><th>Changes</th><th>Placed</th><th>Notes</th></tr></thead>
<tbody>
{chr(10).join(body)}
</tbody></table>
</body></html>
"""
