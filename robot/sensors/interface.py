"""The tactile ``Sensor`` interface that every data source implements.

A sensor turns one *touch* of one object into one tactile image. The interface
is deliberately small and gymnasium-like, so that the synthetic fabrics
(:class:`robot.sensors.synthetic.SyntheticSensor`), dataset replay
(:class:`robot.sensors.replay.ReplaySensor`) and a live GelSight Mini behind an arm
are interchangeable in the trial loop:

- :meth:`Sensor.reset` starts a trial and (re)seeds the sensor's own random
  generator (:attr:`Sensor.np_random`), like ``gymnasium.Env.reset(seed=...)``;
- :meth:`Sensor.touch` presses the object at a :class:`TouchPose` and returns a
  :class:`TactileReading`: a 240×320×3 ``uint8`` RGB image (the GelSight Mini's
  output after its usual border crop), the touch's duration in seconds and a
  metadata dict.

The pose is chosen by the caller (the trial loop) from its own seeded generator
with :func:`sample_pose`, so the same seed gives the same touches whatever the
backend. A backend uses what it can of the pose: the synthetic sensor renders
it exactly, replay draws a recorded sample (whose pose was randomised when it
was recorded), and a live arm executes it.

:func:`check_sensor` runs any backend through the contract, like gymnasium's
``env_checker``.

Examples
--------
>>> import numpy as np
>>> pose = sample_pose(np.random.default_rng(0))
>>> -180.0 <= pose.yaw_deg < 180.0, 0.2 <= pose.depth_mm <= 0.8
(True, True)
"""

from __future__ import annotations

import importlib
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError
from pydantic_core import InitErrorDetails, PydanticCustomError

from protocols.protocol import ProtocolModel
from robot.core.errors import SensorCheckError, SensorError
from robot.core.plugins import import_package_modules

__all__ = [
    "IMAGE_HEIGHT",
    "IMAGE_SHAPE",
    "IMAGE_WIDTH",
    "SENSORS",
    "PoseLimits",
    "Sensor",
    "SensorKind",
    "SensorSettings",
    "TactileReading",
    "TouchPose",
    "check_image",
    "check_sensor",
    "make_sensor",
    "register_sensor",
    "sample_pose",
    "sensor_kind",
    "sensor_kinds",
    "sensor_settings",
    "simulated_duration",
]

IMAGE_HEIGHT = 240
IMAGE_WIDTH = 320
IMAGE_SHAPE = (IMAGE_HEIGHT, IMAGE_WIDTH, 3)
"""Shape of every tactile image: rows, columns, RGB (the GelSight Mini after cropping)."""


@dataclass(frozen=True)
class TouchPose:
    """Where and how an object is pressed.

    Parameters
    ----------
    yaw_deg
        Rotation of the sensor about the vertical axis, degrees, in [-180, 180).
    x_mm, y_mm
        Offset of the contact centre from the centre of the fabric sample, mm.
    depth_mm
        Press depth of the gel, mm (a live arm maps it to its force threshold).
    platform
        The object touched (0 = reference, 1-4 = comparisons), if known. Only
        an arm needs it (to know where to go); images never depend on it.
    """

    yaw_deg: float = 0.0
    x_mm: float = 0.0
    y_mm: float = 0.0
    depth_mm: float = 0.6
    platform: int | None = None

    def __post_init__(self) -> None:
        for name in ("yaw_deg", "x_mm", "y_mm", "depth_mm"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SensorError(f"touch pose: {name} must be a finite number, got {value!r}")
        if self.depth_mm <= 0:
            raise SensorError(f"touch pose: depth_mm must be positive, got {self.depth_mm}")
        if self.platform is not None and self.platform not in range(5):
            raise SensorError(f"touch pose: platform must be 0-4, got {self.platform!r}")

    def as_dict(self) -> dict[str, Any]:
        """The pose as a plain dict (for metadata and JSON)."""
        return asdict(self)


@dataclass(frozen=True)
class PoseLimits:
    """Ranges from which :func:`sample_pose` draws a touch pose uniformly.

    The defaults follow the paper's data collection: any rotation about the
    vertical axis, a few millimetres of position jitter on the sample and a
    randomised press.
    """

    max_yaw_deg: float = 180.0
    max_offset_mm: float = 5.0
    depth_mm: tuple[float, float] = (0.2, 0.8)

    def __post_init__(self) -> None:
        if not 0 <= self.max_yaw_deg <= 180:
            raise SensorError(f"pose limits: max_yaw_deg must be in [0, 180], "
                              f"got {self.max_yaw_deg}")
        if self.max_offset_mm < 0:
            raise SensorError(f"pose limits: max_offset_mm must be >= 0, got {self.max_offset_mm}")
        low, high = self.depth_mm
        if not 0 < low <= high:
            raise SensorError(f"pose limits: depth_mm must be 0 < low <= high, got {self.depth_mm}")


def sample_pose(
    rng: np.random.Generator,
    limits: PoseLimits | None = None,
    *,
    platform: int | None = None,
) -> TouchPose:
    """Draw one touch pose from ``rng`` within ``limits``.

    Always draws exactly four numbers from ``rng`` (yaw, x, y, depth), so the
    stream of poses of a trial depends only on the seed and the number of
    touches.

    Parameters
    ----------
    rng
        The caller's seeded generator (e.g. the trial loop's).
    limits
        Pose ranges; :class:`PoseLimits` defaults when ``None``.
    platform
        Copied into the pose (the object being touched).

    Returns
    -------
    TouchPose
        yaw uniform in [-max_yaw, max_yaw) (wrapped to [-180, 180)), offset
        uniform in the disc of radius ``max_offset_mm``, depth uniform in
        ``depth_mm``.

    Examples
    --------
    >>> import numpy as np
    >>> a = sample_pose(np.random.default_rng(3))
    >>> b = sample_pose(np.random.default_rng(3))
    >>> a == b
    True
    """
    limits = limits or PoseLimits()
    u = rng.random(4)
    yaw = (2.0 * u[0] - 1.0) * limits.max_yaw_deg
    yaw = (yaw + 180.0) % 360.0 - 180.0
    radius = limits.max_offset_mm * math.sqrt(u[1])
    angle = 2.0 * math.pi * u[2]
    low, high = limits.depth_mm
    return TouchPose(
        yaw_deg=float(yaw),
        x_mm=float(radius * math.cos(angle)),
        y_mm=float(radius * math.sin(angle)),
        depth_mm=float(low + (high - low) * u[3]),
        platform=platform,
    )


def simulated_duration(pose: TouchPose, *, dwell_s: float = 1.0,
                       press_speed_mm_s: float = 2.0) -> float:
    """Seconds a press at ``pose`` takes when it is simulated or replayed.

    ``dwell_s + 2 * depth_mm / press_speed_mm_s``: press in, dwell, release.

    Examples
    --------
    >>> simulated_duration(TouchPose(depth_mm=0.5))
    1.5
    """
    return float(dwell_s + 2.0 * pose.depth_mm / press_speed_mm_s)


@dataclass(frozen=True)
class TactileReading:
    """What one touch returns.

    Attributes
    ----------
    image
        ``uint8`` array of shape ``(240, 320, 3)``, RGB.
    duration
        Seconds the touch took (contact, or approach-press-lift for an arm).
    metadata
        JSON-serialisable facts about the touch; always has ``fabric``,
        ``pose`` (a dict) and ``source`` (the backend's name).
    """

    image: np.ndarray
    duration: float
    metadata: dict[str, Any] = field(default_factory=dict)


class Sensor(ABC):
    """A source of tactile images: synthetic, replayed or live.

    Subclasses implement :meth:`touch` and, if they hold state across the
    touches of a trial, extend :meth:`reset` (calling ``super().reset(seed=seed)``).
    """

    #: Name written into every reading's ``metadata["source"]``.
    name: str = "sensor"
    _np_random: np.random.Generator | None = None

    @property
    def fabrics(self) -> tuple[str, ...] | None:
        """The fabric ids this sensor can touch, or ``None`` if it cannot know (live)."""
        return None

    @property
    def np_random(self) -> np.random.Generator:
        """The sensor's own generator, seeded by :meth:`reset` (unseeded until then)."""
        if self._np_random is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def reset(self, *, seed: int | None = None) -> None:
        """Start a new trial; with ``seed``, reseed :attr:`np_random`."""
        if seed is not None or self._np_random is None:
            self._np_random = np.random.default_rng(seed)

    @abstractmethod
    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        """Press the object made of ``fabric`` at ``pose`` and return the reading.

        Raises
        ------
        SensorError
            If the fabric is unknown to this sensor or its data cannot be read.
        """

    def no_contact_frame(self) -> np.ndarray | None:
        """The sensor's image with nothing pressed (uint8 240x320x3), for trunks trained on
        background-subtracted touches; ``None`` if this sensor does not know it."""
        return None

    def touch_many(self, requests: Sequence[tuple[str, TouchPose]]) -> list[TactileReading]:
        """Touch several ``(fabric, pose)`` pairs in order; same result as calling
        :meth:`touch` for each. Backends that can batch (synthetic) override it."""
        return [self.touch(fabric, pose) for fabric, pose in requests]

    def close(self) -> None:  # noqa: B027 - optional hook, like gymnasium.Env.close
        """Release devices and files (nothing by default)."""

    def __enter__(self) -> Sensor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_image(image: Any, where: str = "image") -> list[str]:
    """Faults of ``image`` against the image contract (empty list if it conforms)."""
    if not isinstance(image, np.ndarray):
        return [f"{where}: expected a numpy array, got {type(image).__name__}"]
    faults = []
    if image.shape != IMAGE_SHAPE:
        faults.append(f"{where}: shape {image.shape}, expected {IMAGE_SHAPE}")
    if image.dtype != np.uint8:
        faults.append(f"{where}: dtype {image.dtype}, expected uint8")
    if image.size and image.dtype == np.uint8 and int(image.max()) == int(image.min()):
        faults.append(f"{where}: constant image (value {int(image.min())})")
    return faults


def check_sensor(
    sensor: Sensor,
    fabrics: Sequence[str] | None = None,
    *,
    seed: int = 0,
    touches: int = 2,
) -> None:
    """Run a sensor backend through the :class:`Sensor` contract.

    Checks that ``reset`` accepts a seed and returns ``None``; that ``touch``
    returns a :class:`TactileReading` whose image is ``uint8`` ``(240, 320, 3)``,
    whose duration is finite and non-negative and whose metadata has
    ``fabric``, ``pose`` and ``source``; that the same seed and poses give the
    same images; and that an unknown fabric raises :class:`SensorError`.

    Parameters
    ----------
    sensor
        The backend under test.
    fabrics
        Fabrics to touch; by default the first two of ``sensor.fabrics``.
    seed
        Seed for ``reset`` and for the poses.
    touches
        Touches per fabric.

    Raises
    ------
    SensorCheckError
        Listing every broken rule.

    Examples
    --------
    >>> from robot.sensors.synthetic import SyntheticSensor  # doctest: +SKIP
    >>> check_sensor(SyntheticSensor())  # doctest: +SKIP
    """
    faults: list[str] = []
    if fabrics is None:
        known = sensor.fabrics
        if not known:
            raise SensorCheckError(["sensor.fabrics is empty or unknown: pass fabrics="])
        fabrics = list(known[:2])
    if not isinstance(sensor, Sensor):
        faults.append(f"{type(sensor).__name__} is not a robot.sensors.interface.Sensor")

    def run_once() -> list[np.ndarray]:
        result = sensor.reset(seed=seed)
        if result is not None:
            faults.append(f"reset(seed=...) returned {result!r}, expected None")
        rng = np.random.default_rng(seed)
        images = []
        for fabric in fabrics:
            for k in range(touches):
                pose = sample_pose(rng)
                reading = sensor.touch(fabric, pose)
                where = f"touch({fabric!r}, #{k})"
                if not isinstance(reading, TactileReading):
                    faults.append(f"{where}: returned {type(reading).__name__}, "
                                  "expected TactileReading")
                    continue
                faults.extend(check_image(reading.image, f"{where}.image"))
                duration = reading.duration
                if (not isinstance(duration, (int, float)) or not math.isfinite(duration)
                        or duration < 0):
                    faults.append(f"{where}.duration: {duration!r}, expected a finite "
                                  "number >= 0")
                meta = reading.metadata
                if not isinstance(meta, dict):
                    faults.append(f"{where}.metadata: expected a dict")
                else:
                    for key in ("fabric", "pose", "source"):
                        if key not in meta:
                            faults.append(f"{where}.metadata: missing {key!r}")
                    if meta.get("fabric", fabric) != fabric:
                        faults.append(f"{where}.metadata['fabric'] = {meta['fabric']!r}")
                images.append(np.asarray(reading.image))
        return images

    first = run_once()
    second = run_once()
    sensor.reset(seed=seed)
    rng = np.random.default_rng(seed)
    batch = [(fabric, sample_pose(rng)) for fabric in fabrics for _ in range(touches)]
    many = [np.asarray(r.image) for r in sensor.touch_many(batch)]
    if len(many) != len(first) or any(
        a.shape != b.shape or not np.array_equal(a, b) for a, b in zip(first, many, strict=False)
    ):
        faults.append("touch_many gave other images than the same touches one by one")
    if len(first) == len(second) and any(
        a.shape != b.shape or not np.array_equal(a, b) for a, b in zip(first, second, strict=True)
    ):
        faults.append(f"not deterministic: reset(seed={seed}) and the same poses gave "
                      "different images")
    try:
        sensor.touch("NoSuchFabric0", TouchPose())
    except SensorError:
        pass
    except Exception as exc:
        faults.append(f"touch of an unknown fabric raised {type(exc).__name__}, "
                      "expected SensorError")
    else:
        faults.append("touch of an unknown fabric returned a reading, expected SensorError")
    if faults:
        raise SensorCheckError(faults)


# --------------------------------------------------------------------------- registry


class SensorSettings(ProtocolModel):
    """A protocol's ``sensor:`` block: its ``kind`` and the fields of that kind's model.

    Each sensor kind subclasses this in its own module and registers it with
    :func:`register_sensor`, so a protocol's block is validated by the model of
    the kind it names (unknown keys and refused values are located errors) and
    the sensor is built by :meth:`build`. The defaults of a kind's settings
    are declared on its model, once.
    """

    kind: str

    def build(self, base_dir: Path) -> Sensor:
        """The sensor these settings describe; relative paths resolve against ``base_dir``
        (the protocol file's folder).

        By default the kind's factory with the fields (``kind`` left out) as options.
        """
        return make_sensor(self.kind, **self.model_dump(exclude={"kind"}))


@dataclass(frozen=True)
class SensorKind:
    """One registered sensor kind: the factory :func:`make_sensor` calls (a callable, or
    ``"module:attribute"`` imported on first use) and the protocol's settings model."""

    factory: str | Callable[..., Sensor]
    settings: type[SensorSettings] = SensorSettings


SENSORS: dict[str, SensorKind] = {}
"""Sensor kinds by name. The built-ins (``synthetic``, ``replay``, ``gelsight``) register
themselves when their modules are imported; :func:`sensor_kind` imports every module of
:mod:`robot.sensors` (``pkgutil``) the first time a kind is missing, so no list names them."""


def register_sensor(kind: str, factory: str | Callable[..., Sensor], *,
                    settings: type[SensorSettings] = SensorSettings) -> None:
    """Register a sensor kind: ``make_sensor(kind, **options)`` calls ``factory(**options)``;
    a protocol's ``sensor: {kind: <kind>, ...}`` is validated by ``settings`` and built by its
    :meth:`SensorSettings.build`.

    A test that registers a kind and restores :data:`SENSORS` afterwards takes its copy
    after :func:`sensor_kinds` (which registers the built-ins)."""
    if not (isinstance(settings, type) and issubclass(settings, SensorSettings)):
        raise TypeError(f"sensor {kind!r}: settings must subclass SensorSettings")
    SENSORS[kind] = SensorKind(factory, settings)


def _discover() -> None:
    import_package_modules(__name__.rpartition(".")[0])


def sensor_kinds() -> tuple[str, ...]:
    """Every registered sensor kind, sorted (the built-ins found first)."""
    _discover()
    return tuple(sorted(SENSORS))


def sensor_kind(kind: str) -> SensorKind:
    """The registered kind ``kind`` (:class:`SensorError` naming the known kinds if none)."""
    if kind not in SENSORS:
        _discover()
    try:
        return SENSORS[kind]
    except (KeyError, TypeError):
        raise SensorError(f"unknown sensor {kind!r} (known: {', '.join(sensor_kinds())})") \
            from None


def sensor_settings(data: Any) -> SensorSettings:
    """Validate a protocol's ``sensor:`` block with the model of the kind it names.

    Raises ``pydantic.ValidationError`` located at the field (``kind`` for an
    unknown kind, listing the known ones), so a protocol's error names the line.

    Examples
    --------
    >>> sensor_settings({"kind": "replay", "path": "ds"}).pattern
    '{fabric}/{sample}.{ext}'
    """
    if isinstance(data, SensorSettings):
        return data
    if not isinstance(data, Mapping):
        raise ValueError(f"a sensor is a mapping with a 'kind' (one of "
                         f"{', '.join(sensor_kinds())}), got {data!r}")
    kind = data.get("kind")
    try:
        settings = sensor_kind(kind).settings
    except SensorError as exc:
        raise ValidationError.from_exception_data("SensorSettings", [InitErrorDetails(
            type=PydanticCustomError("unknown_kind", str(exc).replace("{", "{{").replace(
                "}", "}}")), loc=("kind",), input=kind)]) from None
    return settings.model_validate(data)


def make_sensor(kind: str = "synthetic", **options: Any) -> Sensor:
    """Build a sensor by kind name, like ``gymnasium.make``.

    Parameters
    ----------
    kind
        A registered kind: ``synthetic`` (options of
        :class:`robot.sensors.synthetic.SyntheticSensor`) or ``replay`` (options of
        :class:`robot.sensors.replay.ReplaySensor`, ``root`` required), or one added
        with :func:`register_sensor`.
    **options
        Passed to the factory.

    Examples
    --------
    >>> make_sensor("replay", root="/no/such/folder")
    Traceback (most recent call last):
    ...
    robot.core.errors.SensorError: /no/such/folder: replay data set folder not found
    """
    factory = sensor_kind(kind).factory
    if isinstance(factory, str):
        module, _, attribute = factory.partition(":")
        factory = getattr(importlib.import_module(module), attribute)
    try:
        return factory(**options)
    except TypeError as exc:
        raise SensorError(f"sensor {kind!r}: {exc}") from None
