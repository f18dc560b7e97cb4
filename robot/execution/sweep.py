"""Sweeps: a grid of robot runs (the paper's ablations, its model comparison) as one file.

A ``robot-sweep`` file names a base ``robot-run`` protocol (a file, a shipped
protocol's name, or inline) and the cells to run it in: named cells (each a
set of dotted fields, e.g. Table I's rows ``DA, DR=0.25`` ...), a grid over
dotted fields (every combination), or both (every named cell crossed with
the grid). A cell *is* the base protocol with ``--set`` overrides: the
sweep's ``set``, the cell's ``set``, its grid values, ``name`` (the cell's
name, which becomes the ``configuration`` Table I groups by) and ``label``
(the cell's label, which prefixes its run labels), then any ``--set`` of the
command line. So one cell of a sweep gives the same records as::

    tart robot run BASE.yaml --out OUT/<label> --set name=... --set label=... --set ...

(timing columns aside), and its records go to ``OUT/<label>/derivatives/tart-robot/``.

Every cell is validated, and planned, before any trial starts: an unknown
field, an empty grid, a value the protocol refuses or a missing weights file
is one located line (``sweep.yaml: line 9: cell 'DR=0.5': model.dropout:
...``) and exit status 2.

Example file::

    kind: robot-sweep
    name: ablation
    base: robot-default.yaml          # relative to this file, or a shipped name
    set: {strategies: [variance, entropy, random, yoto], budgets: [25]}
    cells:
      - {name: "DA, DR=0.25", label: da025, set: {model.augment: true, model.dropout: 0.25}}
      - {name: "No DA", label: noda, set: {model.augment: false}}
    grid:
      seed: [0, 1]                    # optional: every cell at every value

:func:`run_sweep` runs it: in this process with one worker, else every trial of
every cell as a Ray task (:mod:`robot.execution.ray_cluster`), the driver committing the
records (:func:`robot.execution.driver.execute_plans`).
"""

from __future__ import annotations

import copy
import itertools
import json
import re
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, cast

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from protocols import ProtocolError, TartError, packaged_protocol, register_protocol_kind
from protocols.protocol import (
    ProtocolModel,
    line_of,
    load_protocol,
    read_protocol_data,
    validate_protocol,
)
from robot.execution.driver import (
    InProcessExecutor,
    PlanJob,
    RunSummary,
    execute_plans,
    make_protocol_sensor,
    protocol_provenance,
    resolve_settings,
)
from robot.runs.plan import RunPlan, plan_protocol
from robot.runs.run_protocol import RobotRunProtocol
from robot.sensors.interface import Sensor

__all__ = ["RobotSweep", "Sweep", "SweepCell", "SweepCellSpec", "SweepOptions", "SweepSummary",
           "load_sweep", "run_sweep"]

_LABEL = re.compile(r"^[0-9a-zA-Z]+$")


class SweepCellSpec(ProtocolModel):
    """One named cell of a sweep file: its name, run-label prefix and fields."""

    name: str = Field(min_length=1)
    label: str | None = Field(None, pattern=r"^[0-9a-zA-Z]+$",
                              description="Run-label prefix and folder (default: from the name)")
    set: dict[str, Any] = Field(default_factory=dict,
                                description="Dotted fields of the base protocol, e.g. "
                                            "model.dropout: 0.15")


class RobotSweep(ProtocolModel):
    """A ``robot-sweep`` file: a base robot-run protocol and the cells to run it in."""

    kind: Literal["robot-sweep"]
    name: str
    description: str = ""
    base: str | dict[str, Any] = Field(
        description="The base robot-run protocol: a path (relative to this file), a shipped "
                    "protocol's name, or the protocol inline")
    set: dict[str, Any] = Field(default_factory=dict,
                                description="Dotted fields set in every cell")
    grid: dict[str, list[Any]] = Field(default_factory=dict,
                                       description="Dotted field -> values; every combination "
                                                   "is a cell (crossed with the named cells)")
    cells: list[SweepCellSpec] = Field(default_factory=list)


register_protocol_kind("robot-sweep", RobotSweep)


@dataclass
class SweepCell:
    """One validated cell: its protocol, where its paths resolve, its records' folder."""

    name: str
    label: str
    overrides: list[str]
    protocol: RobotRunProtocol
    protocol_path: Path  # the base file (the sweep file for an inline base)
    base_dir: Path  # relative paths of the protocol resolve here
    line: int | None = None

    def folder(self, out: str | Path) -> Path:
        """``OUT/<label>``: the data folder of this cell's records."""
        return Path(out) / self.label


@dataclass
class Sweep:
    """A loaded sweep file: its model and every cell, validated."""

    path: Path
    spec: RobotSweep
    cells: list[SweepCell] = field(default_factory=list)


def _slug(text: str) -> str:
    return "".join(ch for ch in str(text) if ch.isalnum())


def _value_text(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False)  # JSON is YAML: the override reads it back


def _show(value: Any) -> str:
    return value if isinstance(value, str) else _value_text(value)


def _base_source(sweep: Sweep, raw: dict[str, Any]) -> tuple[dict[str, Any], Path, Path]:
    """The base protocol's raw data (with lines), the file it is in and its folder."""
    base = sweep.spec.base
    if isinstance(base, dict):
        return raw["base"], sweep.path, sweep.path.resolve().parent
    where = f"{sweep.path}: line {line_of(raw, ('base',))}"
    candidate = Path(base)
    if not candidate.is_absolute():
        candidate = sweep.path.parent / candidate
    if not candidate.exists():
        if Path(base).suffix in (".yaml", ".yml") or "/" in base:
            raise ProtocolError(f"{where}: base: no such protocol file {candidate}")
        try:
            candidate = packaged_protocol(base)
        except ProtocolError as exc:
            raise ProtocolError(f"{where}: base: {exc}") from None
    return read_protocol_data(candidate), candidate, candidate.resolve().parent


def _check_model(cell: SweepCell, sweep_path: Path) -> None:
    """The cell's model against the registry: its weights file (given if needed, taken at
    all, present) and its input size."""
    from robot.model.registry import WEIGHTS_KINDS, ModelError, model_spec, weights_file

    settings = resolve_settings(cell.protocol, cell.base_dir)
    where = f"{sweep_path}: line {cell.line}: cell {cell.name!r}" if cell.line else (
        f"{sweep_path}: cell {cell.name!r}")
    spec = model_spec(settings.name)
    try:
        spec.check_weights(settings.weights)
    except ModelError as exc:
        raise ProtocolError(f"{where}: model.weights: {exc}") from None
    if settings.weights and spec.weights and not weights_file(spec, settings.weights).is_file():
        raise ProtocolError(f"{where}: model.weights: {settings.weights}: no such file "
                            f"({spec.name} takes {WEIGHTS_KINDS[spec.weights]}; see "
                            "docs/robot-runs.md, 'Sweeps')")
    try:
        spec.check_input(settings.input_size)
    except ModelError as exc:
        rows, cols = settings.input_size
        raise ProtocolError(f"{where}: model.input_size: {rows}x{cols}: {exc}") from None


def load_sweep(path: str | Path, overrides: list[str] | None = None) -> Sweep:
    """Load a ``robot-sweep`` file and validate every one of its cells.

    Parameters
    ----------
    path
        The sweep file, or the name of a shipped one (``robot-sweep-ablation``).
    overrides
        ``key=value`` fields set in every cell after the file's own (``--set``
        on the command line, e.g. ``layouts.random.trials=2``).

    Returns
    -------
    Sweep

    Raises
    ------
    protocols.ProtocolError
        One located line per fault: the sweep file's line and cell, or the base
        file's line for a fault of the base protocol itself.

    Examples
    --------
    >>> sweep = load_sweep("robot-sweep-ablation")
    >>> [c.name for c in sweep.cells][:2], sweep.cells[0].protocol.model.dropout
    (['DA, DR=0.25', 'No DA'], 0.25)
    """
    path = Path(path)
    if path.suffix not in (".yaml", ".yml") and not path.exists():
        path = packaged_protocol(str(path))
    spec = cast(RobotSweep, load_protocol(path, kind="robot-sweep"))
    raw = read_protocol_data(path)
    sweep = Sweep(path, spec)
    base_data, base_path, base_dir = _base_source(sweep, raw)
    named: list[tuple[SweepCellSpec | None, int]] = [
        (cell, i) for i, cell in enumerate(spec.cells)] or [(None, -1)]
    grid_keys = list(spec.grid)
    for key in grid_keys:
        if not spec.grid[key]:
            raise ProtocolError(f"{path}: line {line_of(raw, ('grid', key))}: grid.{key}: no "
                                "values (give at least one)")
    combos = list(itertools.product(*(spec.grid[k] for k in grid_keys))) if grid_keys else [()]
    if not spec.cells and not grid_keys:
        raise ProtocolError(f"{path}: the sweep has no cells: give 'cells' or a 'grid'")
    seen: dict[str, str] = {}
    for (cell, index), combo in itertools.product(named, combos):
        origins: dict[str, str] = {}
        items: list[str] = []
        parts = [cell.name] if cell is not None else []
        labels = [cell.label or _slug(cell.name)] if cell is not None else []
        for key, value in spec.set.items():
            text = f"{key}={_value_text(value)}"
            items.append(text)
            origins[text] = ("set", key)  # type: ignore[assignment]
        if cell is not None:
            for key, value in cell.set.items():
                text = f"{key}={_value_text(value)}"
                items.append(text)
                origins[text] = ("cells", index, "set", key)  # type: ignore[assignment]
        for key, value in zip(grid_keys, combo, strict=True):
            text = f"{key}={_value_text(value)}"
            items.append(text)
            origins[text] = ("grid", key)  # type: ignore[assignment]
            short = key.rsplit(".", 1)[-1]
            parts.append(f"{short}={_show(value)}")
            labels.append(_slug(short) + _slug(_show(value)))
        name = ", ".join(parts)
        label = "".join(labels)
        if not _LABEL.match(label):
            raise ProtocolError(f"{path}: cell {name!r}: its label {label!r} is not letters "
                                "and digits; give the cell a 'label'")
        cell_line = line_of(raw, ("cells", index, "name")) if cell is not None else (
            line_of(raw, ("grid", grid_keys[0])) if grid_keys else None)
        if label in seen:
            raise ProtocolError(f"{path}: line {cell_line}: cells {seen[label]!r} and {name!r} "
                                f"would share the label {label!r}; give one a 'label'")
        seen[label] = name
        items += [f"name={_value_text(name)}", f"label={_value_text(label)}"]
        where = {text: f"{path}: line {line_of(raw, loc)}: cell {name!r}"
                 for text, loc in origins.items()}
        for text in overrides or []:
            items.append(text)
            where[text] = f"{path} (--set {text}): cell {name!r}"
        try:
            protocol = validate_protocol(copy.deepcopy(base_data), base_path, "robot-run",
                                         items, where)
        except ProtocolError as exc:
            raise ProtocolError(str(exc)) from None
        protocol = cast(RobotRunProtocol, protocol)
        sweep_cell = SweepCell(name, label, items, protocol, base_path, base_dir, cell_line)
        if protocol.arm.kind != "none":
            raise ProtocolError(f"{path}: line {cell_line}: cell {name!r}: arm.kind: a sweep "
                                "runs simulated or replayed touches only (arm: none); run a "
                                "hardware configuration with `tart robot run`")
        _check_model(sweep_cell, path)
        sweep.cells.append(sweep_cell)
    return sweep


@dataclass
class SweepSummary:
    """What :func:`run_sweep` did: one :class:`~robot.execution.driver.RunSummary` per cell."""

    sweep: Sweep
    summaries: list[RunSummary]
    out: Path
    workers: int
    placements: list[Any] = field(default_factory=list)  # Ray: (task, Placement) per trial

    def table(self) -> str:
        """Per cell: trials run / skipped, and the per-trial compute (median, mean, total)."""
        lines = [f"{'cell':<28} {'run':>5} {'done':>5} {'median s':>9} {'mean s':>8} "
                 f"{'total s':>9}"]
        for cell, summary in zip(self.sweep.cells, self.summaries, strict=True):
            values = summary.compute_s
            median = f"{statistics.median(values):.2f}" if values else "–"
            mean = f"{statistics.fmean(values):.2f}" if values else "–"
            lines.append(f"{cell.name[:28]:<28} {summary.trials_run:>5} "
                         f"{summary.trials_skipped:>5} {median:>9} {mean:>8} "
                         f"{sum(values):>9.1f}")
        return "\n".join(lines)


class SweepOptions(BaseModel):
    """The options of :func:`run_sweep` (``tart robot sweep``), checked before the sweep file
    is read; the file itself is checked by :func:`load_sweep`, every cell before any trial.

    Parameters
    ----------
    sweep : str
        The sweep file, or a shipped sweep's name.
    out : Path
        The data folder (not a file).
    workers : int or None
        Trials at once, at least 1 (``None``: all CPUs, on Ray).
    address : str or None
        ``auto``, ``HOST:PORT`` or ``ray://HOST:PORT`` of a running Ray cluster.
    overrides : tuple of str
        ``KEY=VALUE`` fields set in every cell.
    progress : bool
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    sweep: str = Field(min_length=1)
    out: Path
    workers: int | None = Field(None, ge=1)
    address: str | None = Field(None, pattern=r"^(auto|(ray://)?[^\s:/]+:[0-9]{1,5})$")
    overrides: tuple[str, ...] = ()
    progress: bool = True

    @field_validator("out")
    @classmethod
    def _a_folder(cls, out: Path) -> Path:
        if out.exists() and not out.is_dir():
            raise ValueError(f"{out}: is a file, not a folder")
        return out

    @field_validator("overrides")
    @classmethod
    def _key_value(cls, overrides: tuple[str, ...]) -> tuple[str, ...]:
        bad = [o for o in overrides if not re.match(r"^[^=\s]+=", o)]
        if bad:
            raise ValueError(f"expected KEY=VALUE, got {bad[0]!r}")
        return overrides


def _sensor_key(cell: SweepCell) -> tuple[str, str]:
    return cell.protocol.sensor.model_dump_json(), str(cell.base_dir)


def run_sweep(path: str | Path, out: str | Path, *, workers: int | None = None,
              address: str | None = None, overrides: list[str] | None = None,
              progress: bool = True, max_in_flight: int | None = None) -> SweepSummary:
    """Validate and plan every cell of a sweep, then run every trial not yet on disk.

    Parameters
    ----------
    path
        The ``robot-sweep`` file (or a shipped one's name).
    out
        Data folder: cell ``<label>``'s records go to ``out/<label>/derivatives/tart-robot/``.
    workers
        ``1``: run in this process, without Ray. Otherwise trials run as Ray
        tasks: on a local Ray with this many CPUs (default: all), or, with
        ``address``, at most this many at once on the cluster.
    address
        ``"auto"`` or ``HOST:PORT`` of a running Ray cluster (``ray start``).
    overrides
        ``key=value`` fields set in every cell (see :func:`load_sweep`).
    progress
        Show a progress bar across the whole sweep.
    max_in_flight
        Ray: most trials submitted at once (default: twice the CPUs, or ``workers``
        with ``address``).

    Returns
    -------
    SweepSummary
    """
    try:
        SweepOptions(sweep=str(path), out=Path(out), workers=workers, address=address,
                     overrides=tuple(overrides or ()), progress=progress)
    except ValidationError as exc:
        raise TartError("; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}"
                                  for e in exc.errors())) from None
    sweep = load_sweep(path, overrides)
    in_process = workers == 1 and address is None
    if not in_process:
        from robot.execution.ray_cluster import import_ray

        import_ray()  # the one-line error, before anything is planned
    sensors: dict[tuple[str, str], Sensor] = {}
    jobs: list[PlanJob] = []
    try:
        for cell in sweep.cells:
            key = _sensor_key(cell)
            try:
                if key not in sensors:
                    sensors[key] = make_protocol_sensor(cell.protocol, cell.base_dir)
                plan: RunPlan = plan_protocol(cell.protocol, cell.base_dir,
                                              fabrics=sensors[key].fabrics)
            except TartError as exc:
                line = f": line {cell.line}" if cell.line else ""
                raise TartError(f"{sweep.path}{line}: cell {cell.name!r}: {exc}") from None
            provenance = {**protocol_provenance(cell.protocol_path, cell.protocol,
                                                cell.overrides),
                          "sweep": {"file": str(sweep.path), "name": sweep.spec.name,
                                    "cell": cell.name}}
            jobs.append(PlanJob(plan, resolve_settings(cell.protocol, cell.base_dir),
                                cell.folder(out), provenance, cell.name))
        if in_process:
            executor: Any = InProcessExecutor([sensors[_sensor_key(c)] for c in sweep.cells])
        else:
            for sensor in sensors.values():
                sensor.close()
            sensors.clear()
            from robot.execution.ray_cluster import RayExecutor

            executor = RayExecutor([(c.protocol, c.base_dir) for c in sweep.cells],
                                   address=address,
                                   num_cpus=None if address else workers,
                                   max_in_flight=max_in_flight or (workers if address else None))
        summaries = execute_plans(jobs, executor, progress=progress, description=sweep.spec.name)
    finally:
        for sensor in sensors.values():
            sensor.close()
    return SweepSummary(sweep, summaries, Path(out), workers or 0,
                        list(getattr(executor, "placements", [])))
