"""ELAN ``.eaf`` files: the annotations of the chosen tiers, of any tier type, as coded events.

The file is parsed with pympi-ling; the times are those ELAN shows, also on
child tiers whose time slots carry no time and on symbolic tiers (see
:mod:`study.coding.elan_times`). A tier ELAN cannot time either is refused
with one line naming it and why; the other tiers are read.
"""

from __future__ import annotations

from pathlib import Path

from study.coding.elan_times import ElanTimes, TierError
from study.coding.errors import CodingError
from study.coding.events import CodedEvent
from study.coding.filekind import sniff

__all__ = ["read_elan"]


MAX_EAF_BYTES = 64 * 2**20
"""Largest ``.eaf`` read; an hour of densely coded video is a few MB."""


def _check_eaf(path: Path) -> None:
    """Refuse, before pympi parses it, an ``.eaf`` over :data:`MAX_EAF_BYTES` or one with a
    DTD (entity definitions: a "billion laughs", or an external entity naming a file).

    ELAN writes no DTD (an EAF names its XML schema), so any ``<!DOCTYPE`` is refused; the
    check reads up to the root element only. The media an EAF links (``MEDIA_URL``,
    ``LINKED_FILE_DESCRIPTOR``) are names in it, never opened by this import.
    """
    try:
        from defusedxml import DefusedXmlException
        from defusedxml.ElementTree import iterparse
    except ImportError:  # pragma: no cover - defusedxml is in the coding extra
        raise CodingError([f"{path}: reading ELAN files needs defusedxml "
                           "(pip install 'tart-suite[coding]')"]) from None
    size = path.stat().st_size
    if size > MAX_EAF_BYTES:
        raise CodingError([f"{path}: {size} bytes, over the {MAX_EAF_BYTES} an ELAN file may be; "
                           "refused unread"])
    try:
        for _event, _root in iterparse(str(path), events=("start",), forbid_dtd=True):
            break  # a DTD comes before the root element
    except DefusedXmlException as exc:
        raise CodingError([f"{path}: it declares a DTD ({type(exc).__name__}), which ELAN never "
                           "writes (entity definitions: a 'billion laughs' or external-entity "
                           "file?); refused unread"]) from None
    except Exception:  # malformed XML: pympi's own error names it below
        return


def read_elan(path: str | Path, tiers: list[str] | None = None
              ) -> tuple[list[CodedEvent], list[str]]:
    """Read every annotation of the chosen tiers of an ELAN ``.eaf`` file.

    Parameters
    ----------
    path : str or Path
        The ``.eaf`` file.
    tiers : list of str, optional
        The tiers to read (default: all). A tier not in the file is a fault.

    Returns
    -------
    events, faults
        Events in seconds of media time (``tier`` set, ``subject`` the tier's
        ``PARTICIPANT``), and one line per fault: a missing tier, or a tier
        refused because ELAN shows no time for some annotation of it.

    Raises
    ------
    CodingError
        When the file is missing or not a readable ``.eaf`` file.
    """
    try:
        from pympi.Elan import Eaf
    except ImportError:  # pragma: no cover - pympi-ling is in the coding extra
        raise CodingError([f"{path}: reading ELAN files needs pympi-ling "
                           "(pip install 'tart-suite[coding]')"]) from None
    path = Path(path)
    sniff(path)
    _check_eaf(path)
    try:
        eaf = Eaf(str(path))
    except Exception as exc:  # pympi raises KeyError, ParseError, ValueError ... on a bad file
        raise CodingError([f"{path}: not a readable ELAN .eaf file "
                           f"({type(exc).__name__}: {exc})"]) from None
    names = list(eaf.get_tier_names())
    faults = [f"{path}: no tier {t!r} (tiers: {', '.join(names)})" for t in tiers or []
              if t not in names]
    times = ElanTimes(eaf)
    events = []
    for tier in tiers or names:
        if tier not in names:
            continue
        try:
            annotations = times.annotations(tier)
        except TierError as exc:
            faults.append(f"{path}: tier {tier!r} refused: {exc.reason} (or leave the tier "
                          "out with 'tiers:' in the mapping file)")
            continue
        participant = eaf.tiers[tier][2].get("PARTICIPANT") or None
        for a in annotations:
            s0, s1 = a.start / 1000.0, a.stop / 1000.0
            where = f"{path}: tier {tier!r} at {s0:.3f} s"
            events.append(CodedEvent(str(a.value).strip(), s0, s1, where, participant,
                                     tier=tier))
    return events, faults
