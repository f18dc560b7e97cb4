"""The options of ``tart power``: one pydantic model, checked before any work.

Each field of :class:`PowerSettings` is the option of the same name
(``humans_sd`` is ``--humans-sd``) with its default and its constraint declared
once, next to it; the command line (:mod:`analysis.cli`) keeps the option text as
given and :meth:`PowerSettings.from_options` validates all of it, refusing a bad
option in one line that names it (``--humans 1.5: Input should be less than or
equal to 1``). The defaults are the paper's human study (section IV-C, its
table of final accuracies, label ``table:experiment_acc``, the suite's Table
II): 32 trials per participant, participants 66.88 % ± 16.93 %, Variance
90.00 %. Kept apart from :mod:`analysis.power` (numpy, scipy) so that the
command line shows the defaults without importing them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from protocols import TartError

__all__ = ["MAX_DRAWS", "MAX_PARTICIPANTS", "PowerSettings"]

MAX_PARTICIPANTS = 1000
"""Largest study size ``tart power`` simulates."""

MAX_DRAWS = 10 ** 8
"""Most trial outcomes simulated at once per agent kind (``sims × participants ×
trials``: about 1 GB of memory at the largest study size)."""


class PowerSettings(BaseModel):
    """The options of ``tart power``, validated before any work (defaults: the paper).

    Each field is the option of the same name (``humans_sd``: ``--humans-sd``).

    Examples
    --------
    >>> PowerSettings(participants="4:6").participants
    (4, 5, 6)
    >>> PowerSettings.from_options({"humans": "1.5"})
    Traceback (most recent call last):
    ...
    protocols.errors.TartError: --humans 1.5: Input should be less than or equal to 1
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    participants: tuple[int, ...] = Field(
        tuple(range(4, 31)), description="study sizes: LOW:HIGH or a list, each 2 to "
                                         f"{MAX_PARTICIPANTS}")
    trials: int = Field(32, ge=1, le=1000, description="trials per participant")
    humans: float = Field(0.669, ge=0, le=1, description="participants' mean accuracy "
                                                         "(the paper's 66.88 %)")
    humans_sd: float = Field(0.1693, ge=0, le=0.5, description="SD of the participants' "
                             "accuracies (the paper's 16.93 %)")
    robot: float = Field(0.90, ge=0, le=1, description="the strategy's mean accuracy "
                                                       "(Variance's 90.00 %)")
    robot_sd: float = Field(0.0, ge=0, le=0.5, description="SD of the matched runs' "
                            "accuracies (0: the binomial spread alone)")
    js_difference: float = Field(0.05, ge=-1, le=1, description="JS difference to detect "
                                 "(distance to the strategy minus distance to the other "
                                 "participants)")
    js_sd: float = Field(0.05, gt=0, le=1, description="SD of that difference across "
                                                       "participants")
    layout_sd: float = Field(0.0, ge=0, le=5, description="SD of the layouts' logit "
                             "difficulty, the same layouts hard for participants and robot "
                             "(the simulator's difficulty with --similarity: 0.8)")
    tests: tuple[str, ...] = Field(("ttest", "wilcoxon", "mcnemar"), description=(
        "accuracy tests to simulate, comma-separated: mixed (the mixed model, the "
        "report's primary test; it fits every simulated study, 20-60 ms each), ttest, "
        "wilcoxon, mcnemar (clustered)"))
    workers: int = Field(1, ge=1, le=64, description="processes fitting the mixed model")
    alpha: float = Field(0.05, gt=0, lt=1, description="significance level (two-sided)")
    sims: int = Field(2000, ge=10, description="simulated studies per study size")
    seed: int = Field(0, ge=0, description="seed of the simulation")
    out: Path | None = Field(None, description="write power.csv, power.md and the figure "
                                               "power.png/.pdf here")

    @field_validator("participants", mode="before")
    @classmethod
    def _sizes(cls, value: Any) -> Any:
        if isinstance(value, str):
            text = value.strip()
            try:
                if ":" in text:
                    low, high = (int(v) for v in text.split(":", 1))
                    if low > high:
                        raise ValueError(f"LOW:HIGH needs LOW ≤ HIGH ({low} > {high})")
                    return tuple(range(low, high + 1))
                value = [int(v) for v in text.split(",") if v.strip()]
            except ValueError as exc:
                if "LOW ≤ HIGH" in str(exc):
                    raise
                raise ValueError("give LOW:HIGH (e.g. 4:30) or a list (e.g. 8,10,12)") from None
        return value

    @field_validator("tests", mode="before")
    @classmethod
    def _test_list(cls, value: Any) -> Any:
        if isinstance(value, str):
            value = tuple(v.strip() for v in value.split(",") if v.strip())
        known = ("mixed", "ttest", "wilcoxon", "mcnemar")
        for test in value:
            if test not in known:
                raise ValueError(f"{test!r} is not one of {', '.join(known)}")
        if not value:
            raise ValueError("give at least one test")
        if len(set(value)) != len(value):
            raise ValueError("a test appears twice")
        return tuple(sorted(value, key=known.index))

    @field_validator("participants")
    @classmethod
    def _sizes_in_range(cls, value: tuple[int, ...]) -> tuple[int, ...]:
        if not value:
            raise ValueError("give at least one study size")
        bad = [n for n in value if not 2 <= n <= MAX_PARTICIPANTS]
        if bad:
            raise ValueError(f"a study size must be 2 to {MAX_PARTICIPANTS} participants, "
                             f"not {bad[0]}")
        if len(set(value)) != len(value):
            raise ValueError("a study size appears twice")
        return value

    @field_validator("out")
    @classmethod
    def _out_is_a_folder(cls, value: Path | None) -> Path | None:
        if value is None:
            return value
        for folder in (value, *value.parents):
            if folder.exists():
                if not folder.is_dir():
                    raise ValueError(f"{folder} is a file, not a folder")
                break
        return value

    @model_validator(mode="after")
    def _fits_in_memory(self) -> PowerSettings:
        draws = self.sims * max(self.participants) * self.trials
        if draws > MAX_DRAWS:
            raise ValueError(f"--sims {self.sims} × --participants {max(self.participants)} "
                             f"× --trials {self.trials} = {draws:.2g} simulated trials per "
                             f"study size, over the {MAX_DRAWS:.0e} that fit in memory: "
                             "give fewer --sims")
        return self

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> PowerSettings:
        """Validate command-line values (``None``: the default), refusing a bad one.

        Parameters
        ----------
        options : mapping
            Field name → value as given (strings are parsed), ``None`` for unset.

        Returns
        -------
        PowerSettings

        Raises
        ------
        protocols.TartError
            One line naming the first bad option, e.g. ``--humans 1.5: Input should
            be less than or equal to 1``.
        """
        given = {k: v for k, v in options.items() if v is not None}
        try:
            return cls(**given)
        except ValidationError as exc:
            raise _refusal(exc) from None


def _refusal(exc: ValidationError) -> TartError:
    """The first fault of ``exc`` as one line naming its option (``--humans-sd 0.7: ...``)."""
    error = exc.errors()[0]
    message = error["msg"].removeprefix("Value error, ")
    if not error["loc"]:  # a rule between options: its message names them
        return TartError(message)
    flag = "--" + str(error["loc"][0]).replace("_", "-")
    if error["type"] == "missing":
        return TartError(f"{flag} is required")
    given = error.get("input")
    shown = (" ''" if given == "" else f" {given}"
             if isinstance(given, str | int | float | Path) else "")
    return TartError(f"{flag}{shown}: {message}")
