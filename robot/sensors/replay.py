"""Replay of a recorded tactile data set through the :class:`~robot.sensors.interface.Sensor`
interface.

A data set is a folder of images whose relative paths follow a *pattern*. The
default, ``{fabric}/{sample}.{ext}``, is the layout of the paper's TART data
set (one folder per fabric, one image per recorded touch). Placeholders:

``{fabric}``
    the fabric id (letters and digits);
``{sample}``
    any name without ``/``;
``{ext}``
    ``png``, ``jpg`` or ``jpeg`` (any case);
``*`` / ``**``
    any name without ``/`` / any path.

so another data set can be mapped without moving files, e.g.
``**/{fabric}_{sample}.{ext}`` or ``{fabric}/gelsight/{sample}.{ext}``.

A touch draws one recorded sample of the fabric, without replacement within a
trial (between two :meth:`ReplaySensor.reset` calls), from the sensor's seeded
generator. The recorded images were taken at randomised poses, so the pose
asked for is recorded in the metadata (``pose_applied: false``) but does not
choose the image. A fabric with too few samples for a trial, an unreadable
image or an image of the wrong size is a :class:`~robot.core.errors.SensorError`
naming the file. The sensor reads only images inside the data set's folder: an image that
is a link leaving it (``../../x.png``, ``/etc/...``) is refused when the sensor is built,
and an image declaring more than :data:`MAX_IMAGE_PIXELS` pixels before it is decoded.

Examples
--------
>>> sensor = ReplaySensor("path/to/tart-dataset")  # doctest: +SKIP
>>> sensor.reset(seed=0)  # doctest: +SKIP
>>> sensor.touch("F03", TouchPose()).metadata["sample"]  # doctest: +SKIP
'F03/0117.png'
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError
from pydantic import Field

from robot.core.errors import SensorError
from robot.sensors.interface import (
    IMAGE_HEIGHT,
    IMAGE_SHAPE,
    IMAGE_WIDTH,
    Sensor,
    SensorSettings,
    TactileReading,
    TouchPose,
    register_sensor,
    simulated_duration,
)

__all__ = ["BACKGROUND_SAMPLES", "DEFAULT_PATTERN", "IMAGE_FORMATS", "MAX_IMAGE_PIXELS",
           "ReplaySensor", "ReplaySettings", "pattern_regex"]

DEFAULT_PATTERN = "{fabric}/{sample}.{ext}"
IMAGE_FORMATS = ("PNG", "JPEG")
"""The decoders a data set's images may use (the ``{ext}`` of the pattern)."""
MAX_IMAGE_PIXELS = 4096 * 4096
"""Largest image a data set may hold (a GelSight Mini frame is 320x240; a PNG of a few kB can
declare gigapixels)."""
BACKGROUND_SAMPLES = 64
"""Images the no-contact frame is estimated from when a data set has no background.png."""

_TOKENS = {
    "{fabric}": r"(?P<fabric>[A-Za-z0-9]+)",
    "{sample}": r"(?P<sample>[^/]+?)",
    "{ext}": r"(?P<ext>(?i:png|jpe?g))",
    "**": r".*",
    "*": r"[^/]*",
}


def pattern_regex(pattern: str) -> re.Pattern[str]:
    """Compile a data-set pattern (see the module docstring) to a regular expression.

    Examples
    --------
    >>> m = pattern_regex("{fabric}/{sample}.{ext}").fullmatch("F01/0003.PNG")
    >>> m["fabric"], m["sample"], m["ext"]
    ('F01', '0003', 'PNG')
    """
    if "{fabric}" not in pattern:
        raise SensorError(f"replay pattern {pattern!r} must contain {{fabric}}")
    if pattern.startswith("/") or ".." in pattern.split("/"):
        raise SensorError(f"replay pattern {pattern!r} must be a path inside the data set "
                          "(relative, no '..')")
    parts = re.split(r"(\{fabric\}|\{sample\}|\{ext\}|\*\*|\*)", pattern)
    regex = "".join(_TOKENS.get(part, re.escape(part)) for part in parts)
    try:
        return re.compile(regex)
    except re.error as exc:  # e.g. {fabric} twice
        raise SensorError(f"replay pattern {pattern!r} is not valid ({exc})") from None


class ReplaySensor(Sensor):
    """Touches replayed from a folder data set of tactile images.

    Parameters
    ----------
    root
        The data set's folder.
    pattern
        Relative path pattern of the images (default ``{fabric}/{sample}.{ext}``).
    resize
        Resize images of another size to 320x240 instead of rejecting them
        (for data sets recorded at other resolutions).
    min_samples
        Reject the data set up front if a fabric has fewer samples.
    dwell_s, press_speed_mm_s
        The touch duration model of :func:`robot.sensors.interface.simulated_duration`
        (recordings carry no durations).
    """

    name = "replay"

    def __init__(self, root: str | Path, *, pattern: str = DEFAULT_PATTERN, resize: bool = False,
                 min_samples: int = 1, dwell_s: float = 1.0, press_speed_mm_s: float = 2.0):
        self.root = Path(root)
        self.pattern = pattern
        self.resize = resize
        self.dwell_s = dwell_s
        self.press_speed_mm_s = press_speed_mm_s
        if not self.root.is_dir():
            raise SensorError(f"{self.root}: replay data set folder not found")
        regex = pattern_regex(pattern)
        samples: dict[str, list[Path]] = {}
        for path in sorted(p for p in self.root.rglob("*") if p.is_file()):
            match = regex.fullmatch(path.relative_to(self.root).as_posix())
            if match:
                samples.setdefault(match["fabric"], []).append(path)
        if not samples:
            raise SensorError(f"{self.root}: no images match the pattern {pattern!r}")
        inside = self.root.resolve()
        outside = [p for paths in samples.values() for p in paths
                   if not p.resolve().is_relative_to(inside)]
        if outside:  # a link, relative (../..) or absolute: the data set reads its own images
            more = f" (and {len(outside) - 1} more)" if len(outside) > 1 else ""
            raise SensorError(f"{outside[0]}: links to {outside[0].resolve()}, outside the data "
                              f"set's folder {inside}{more}; refused")
        short = [f"{self.root / fabric}: fabric {fabric} has {len(paths)} sample(s), "
                 f"at least {min_samples} needed"
                 for fabric, paths in sorted(samples.items()) if len(paths) < min_samples]
        if short:
            raise SensorError("\n".join(short))
        self._samples = dict(sorted(samples.items()))
        self._used: dict[str, set[int]] = {}
        self._background: np.ndarray | None = None

    @property
    def fabrics(self) -> tuple[str, ...]:
        return tuple(self._samples)

    def samples(self, fabric: str) -> tuple[Path, ...]:
        """The image files of ``fabric``, sorted."""
        return tuple(self._paths(fabric))

    def _paths(self, fabric: str) -> list[Path]:
        try:
            return self._samples[fabric]
        except KeyError:
            raise SensorError(f"{self.root}: no samples of fabric {fabric!r} "
                              f"(data set has: {', '.join(self._samples)})") from None

    def reset(self, *, seed: int | None = None) -> None:
        """Start a trial: every sample can be drawn again."""
        super().reset(seed=seed)
        self._used = {}

    def load(self, path: Path) -> np.ndarray:
        """Read one image as uint8 RGB 240x320x3, or raise :class:`SensorError` naming it."""
        try:
            # only the PNG and JPEG decoders: Image.open otherwise goes by the bytes, not the
            # name, and a ".png" holding EPS would be handed to Ghostscript
            with Image.open(path, formats=IMAGE_FORMATS) as im:
                if im.size[0] * im.size[1] > MAX_IMAGE_PIXELS:  # decoded only below
                    raise SensorError(f"{path}: image is {im.size[0]}x{im.size[1]} pixels, over "
                                      f"the {MAX_IMAGE_PIXELS} a tactile frame may have; "
                                      "refused undecoded")
                im = im.convert("RGB")
                if im.size != (IMAGE_WIDTH, IMAGE_HEIGHT):
                    if not self.resize:
                        raise SensorError(f"{path}: image is {im.size[0]}x{im.size[1]}, "
                                          f"expected {IMAGE_WIDTH}x{IMAGE_HEIGHT} "
                                          "(or replay with resize)")
                    im = im.resize((IMAGE_WIDTH, IMAGE_HEIGHT), Image.Resampling.BILINEAR)
                image = np.asarray(im, dtype=np.uint8)
        except UnidentifiedImageError:
            raise SensorError(f"{path}: cannot read image (not a PNG or JPEG file; other "
                              "formats are not decoded)") from None
        except (Image.DecompressionBombError, OSError, ValueError) as exc:
            raise SensorError(f"{path}: cannot read image ({exc})") from None
        if image.shape != IMAGE_SHAPE:  # pragma: no cover - convert("RGB") guarantees it
            raise SensorError(f"{path}: image has shape {image.shape}, expected {IMAGE_SHAPE}")
        return image

    def verify(self) -> None:
        """Read every image of the data set; raise one :class:`SensorError` listing every fault."""
        faults = []
        for paths in self._samples.values():
            for path in paths:
                try:
                    self.load(path)
                except SensorError as exc:
                    faults.append(str(exc))
        if faults:
            raise SensorError("\n".join(faults))

    def no_contact_frame(self) -> np.ndarray:
        """``background.png`` in the data set's folder (a frame taken with nothing
        pressed), if the lab recorded one; otherwise an estimate: the per-pixel median of
        up to :data:`BACKGROUND_SAMPLES` of the data set's images, spread evenly over its
        fabrics and samples (the gel's unpressed shading dominates it, while the textures
        of different touches do not line up). Computed once per sensor."""
        if self._background is None:
            path = self.root / "background.png"
            if path.is_file():
                self._background = self.load(path)
            else:
                paths = [p for fabric in self.fabrics for p in self._paths(fabric)]
                step = max(1, len(paths) // BACKGROUND_SAMPLES)
                stack = np.stack([self.load(p) for p in paths[::step][:BACKGROUND_SAMPLES]])
                self._background = np.median(stack, axis=0).round().astype(np.uint8)
        return self._background

    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        paths = self._paths(fabric)
        used = self._used.setdefault(fabric, set())
        free = [i for i in range(len(paths)) if i not in used]
        if not free:
            raise SensorError(
                f"{self.root / fabric}: fabric {fabric} has {len(paths)} sample(s) but this "
                f"trial touched it {len(paths) + 1} times (samples are drawn without "
                "replacement within a trial)")
        index = free[int(self.np_random.integers(len(free)))]
        path = paths[index]
        image = self.load(path)
        used.add(index)
        metadata = {
            "fabric": fabric,
            "pose": pose.as_dict(),
            "pose_applied": False,
            "source": self.name,
            "sample": path.relative_to(self.root).as_posix(),
        }
        duration = simulated_duration(pose, dwell_s=self.dwell_s,
                                      press_speed_mm_s=self.press_speed_mm_s)
        return TactileReading(image=image, duration=duration, metadata=metadata)


class ReplaySettings(SensorSettings):
    """``sensor: {kind: replay, path: ...}``: a recorded data set, replayed."""

    path: str = Field(min_length=1, description="The data set folder (relative to the YAML)")
    pattern: str = Field(DEFAULT_PATTERN, description="Relative path of an image (see "
                                                      ":mod:`robot.sensors.replay`)")
    resize: bool = Field(False, description="Resample images of another size to 320x240")

    def build(self, base_dir: Path) -> Sensor:
        """The replay sensor of the data set at ``path`` (relative to ``base_dir``)."""
        root = Path(self.path)
        return ReplaySensor(root if root.is_absolute() else base_dir / root,
                            pattern=self.pattern, resize=self.resize)


register_sensor("replay", ReplaySensor, settings=ReplaySettings)
