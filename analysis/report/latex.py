"""The report's LaTeX tables: one booktabs ``tabular`` writer and the one escaping function.

Every ``.tex`` table the report writes comes from :func:`to_latex`, and every cell
and header goes through :func:`latex_escape`, so that a table ``\\input`` into a paper
compiles with ``pdflatex`` and nothing but ``\\usepackage{booktabs}``: the engine and
the default (OT1) or T1 font encoding of most journal templates (IEEEtran,
elsarticle, apa7), with no ``inputenc``, ``textcomp`` or Unicode fonts assumed.

- LaTeX's specials (``\\ & % # _ { } ~ ^``) become their text commands; ``$``, and
  ``< > |`` (which OT1 prints as ``¡ ¿ —``), are set in math; ``[ ]`` are braced (a cell
  starting with ``[`` would be read as the optional argument of ``\\\\`` or of a rule).
- No glyph comes from the TS1 (``textcomp``) fonts, which TeX Live draws as Type 3
  bitmaps where cm-super is not installed (Debian's texlive-latex-recommended): journals'
  PDF checkers (IEEE's PDF eXpress among them) flag Type 3 fonts.
- The report's symbols become LaTeX: ``≥`` → ``$\\geq$``, ``−`` → ``$-$``, ``χ²`` →
  ``$\\chi^{2}$`` (adjacent symbols share one ``$...$``), ``–`` → ``--``.
- A Latin letter with an accent becomes its accent command (``ä`` → ``\\"{a}``).
- Any other character is kept as it is, and the file's first line names it and says
  what it needs (a Unicode engine such as LuaLaTeX or XeLaTeX, or fonts that have it).
"""

from __future__ import annotations

import unicodedata

import pandas as pd

from analysis.report.tables import _cells

__all__ = ["SYMBOLS", "latex_escape", "needs", "to_latex"]

_TEXT = {
    "\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "#": r"\#", "_": r"\_",
    "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
    "[": "{[}", "]": "{]}", '"': "''",
    "–": "--", "—": "---", "…": r"\ldots{}",
    "‘": "`", "’": "'", "“": "``", "”": "''", "\u00a0": "~", "\u2009": r"\,", "\u202f": r"\,",
    "ß": r"\ss{}", "æ": r"\ae{}", "Æ": r"\AE{}", "œ": r"\oe{}",
    "Œ": r"\OE{}", "ø": r"\o{}", "Ø": r"\O{}", "ł": r"\l{}", "Ł": r"\L{}", "ı": r"\i{}",
    "¡": r"\textexclamdown{}", "¿": r"\textquestiondown{}",
}
"""Characters written as text-mode LaTeX (kernel commands that work in OT1 and T1)."""

_MATH = {
    "<": "<", ">": ">", "|": r"\vert", "−": "-", "±": r"\pm", "∓": r"\mp", "×": r"\times",
    "÷": r"\div", "·": r"\cdot", "≥": r"\geq", "≤": r"\leq", "≈": r"\approx", "≠": r"\neq",
    "≡": r"\equiv", "∝": r"\propto", "∞": r"\infty", "√": r"\surd", "∑": r"\sum",
    "∫": r"\int", "∂": r"\partial", "∇": r"\nabla", "∈": r"\in", "∉": r"\notin",
    "→": r"\rightarrow", "←": r"\leftarrow", "↔": r"\leftrightarrow", "⇒": r"\Rightarrow",
    "ℓ": r"\ell", "µ": r"\mu", "ϵ": r"\epsilon", "ϑ": r"\vartheta", "ϕ": r"\phi",
    "′": "'", "″": "''", "$": r"\$", "§": r"\mathsection", "¶": r"\mathparagraph",
}
"""Characters written in math mode: operators, relations, arrows; and ``$ § ¶``, which
text mode takes from the TS1 fonts (``textcomp``), drawn as Type 3 bitmaps where those
fonts have no Type 1 version (cm-super), as in Debian's texlive-latex-recommended."""

_GREEK = ["alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
          "lambda", "mu", "nu", "xi", "omicron", "pi", "rho", "sigma", "tau", "upsilon", "phi",
          "chi", "psi", "omega"]  # U+03B1 on, in order
_LATIN_CAPITALS = dict(zip("ΑΒΕΖΗΙΚΜΝΟΡΤΧ", "ABEZHIKMNOPTX", strict=True))
"""Greek capitals that LaTeX writes as the Latin letters they look like (it has no command)."""
for _k, _name in enumerate(_GREEK):
    _small, _capital = chr(0x3B1 + _k + (_k > 16)), chr(0x391 + _k + (_k > 16))  # no U+03A2
    _MATH[_small] = "o" if _name == "omicron" else f"\\{_name}"
    if _capital in _LATIN_CAPITALS:
        _TEXT[_capital] = _LATIN_CAPITALS[_capital]
    else:
        _MATH[_capital] = f"\\{_name.capitalize()}"
_MATH["ς"] = r"\varsigma"
_MATH["ε"] = r"\varepsilon"  # U+03B5 is drawn open, as \varepsilon; U+03F5 is \epsilon
_MATH["φ"] = r"\varphi"  # U+03C6 is drawn with a loop, as \varphi; U+03D5 is \phi

_SUPER = dict(zip("⁰¹²³⁴⁵⁶⁷⁸⁹⁺⁻⁼⁽⁾ⁱⁿˢᵗ°", [*"0123456789+-=()inst", r"\circ"], strict=True))
_SUB = dict(zip("₀₁₂₃₄₅₆₇₈₉₊₋₌₍₎", "0123456789+-=()", strict=True))

_ACCENTS = {"\u0301": "'", "\u0300": "`", "\u0302": "^", "\u0308": '"', "\u0303": "~",
            "\u0327": "c", "\u030a": "r", "\u030c": "v", "\u0304": "=", "\u0306": "u",
            "\u030b": "H", "\u0307": "."}
"""Combining accents and the kernel accent command of each (all work in OT1)."""


_LIGATURES = {("-", "-"), ("`", "`"), ("'", "'"), (",", ","), ("!", "`"), ("?", "`")}
"""Pairs of characters TeX's fonts join into one glyph (``--`` is an en dash); where two
pieces meet in one, ``{}`` keeps them apart, so ``a--b`` prints both hyphens."""


def _accented(ch: str) -> str | None:
    """``ä`` → ``\\"{a}``: a Latin letter and accents LaTeX's kernel has commands for."""
    base, *marks = unicodedata.normalize("NFD", ch)
    if not (base.isascii() and base.isalpha()) or not marks:
        return None
    if any(m not in _ACCENTS for m in marks):
        return None
    out = r"\i" if base == "i" else r"\j" if base == "j" else base
    for mark in marks:
        out = f"\\{_ACCENTS[mark]}{{{out}}}"
    return out


def _pieces(text: str) -> list[tuple[str, str]]:
    """Each character as (kind, LaTeX): kind ``text``, ``math``, ``sup``, ``sub`` or ``raw``."""
    out = []
    for ch in text:
        if ch in _SUPER:
            out.append(("sup", _SUPER[ch]))
        elif ch in _SUB:
            out.append(("sub", _SUB[ch]))
        elif ch in _MATH:
            out.append(("math", _MATH[ch]))
        elif ch in _TEXT:
            out.append(("text", _TEXT[ch]))
        elif ch in "\t\n\r\v\f" or (ch.isascii() and not ch.isprintable()):
            out.append(("text", " "))
        elif ch.isascii():
            out.append(("text", ch))
        elif (accented := _accented(ch)) is not None:
            out.append(("text", accented))
        else:
            out.append(("raw", ch))
    return out


def _math(pieces: list[tuple[str, str]]) -> str:
    """One ``$...$`` of adjacent math pieces; runs of super/subscripts share one group."""
    out = ""
    k = 0
    while k < len(pieces):
        kind, latex = pieces[k]
        if kind in ("sup", "sub"):
            run = ""
            while k < len(pieces) and pieces[k][0] == kind:
                run += pieces[k][1]
                k += 1
            out += f"{'^' if kind == 'sup' else '_'}{{{run}}}"
            continue
        if out and out[-1].isalpha() and latex[0].isalpha():
            out += " "
        out += latex
        k += 1
    return f"${out}$"


def latex_escape(text: object) -> str:
    """``text`` as LaTeX that ``pdflatex`` typesets with no package loaded.

    Parameters
    ----------
    text : object
        A cell or header (made a string with ``str``).

    Returns
    -------
    str
        The LaTeX source: specials escaped, the report's symbols as LaTeX (see the
        module's docstring); characters it has no LaTeX for are kept (:func:`needs`
        names them).

    Examples
    --------
    >>> print(latex_escape("χ² ≥ 3.84, p < 5%"))
    $\\chi^{2}$ $\\geq$ 3.84, p $<$ 5\\%
    >>> print(latex_escape("−0.25 ± 0.10 [a_b]"))
    $-$0.25 $\\pm$ 0.10 {[}a\\_b{]}
    """
    pieces = _pieces(str(text))
    out = []
    k = 0
    while k < len(pieces):
        if pieces[k][0] in ("math", "sup", "sub"):
            start = k
            while k < len(pieces) and pieces[k][0] in ("math", "sup", "sub"):
                k += 1
            out.append(_math(pieces[start:k]))
        else:
            text = pieces[k][1]
            if out and (out[-1][-1], text[0]) in _LIGATURES:
                out.append("{}")
            out.append(text)
            k += 1
    latex = "".join(out)
    return "{}" + latex if latex.startswith("*") else latex  # not `\\*` at a row's start


SYMBOLS: dict[str, str] = {ch: latex_escape(ch) for ch in (*_TEXT, *_MATH, *_SUPER, *_SUB)}
"""Every character :func:`latex_escape` writes as a command, and its LaTeX (accented Latin
letters, written by :func:`unicodedata.normalize` and an accent command, are not listed)."""


def needs(text: str) -> list[str]:
    """The characters of ``text`` that :func:`latex_escape` keeps as they are, in order.

    Examples
    --------
    >>> needs("Wolle 羊毛 ≥ 3"), needs("χ² ≥ 3.84")
    (['羊', '毛'], [])
    """
    return list(dict.fromkeys(latex for kind, latex in _pieces(text) if kind == "raw"))


def _comment(text: str) -> str:
    return "% " + " ".join(text.split())


def to_latex(frame: pd.DataFrame, index: bool = False, caption: str | None = None) -> str:
    """A booktabs ``tabular`` (``\\toprule``/``\\midrule``/``\\bottomrule``) of the frame.

    The first line says what the table needs: ``\\usepackage{booktabs}``, and, where a
    cell holds a character :func:`latex_escape` has no LaTeX for, that character and
    what typesets it. ``caption`` follows as a comment.

    Parameters
    ----------
    frame : pandas.DataFrame
        The formatted cells (missing ones print as ``–``).
    index : bool
        Write the index as the first column.
    caption : str, optional
        The table's title, written as a comment.

    Returns
    -------
    str
        The ``.tex`` file's text.

    Examples
    --------
    >>> import pandas as pd
    >>> print(to_latex(pd.DataFrame({"acc": ["90.00% ± 15.24%"]})), end="")
    % needs \\usepackage{booktabs}
    \\begin{tabular}{l}
    \\toprule
    acc \\\\
    \\midrule
    90.00\\% $\\pm$ 15.24\\% \\\\
    \\bottomrule
    \\end{tabular}
    """
    header, rows = _cells(frame, index)
    kept = needs("".join(header) + "".join(c for r in rows for c in r))
    first = "% needs \\usepackage{booktabs}"
    if kept:
        first += (", and for " + ", ".join(f"{ch} (U+{ord(ch):04X})" for ch in kept)
                  + " a Unicode engine (lualatex, xelatex) or fonts that have them")
    lines = [first]
    if caption:
        lines.append(_comment(caption))
    lines += [f"\\begin{{tabular}}{{{'l' * len(header)}}}", "\\toprule",
              " & ".join(latex_escape(h) for h in header) + r" \\", "\\midrule"]
    lines += [" & ".join(latex_escape(c) for c in r) + r" \\" for r in rows]
    lines += ["\\bottomrule", "\\end{tabular}"]
    return "\n".join(lines) + "\n"
