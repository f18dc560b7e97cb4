"""The mapping file of a video coding: which code means which object, and which a trial.

A YAML protocol of kind ``video-coding``, loaded with
:func:`protocols.load_protocol` so that its errors name the file, line and
field::

    kind: video-coding
    objects:            # behaviour code / annotation value -> object 0-4
      ref: 0
      c1: 1
      c2: 2
      c3: 3
      c4: 4
    trial: trial        # code of a state spanning one trial (optional)
    ignore: [comment]   # codes to leave out (optional)
    subject: null       # BORIS subject to keep (default: the only one)
    tiers: null         # ELAN tiers to read (default: all)
"""

from __future__ import annotations

from pathlib import Path
from typing import cast

from pydantic import Field, field_validator, model_validator

from protocols import load_protocol, register_protocol_kind
from protocols.protocol import ProtocolModel
from protocols.records import OBJECTS

__all__ = ["VideoCodingMapping", "load_mapping"]


class VideoCodingMapping(ProtocolModel):
    """Codes of a video coding, mapped to objects 0-4 and to trial markers."""

    kind: str = Field("video-coding", pattern="^video-coding$")
    objects: dict[str, int] = Field(description="Code -> object (0 = reference, 1-4)")
    trial: str | None = Field(None, description="Code of a state event that spans one trial")
    ignore: list[str] = Field(default_factory=list, description="Codes to leave out")
    subject: str | None = Field(None, description="BORIS subject to keep")
    tiers: list[str] | None = Field(None, description="ELAN tiers to read (default: all)")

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
        if self.trial is not None and self.trial in self.objects:
            raise ValueError(f"code {self.trial!r} is both the trial marker and an object")
        both = sorted(set(self.ignore) & (set(self.objects) | {self.trial}))
        if both:
            raise ValueError(f"code(s) {', '.join(both)} are both ignored and used")
        return self


register_protocol_kind("video-coding", VideoCodingMapping)


def load_mapping(path: str | Path) -> VideoCodingMapping:
    """Load and validate a mapping file (errors name the file, line and field)."""
    return cast(VideoCodingMapping, load_protocol(path, kind="video-coding"))
