"""The behavioural model's parameters and the options of ``tart simulate participants``.

Two pydantic models, each range declared once, next to its field:

- :class:`SimulationModel`: the parameters of the behavioural model of
  :mod:`study.simulate` (defaults: the paper's human study, section IV-C:
  participants 66.88 % ± 16.93 % over 32 trials, 5–9 touches per trial);
- :class:`SimulateSettings`: the whole command, its files and folders (each
  checked to exist, or for the output not to be a file), labels, counts and the
  behavioural parameters it sets (``--accuracy``, ``--accuracy-sd``,
  ``--video-share``, whose ranges are the model's).

:meth:`SimulateSettings.from_options` validates the command line's text and
refuses a bad option in one line naming it (``--n 0: Input should be greater
than or equal to 1``). Kept apart from :mod:`study.simulate` (scipy) so that the
command line shows the defaults without importing it.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from protocols import TartError

__all__ = ["MODEL_OPTIONS", "SimulateSettings", "SimulationModel"]

_Share = Field(ge=0, le=1)
_Spread = Field(ge=0)


class SimulationModel(BaseModel):
    """Parameters of the behavioural model (see the module docstring); defaults: the paper.

    A pydantic model: each parameter's range is declared once, here, and checked
    on construction (``ValidationError`` names the parameter).

    Examples
    --------
    >>> SimulationModel().accuracy_sd  # the paper's participants: 66.88 % ± 16.93 %
    0.1693
    >>> SimulationModel(video_share=1.5)
    Traceback (most recent call last):
    ...
    pydantic_core._pydantic_core.ValidationError: 1 validation error for SimulationModel
    video_share
      Input should be less than or equal to 1 ...
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    accuracy_mean: float = Field(0.669, gt=0.25, lt=1)
    accuracy_sd: float = Field(0.1693, ge=0, le=0.5)
    difficulty_slope: float = 0.8
    touches_mean: float = Field(6.9, ge=5, le=9)
    touches_sd: Annotated[float, _Spread] = 0.45
    touches_slope: float = 0.6
    touches_noise_sd: Annotated[float, _Spread] = 1.0
    right_to_left: Annotated[float, _Share] = 0.2
    revisit_reference: Annotated[float, _Share] = 0.2
    revisit_chosen: Annotated[float, _Share] = 0.82
    style_concentration: float = Field(1.5, gt=0)
    dwell_median: float = Field(1.8, gt=0)
    dwell_person_sd: Annotated[float, _Spread] = 0.25
    dwell_object_sd: Annotated[float, _Spread] = 0.2
    dwell_noise_sd: Annotated[float, _Spread] = 0.2
    correction_rate: Annotated[float, _Share] = 0.03
    video_share: Annotated[float, _Share] = 0.0


_LABEL = r"[0-9A-Za-z]+"

MODEL_OPTIONS = {"accuracy": "accuracy_mean", "accuracy_sd": "accuracy_sd",
                 "video_share": "video_share"}
"""The behavioural-model parameters ``tart simulate participants`` sets: option → field."""


class SimulateSettings(BaseModel):
    """The options of ``tart simulate participants``, validated before any work.

    Each field is the option of the same name (``--design``, ``--n``, ...);
    ``model`` holds the behavioural model, of which ``--accuracy``,
    ``--accuracy-sd`` and ``--video-share`` set ``accuracy_mean``,
    ``accuracy_sd`` and ``video_share`` (their ranges are the model's).
    Whether the design has ``n`` participant orders and the similarity matrix
    every fabric is checked by :func:`simulate_participants`, before it writes.

    Examples
    --------
    >>> SimulateSettings.from_options({"design": "no/such/dir", "out": "data"})
    Traceback (most recent call last):
    ...
    protocols.errors.TartError: --design no/such/dir: no such file or folder
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    design: Path = Field(description="design folder (tart design --out) or *_design.tsv "
                                     "files' folder")
    out: Path = Field(description="data folder")
    n: int = Field(10, ge=1, description="participants")
    seed: int = Field(0, ge=0, description="simulation seed")
    similarity: Path | None = Field(
        None, description="fabric-similarity matrix (CSV/TSV, rows = reference fabric): a "
                          "confusion matrix as tart analyze writes (tables/confusion_*.csv) "
                          "or a pair similarity; drives layout difficulty and errors")
    prefix: str = Field("sim", description="prefix of the agent labels (letters and digits)")
    session: str = Field("01", description="session label (letters and digits)")
    force: bool = Field(False, description="overwrite records already there")
    model: SimulationModel = SimulationModel()

    @field_validator("prefix", "session")
    @classmethod
    def _label(cls, value: str) -> str:
        if not re.fullmatch(_LABEL, value):
            raise ValueError("a label is letters and digits only (BIDS)")
        return value

    @field_validator("design")
    @classmethod
    def _design_exists(cls, value: Path) -> Path:
        if not value.exists():
            raise ValueError("no such file or folder")
        return value

    @field_validator("similarity")
    @classmethod
    def _similarity_is_a_file(cls, value: Path | None) -> Path | None:
        if value is not None and not value.is_file():
            raise ValueError("no such file")
        return value

    @field_validator("out")
    @classmethod
    def _out_is_a_folder(cls, value: Path) -> Path:
        for folder in (value, *value.parents):
            if folder.exists():
                if not folder.is_dir():
                    raise ValueError(f"{folder} is a file, not a folder")
                break
        return value

    @classmethod
    def from_options(cls, options: dict[str, Any]) -> SimulateSettings:
        """Validate command-line values (``None``: the default), refusing a bad one.

        Parameters
        ----------
        options : dict
            Option name (``accuracy_sd`` for ``--accuracy-sd``) → value as given,
            ``None`` when unset.

        Returns
        -------
        SimulateSettings

        Raises
        ------
        protocols.TartError
            One line naming the first bad option, e.g. ``--video-share 1.5: Input
            should be less than or equal to 1``.
        """
        given = {k: v for k, v in options.items() if v is not None}
        model = {field: given.pop(option) for option, field in MODEL_OPTIONS.items()
                 if option in given}
        try:
            return cls(**given, **({"model": model} if model else {}))
        except ValidationError as exc:
            raise _refusal(exc) from None


def _refusal(exc: ValidationError) -> TartError:
    """The first fault of ``exc`` as one line naming its option (``--n 0: ...``)."""
    error = exc.errors()[0]
    loc = tuple(str(part) for part in error["loc"])
    fields = {field: option for option, field in MODEL_OPTIONS.items()}
    option = fields.get(loc[1], loc[1]) if loc[:1] == ("model",) and len(loc) > 1 else loc[0]
    flag = "--" + option.replace("_", "-")
    message = error["msg"].removeprefix("Value error, ")
    if error["type"] == "missing":
        return TartError(f"{flag} is required")
    given = error.get("input")
    shown = (" ''" if given == "" else f" {given}"
             if isinstance(given, str | int | float | Path) else "")
    return TartError(f"{flag}{shown}: {message}")
