"""Number formatting and table files: CSV (raw numbers) and Markdown.

The LaTeX files are :mod:`analysis.report.latex`'s.

Percentages are rounded half up (88.125 % prints as 88.13 %, as in the paper),
after rounding away binary noise at the 10th decimal.
"""

from __future__ import annotations

import io
import math
from decimal import ROUND_HALF_UP, Decimal

import numpy as np
import pandas as pd

__all__ = ["fmt_number", "fmt_p", "fmt_percent", "to_csv", "to_markdown"]

DASH = "–"


def _missing(value: object) -> bool:
    if value is None or value is pd.NA:
        return True
    return isinstance(value, float) and math.isnan(value)


def fmt_percent(value: float | None, digits: int = 2) -> str:
    """A proportion as a percentage, rounded half up.

    Examples
    --------
    >>> fmt_percent(282 / 320), fmt_percent(0.9), fmt_percent(float("nan"))
    ('88.13%', '90.00%', '–')
    """
    if _missing(value):
        return DASH
    exact = Decimal(repr(round(float(value) * 100, 10)))
    step = Decimal(1).scaleb(-digits)
    return f"{exact.quantize(step, rounding=ROUND_HALF_UP)}%"


def fmt_number(value: float | None, digits: int = 3) -> str:
    """A number with ``digits`` decimals, half up; integers stay integers; ``∞`` for infinity.

    (An effect size is infinite when every paired difference is the same non-zero value.)

    Examples
    --------
    >>> fmt_number(0.2185), fmt_number(7), fmt_number(None), fmt_number(float("-inf"))
    ('0.219', '7', '–', '−∞')
    """
    if _missing(value):
        return DASH
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if math.isinf(float(value)):
        return "∞" if float(value) > 0 else "−∞"
    exact = Decimal(repr(round(float(value), 12)))
    return str(exact.quantize(Decimal(1).scaleb(-digits), rounding=ROUND_HALF_UP))


def fmt_p(value: float | None) -> str:
    """A p-value with three significant digits (``< 1e-300`` for an underflow).

    Examples
    --------
    >>> fmt_p(0.2983720970096), fmt_p(3.305e-06), fmt_p(0.0)
    ('0.298', '3.31e-06', '< 1e-300')
    """
    if _missing(value):
        return DASH
    value = float(value)
    if value == 0.0:
        return "< 1e-300"
    return f"{value:.3g}" if value >= 1e-3 else f"{value:.2e}"


def to_csv(frame: pd.DataFrame, index: bool = False) -> str:
    """CSV text with full-precision floats (``%.10g``) and ``\\n`` line ends."""
    buffer = io.StringIO()
    frame.to_csv(buffer, index=index, float_format="%.10g", lineterminator="\n", na_rep="")
    return buffer.getvalue()


def _cells(frame: pd.DataFrame, index: bool) -> tuple[list[str], list[list[str]]]:
    header = [str(c) for c in frame.columns]
    rows = [[DASH if _missing(v) else str(v) for v in row]
            for row in frame.itertuples(index=False, name=None)]
    if index:
        header = [str(frame.index.name or ""), *header]
        rows = [[str(i), *r] for i, r in zip(frame.index, rows, strict=True)]
    return header, rows


def to_markdown(frame: pd.DataFrame, index: bool = False) -> str:
    """A GitHub-flavoured Markdown table of the (already formatted) frame.

    Examples
    --------
    >>> import pandas as pd
    >>> print(to_markdown(pd.DataFrame({"a": ["1"], "b": ["x|y"]})), end="")
    | a | b |
    | --- | --- |
    | 1 | x\\|y |
    """
    header, rows = _cells(frame, index)

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|").replace("\n", " ") for c in cells) + " |"

    return "\n".join([line(header), "| " + " | ".join("---" for _ in header) + " |",
                      *(line(r) for r in rows)]) + "\n"
