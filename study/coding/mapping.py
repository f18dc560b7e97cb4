"""The mapping file of a video coding: which code means which object, and what marks a trial.

A YAML protocol of kind ``video-coding``, loaded with
:func:`protocols.load_protocol` so that its errors name the file, line and
field::

    kind: video-coding
    objects:            # behaviour code / annotation value / modifier -> object 0-4
      ref: 0
      c1: 1
      c2: 2
      c3: 3
      c4: 4
    trial: trial        # code of a state spanning one trial (optional), or:
    # trial: {tier: trials}                  an ELAN tier, one annotation per trial
    # trial: {tier: trials, numbered: true}  ... whose values are the trial numbers
    # trial: {code: trial, numbered: true}   a BORIS state whose modifier is the number
    modifier: null      # objects coded as BORIS modifiers: {behavior: touch, set: 1}
    ignore: [comment]   # codes to leave out (optional)
    subject: null       # BORIS subject to keep (default: the only one)
    observation: null   # BORIS observation to keep (default: the only one)
    tiers: null         # ELAN tiers to read (default: all)
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, cast

from pydantic import Field, field_validator, model_validator

from protocols import load_protocol, register_protocol_kind
from protocols.protocol import ProtocolModel
from protocols.records import OBJECTS
from study.coding.events import subject_name

__all__ = ["ModifierObjects", "TrialMarker", "VideoCodingMapping", "load_mapping"]


class TrialMarker(ProtocolModel):
    """What marks a trial in the coding: a code, or an ELAN tier; optionally numbered."""

    code: str | None = Field(None, description="Code of a state event that spans one trial")
    tier: str | None = Field(None, description="ELAN tier whose every annotation spans one trial")
    numbered: bool = Field(False, description="The marker gives the trial number (ELAN: the "
                                              "annotation value; BORIS: its first modifier); "
                                              "else the n-th marker is the n-th trial")

    @model_validator(mode="after")
    def _one_kind(self) -> TrialMarker:
        if (self.code is None) == (self.tier is None):
            raise ValueError("give either 'code' (a state spanning a trial) or 'tier' (an ELAN "
                             "tier of trials)")
        return self

    def describe(self) -> str:
        """``"trial marker 'trial'"`` or ``"trial tier 'trials'"``, for messages."""
        what = f"trial marker {self.code!r}" if self.code is not None else \
            f"trial tier {self.tier!r}"
        return what + (" (numbered)" if self.numbered else "")


class ModifierObjects(ProtocolModel):
    """Objects coded as the modifier of one BORIS behaviour (``touch`` with modifier ``c1``)."""

    behavior: str = Field(description="The behaviour whose modifier names the object")
    set: int = Field(1, ge=1, description="Which modifier set (Modifier #n), from 1")


class VideoCodingMapping(ProtocolModel):
    """Codes of a video coding, mapped to objects 0-4 and to trial markers."""

    kind: str = Field("video-coding", pattern="^video-coding$")
    objects: dict[str, int] = Field(description="Code (or modifier) -> object (0 = reference, "
                                                "1-4)")
    trial: TrialMarker | None = Field(None, description="What marks a trial")
    modifier: ModifierObjects | None = Field(None, description="Objects coded as BORIS "
                                                               "modifiers of one behaviour")
    ignore: list[str] = Field(default_factory=list, description="Codes to leave out")
    subject: str | None = Field(None, description="BORIS subject to keep")
    observation: str | None = Field(None, description="BORIS observation id to keep")
    tiers: list[str] | None = Field(None, description="ELAN tiers to read (default: all)")

    @field_validator("trial", mode="before")
    @classmethod
    def _code_alone(cls, value: Any) -> Any:
        return {"code": value} if isinstance(value, str) else value

    @field_validator("subject")
    @classmethod
    def _no_focal(cls, value: str | None) -> str | None:
        return None if value is None else subject_name(value)

    @field_validator("objects")
    @classmethod
    def _objects_are_platforms(cls, objects: dict[str, int]) -> dict[str, int]:
        if not objects:
            raise ValueError("map at least one code to an object")
        for code, obj in objects.items():
            if obj not in OBJECTS:
                raise ValueError(f"code {code!r} maps to {obj}; objects are 0 (reference) to 4")
        return objects

    @model_validator(mode="after")
    def _codes_mean_one_thing(self) -> VideoCodingMapping:
        code = self.trial.code if self.trial is not None else None
        if code is not None and code in self.objects and self.modifier is None:
            raise ValueError(f"code {code!r} is both the trial marker and an object")
        if self.modifier is not None and code == self.modifier.behavior:
            raise ValueError(f"behaviour {code!r} is both the trial marker and the touch "
                             "behaviour of 'modifier'")
        both = sorted(set(self.ignore) & (set(self.objects) | {code}))
        if both:
            raise ValueError(f"code(s) {', '.join(both)} are both ignored and used")
        return self

    @property
    def trial_code(self) -> str | None:
        """The code of the trial marker (``None`` for none or a tier)."""
        return self.trial.code if self.trial is not None else None

    def read_tiers(self) -> list[str] | None:
        """ELAN tiers to read: ``tiers`` and the trial tier (``None``: all)."""
        if self.tiers is None:
            return None
        extra = [self.trial.tier] if self.trial is not None and self.trial.tier else []
        return list(dict.fromkeys([*self.tiers, *extra]))


register_protocol_kind("video-coding", VideoCodingMapping)


def load_mapping(path: str | Path) -> VideoCodingMapping:
    """Load and validate a mapping file (errors name the file, line and field)."""
    return cast(VideoCodingMapping, load_protocol(path, kind="video-coding"))
