"""Times of the annotations of every ELAN tier type, as ELAN itself shows them.

An ELAN file holds five kinds of tier: top-level (time-alignable, every
annotation aligned), and child tiers of four stereotypes: *Time Subdivision*
and *Included In* (time-alignable annotations whose time slots may carry no
``TIME_VALUE``), *Symbolic Subdivision* and *Symbolic Association* (reference
annotations with no time slots at all). ELAN gives each one a time on screen;
this module computes the same times, following ELAN's own classes
(``mpi.eudico.server.corpora.clomimpl``):

- **Unaligned time slots** (``TimeProposer.calculateProposedTimesForPL``): for
  each parent annotation and each child tier, the child annotations' slots in
  time-order position; a run of ``count - 1`` unaligned slots between two
  known slots (aligned, or the parent's own begin and end) at times ``b`` and
  ``e`` gets ``b + k * ((e - b) // count)``, ``k = 1 … count - 1``
  (milliseconds, integer division as in Java). Parents are done before
  children, so a slot may be bounded by a slot proposed one level up.
- **Parent of a time-alignable child** (``AlignableAnnotation.getParentAnnotation``):
  Time Subdivision: the parent-tier annotation whose begin slot is the begin
  slot of the child's chain (children linked end slot to begin slot);
  Included In: the parent-tier annotation at the child's begin time.
- **Symbolic Subdivision** (``SymbolicSubdivision``): the ``n`` annotations
  referring to one parent, in ``PREVIOUS_ANNOTATION`` order, divide its
  interval evenly: the ``k``-th (from 0) runs from ``b + int(k * d / n)`` to
  ``b + int((k + 1) * d / n)``, ``d = e - b``.
- **Symbolic Association**: the parent's times.

Where ELAN itself has no time to show (an unaligned slot with no known slot
on one side, an annotation with no parent, a top-level annotation without a
time), the whole tier is refused with one line that names it and says why.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import Any

__all__ = ["ElanTimes", "TierError", "TimedAnnotation"]

TIME_SUBDIVISION = "Time_Subdivision"
INCLUDED_IN = "Included_In"
SYMBOLIC_SUBDIVISION = "Symbolic_Subdivision"
SYMBOLIC_ASSOCIATION = "Symbolic_Association"
STEREOTYPES = (TIME_SUBDIVISION, INCLUDED_IN, SYMBOLIC_SUBDIVISION, SYMBOLIC_ASSOCIATION)


class TierError(Exception):
    """A tier whose annotations ELAN cannot time either; ``str()`` is the reason."""

    def __init__(self, tier: str, reason: str):
        self.tier, self.reason = tier, reason
        super().__init__(reason)


@dataclass(frozen=True)
class TimedAnnotation:
    """An annotation with the times ELAN shows for it.

    Attributes
    ----------
    id : str
        ``ANNOTATION_ID``.
    tier : str
        ``TIER_ID``.
    start, stop : int
        Milliseconds.
    value : str
        ``ANNOTATION_VALUE``.
    interpolated : bool
        Whether a time is not the file's own (an unaligned slot, a symbolic tier).
    """

    id: str
    tier: str
    start: int
    stop: int
    value: str
    interpolated: bool


def _java_div(a: int, b: int) -> int:
    """Integer division truncating toward zero, as Java's ``long / long``."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b > 0) else -q


class ElanTimes:
    """The annotations of an ELAN file's tiers with their times (see the module docstring).

    Parameters
    ----------
    eaf : pympi.Elan.Eaf
        A parsed file (``eaf.tiers``, ``eaf.timeslots``, ``eaf.linguistic_types``).

    Examples
    --------
    >>> times = ElanTimes(eaf)  # doctest: +SKIP
    >>> times.annotations("words")  # doctest: +SKIP
    [TimedAnnotation(id='a410', tier='words', start=8000, stop=8600, ...), ...]
    """

    def __init__(self, eaf: Any):
        self.eaf = eaf
        self.index = {slot: i for i, slot in enumerate(eaf.timeslots)}
        self.aligned: dict[str, int | None] = dict(eaf.timeslots)
        self.proposed: dict[str, int] = {}
        self._done: dict[str, list[TimedAnnotation]] = {}
        self._by_id: dict[str, TimedAnnotation] = {}

    # --- tier structure ---------------------------------------------------------------------
    def stereotype(self, tier: str) -> str | None:
        """The tier's constraint (``None`` for a top-level tier); refuses an inconsistent tier."""
        attrib = self.eaf.tiers[tier][2]
        lt = attrib.get("LINGUISTIC_TYPE_REF")
        if lt not in self.eaf.linguistic_types:
            raise TierError(tier, f"its linguistic type {lt!r} is not defined in the file")
        stereo = self.eaf.linguistic_types[lt].get("CONSTRAINTS")
        parent = attrib.get("PARENT_REF")
        if stereo is None and parent:
            raise TierError(tier, f"it has a parent tier ({parent!r}) but its type {lt!r} "
                                  "has no constraint")
        if stereo is not None and stereo not in STEREOTYPES:
            raise TierError(tier, f"its type has the unknown constraint {stereo!r}")
        if stereo is not None and not parent:
            raise TierError(tier, f"its type is {stereo} but it has no parent tier")
        if parent and parent not in self.eaf.tiers:
            raise TierError(tier, f"its parent tier {parent!r} is not in the file")
        return stereo

    def _time(self, slot: str) -> int | None:
        value = self.aligned.get(slot)
        return value if value is not None else self.proposed.get(slot)

    # --- the public entry -------------------------------------------------------------------
    def annotations(self, tier: str, _seen: tuple[str, ...] = ()) -> list[TimedAnnotation]:
        """The tier's annotations with their times, in time order.

        Raises
        ------
        TierError
            When ELAN shows no time for an annotation of the tier (or of a
            tier above it).
        """
        if tier in self._done:
            return self._done[tier]
        if tier in _seen:
            raise TierError(tier, "its parent tiers form a cycle")
        stereo = self.stereotype(tier)
        parent = self.eaf.tiers[tier][2].get("PARENT_REF")
        if parent:
            try:
                self.annotations(parent, (*_seen, tier))
            except TierError as exc:
                raise TierError(tier, f"its parent tier {exc.tier!r} cannot be timed: "
                                      f"{exc.reason}") from None
        if stereo is None:
            result = self._top_level(tier)
        elif stereo in (TIME_SUBDIVISION, INCLUDED_IN):
            result = self._alignable_child(tier, stereo, parent)
        else:
            result = self._symbolic(tier, stereo)
        result.sort(key=lambda a: (a.start, a.stop, a.id))
        self._done[tier] = result
        self._by_id.update((a.id, a) for a in result)
        return result

    # --- time-alignable tiers ---------------------------------------------------------------
    def _top_level(self, tier: str) -> list[TimedAnnotation]:
        aligned, refs = self.eaf.tiers[tier][0], self.eaf.tiers[tier][1]
        if refs:
            raise TierError(tier, "a top-level tier holding reference annotations")
        out = []
        for aid, (b, e, value, _svg) in aligned.items():
            tb, te = self.aligned.get(b), self.aligned.get(e)
            if tb is None or te is None:
                raise TierError(tier, f"annotation {aid} ({value!r}) of a top-level tier has "
                                      "a time slot without a time, which ELAN cannot show "
                                      "either; align it in ELAN")
            out.append(TimedAnnotation(aid, tier, tb, te, value, False))
        return out

    def _parent_of(self, tier: str, stereo: str, parent: str) -> dict[str, TimedAnnotation]:
        """child annotation id -> its parent annotation (already timed)."""
        aligned = self.eaf.tiers[tier][0]
        parents = self._done[parent]
        if self.stereotype(parent) in (SYMBOLIC_SUBDIVISION, SYMBOLIC_ASSOCIATION):
            raise TierError(tier, f"a time-alignable tier under the symbolic tier {parent!r}")
        found: dict[str, TimedAnnotation] = {}
        if stereo == TIME_SUBDIVISION:
            by_end = {e: aid for aid, (_b, e, _v, _s) in aligned.items()}
            begins = {self.eaf.tiers[parent][0][p.id][0]: p for p in parents}
            for aid, (b, _e, value, _s) in aligned.items():
                first, steps = b, 0
                while first in by_end and steps <= len(aligned):
                    first = aligned[by_end[first]][0]
                    steps += 1
                if first not in begins:
                    raise TierError(tier, f"annotation {aid} ({value!r}) is not part of a "
                                          f"subdivision of an annotation of {parent!r}")
                found[aid] = begins[first]
        else:
            for aid, (b, _e, value, _s) in aligned.items():
                t = self.aligned.get(b)
                if t is None:
                    raise TierError(tier, f"annotation {aid} ({value!r}) of an Included In "
                                          "tier begins at a time slot without a time, so "
                                          "ELAN finds no parent for it; align it in ELAN")
                hit = [p for p in parents if p.start <= t < p.stop]
                if not hit:
                    raise TierError(tier, f"annotation {aid} ({value!r}) at {t} ms is in no "
                                          f"annotation of its parent tier {parent!r}")
                found[aid] = hit[0]
        return found

    def _alignable_child(self, tier: str, stereo: str, parent: str) -> list[TimedAnnotation]:
        aligned = self.eaf.tiers[tier][0]
        if self.eaf.tiers[tier][1]:
            raise TierError(tier, f"a {stereo} tier holding reference annotations")
        parent_of = self._parent_of(tier, stereo, parent)
        groups: dict[str, list[str]] = defaultdict(list)
        for aid, p in parent_of.items():
            groups[p.id].append(aid)
        for pid, children in groups.items():
            self._propose(tier, self._by_id[pid], parent, children)
        out = []
        for aid, (b, e, value, _s) in aligned.items():
            tb, te = self._time(b), self._time(e)
            assert tb is not None and te is not None  # _propose refused otherwise
            out.append(TimedAnnotation(aid, tier, tb, te, value,
                                       self.aligned.get(b) is None or self.aligned.get(e) is None))
        return out

    def _propose(self, tier: str, parent: TimedAnnotation, parent_tier: str,
                 children: list[str]) -> None:
        """ELAN's proposed times of the unaligned slots of one parent's children on one tier."""
        aligned = self.eaf.tiers[tier][0]
        pb, pe = self.eaf.tiers[parent_tier][0][parent.id][:2]
        slots = sorted({s for aid in children for s in aligned[aid][:2]},
                       key=lambda s: self.index.get(s, -1))
        missing = [s for s in slots if s not in self.index]
        if missing:
            raise TierError(tier, f"time slot {missing[0]} is not in the file's TIME_ORDER")
        done = {pb, pe}
        begin: int | None = None  # index in slots of the known slot before a run
        for j, slot in enumerate(slots):
            known = self.aligned.get(slot) is not None or slot in done
            if not known:
                if begin is None:
                    if j == 0:
                        raise self._no_bound(tier, slot, "before")
                    begin = j - 1
                continue
            if begin is not None:
                b_time, e_time = self._time(slots[begin]), self._time(slot)
                assert b_time is not None and e_time is not None
                count = j - begin
                step = _java_div(e_time - b_time, count)
                for k in range(1, count):
                    self.proposed[slots[begin + k]] = b_time + k * step
                    done.add(slots[begin + k])
                begin = None
        if begin is not None:
            raise self._no_bound(tier, slots[begin + 1], "after")

    def _no_bound(self, tier: str, slot: str, side: str) -> TierError:
        return TierError(tier, f"time slot {slot} has no time and no aligned slot {side} it "
                               "within its parent annotation, so ELAN cannot place it either; "
                               "align it in ELAN")

    # --- symbolic tiers ---------------------------------------------------------------------
    def _symbolic(self, tier: str, stereo: str) -> list[TimedAnnotation]:
        aligned, refs = self.eaf.tiers[tier][0], self.eaf.tiers[tier][1]
        if aligned:
            raise TierError(tier, f"a {stereo.replace('_', ' ')} tier holding time-alignable "
                                  "annotations")
        by_parent: dict[str, list[str]] = defaultdict(list)
        for aid, (ref, value, _prev, _svg) in refs.items():
            if ref not in self._by_id:
                raise TierError(tier, f"annotation {aid} ({value!r}) refers to {ref}, which is "
                                      "not an annotation of its parent tier")
            by_parent[ref].append(aid)
        out = []
        for ref, children in by_parent.items():
            p = self._by_id[ref]
            if stereo == SYMBOLIC_ASSOCIATION:
                if len(children) > 1:
                    raise TierError(tier, f"annotations {', '.join(children)} all refer to "
                                          f"{ref}; a Symbolic Association allows one")
                aid = children[0]
                out.append(TimedAnnotation(aid, tier, p.start, p.stop, refs[aid][1], True))
                continue
            chain = self._chain(tier, ref, children)
            n, d = len(chain), p.stop - p.start
            for k, aid in enumerate(chain):
                out.append(TimedAnnotation(aid, tier, p.start + int(k * d / n),
                                           p.start + int((k + 1) * d / n), refs[aid][1], True))
        return out

    def _chain(self, tier: str, ref: str, children: list[str]) -> list[str]:
        refs = self.eaf.tiers[tier][1]
        first = [a for a in children if refs[a][2] is None]
        following = {refs[a][2]: a for a in children if refs[a][2] is not None}
        if len(first) != 1:
            raise TierError(tier, f"the subdivision of {ref} has {len(first)} first "
                                  "annotations (no PREVIOUS_ANNOTATION); it needs one")
        chain = first
        while chain[-1] in following and len(chain) <= len(children):
            chain.append(following[chain[-1]])
        if len(chain) != len(children):
            raise TierError(tier, f"the subdivision of {ref} is not one chain of "
                                  "PREVIOUS_ANNOTATION links")
        return chain
