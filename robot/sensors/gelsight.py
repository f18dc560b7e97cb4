"""The live GelSight Mini behind the :class:`~robot.sensors.interface.Sensor` interface.

The GelSight Mini is a USB (UVC) camera. It streams MJPG at about 25 fps at its
full resolution and ignores requests for a smaller size, so every frame is
processed here, exactly as the GelSight SDK does it: crop a border of
``crop`` (0.15 by default) of the height from top and bottom and of the width
from left and right (the dark rim and the gel's edge), resize to 320×240 and
convert to RGB.

Which device:

- ``device=None`` looks for a V4L2 node whose name contains ``GelSight``
  (``/sys/class/video4linux/video*/name``, the capture node of index 0), then
  ``/dev/v4l/by-id/*GelSight*-video-index0``;
- an ``int`` (or a string of digits) is an OpenCV camera index;
- any other string is a path: ``/dev/video2``, a ``/dev/v4l/by-id/...`` link,
  or a video file (which is how the capture path is tested end to end).

A capture keeps OpenCV's buffer at one frame and first *flushes* stale frames
(grabs and drops ``flush`` frames), so the image is of the gel as it is now,
pressed, not as it was when the arm was still moving. A read that does not
return within ``timeout_s`` is a :class:`~robot.core.errors.SensorError` (device
stalled or unplugged), as are a missing device and a busy one.

Examples
--------
>>> crop_resize(np.zeros((480, 640, 3), np.uint8)).shape
(240, 320, 3)
"""

from __future__ import annotations

import os
import re
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, ValidationError

from robot.core.errors import SensorError
from robot.sensors.interface import (
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    Sensor,
    SensorSettings,
    TactileReading,
    TouchPose,
    register_sensor,
)

__all__ = ["DEFAULT_CROP", "DEFAULT_TIMEOUT_S", "GelSightSensor", "GelSightSettings",
           "crop_resize", "find_gelsight", "open_capture"]


class GelSightSettings(SensorSettings):
    """``sensor: {kind: gelsight, ...}``: the live GelSight Mini.

    The one place its defaults and limits are declared: the sensor's own
    arguments and ``tart robot sensor``'s options take them from here.
    """

    device: str | int | None = Field(
        None, description="Camera index or path (default: found by name)")
    crop: float = Field(0.15, ge=0, lt=0.5,
                        description="Fraction of the frame cropped from each border (the "
                                    "GelSight SDK's border_fraction)")
    timeout_s: float = Field(2.0, gt=0, description="Longest wait for a frame (s)")

    def build(self, base_dir: Path) -> Sensor:
        """The sensor (a device path is taken as given, not relative to the protocol)."""
        return GelSightSensor(self.device, crop=self.crop, timeout_s=self.timeout_s)


DEFAULT_CROP: float = GelSightSettings.model_fields["crop"].default
"""Fraction of the frame cropped from each border (the GelSight SDK's ``border_fraction``)."""

DEFAULT_TIMEOUT_S: float = GelSightSettings.model_fields["timeout_s"].default
"""Longest wait for a frame before the device counts as stalled (s)."""

DEVICE_NAME = "gelsight"


def _cv2():
    try:
        import cv2
    except ImportError:  # pragma: no cover - the camera extra is missing
        raise SensorError("the GelSight sensor needs OpenCV: pip install "
                          "'tart-suite[camera]'") from None
    return cv2


def crop_resize(frame: np.ndarray, crop: float = DEFAULT_CROP, *, bgr: bool = True) -> np.ndarray:
    """Crop ``crop`` of each border, resize to 320×240, return RGB ``uint8``.

    Parameters
    ----------
    frame
        A camera frame, ``(h, w, 3)`` ``uint8`` (OpenCV's BGR order when ``bgr``).
    crop
        Fraction in [0, 0.5): ``int(h * crop)`` rows go from the top and from the
        bottom, ``int(w * crop)`` columns from the left and from the right.
    bgr
        Convert from BGR (OpenCV) to RGB.

    Returns
    -------
    numpy.ndarray
        ``(240, 320, 3)`` ``uint8`` RGB.

    Examples
    --------
    >>> frame = np.zeros((100, 100, 3), np.uint8)
    >>> frame[10:90, 10:90] = (255, 0, 0)            # blue in BGR, inside a black rim
    >>> out = crop_resize(frame, 0.1)
    >>> out.shape, tuple(int(v) for v in out[0, 0]), tuple(int(v) for v in out[-1, -1])
    ((240, 320, 3), (0, 0, 255), (0, 0, 255))
    """
    cv2 = _cv2()
    if not 0 <= crop < 0.5:
        raise SensorError(f"crop must be in [0, 0.5), got {crop}")
    frame = np.asarray(frame)
    if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
        raise SensorError(f"camera frame: expected (h, w, 3) uint8, got {frame.shape} "
                          f"{frame.dtype}")
    h, w = frame.shape[:2]
    dy, dx = int(h * crop), int(w * crop)
    inner = frame[dy:h - dy, dx:w - dx]
    if inner.shape[0] < 2 or inner.shape[1] < 2:
        raise SensorError(f"camera frame {w}x{h} is too small to crop {crop}")
    interpolation = cv2.INTER_AREA if inner.shape[1] >= IMAGE_WIDTH else cv2.INTER_LINEAR
    out = cv2.resize(inner, (IMAGE_WIDTH, IMAGE_HEIGHT), interpolation=interpolation)
    if bgr:
        out = cv2.cvtColor(out, cv2.COLOR_BGR2RGB)
    return np.ascontiguousarray(out, dtype=np.uint8)


def find_gelsight(sysfs: str | Path = "/sys/class/video4linux",
                  by_id: str | Path = "/dev/v4l/by-id", name: str = DEVICE_NAME) -> str:
    """The device path of the first GelSight capture node.

    Looks at ``<sysfs>/video*/name`` (whose ``index`` is 0: the capture node,
    not the metadata node of the same camera), then at the links in ``by_id``.

    Raises
    ------
    SensorError
        If no device's name contains ``name`` (case-insensitive), listing the
        video devices that were found.
    """
    sysfs, by_id = Path(sysfs), Path(by_id)
    seen = []
    nodes = sorted(sysfs.glob("video*"), key=lambda p: int(re.sub(r"\D", "", p.name) or 0))
    for node in nodes:
        try:
            label = (node / "name").read_text().strip()
        except OSError:
            continue
        seen.append(f"{node.name} ({label})")
        index_file = node / "index"
        try:
            index = int(index_file.read_text().strip()) if index_file.exists() else 0
        except (OSError, ValueError):
            index = 0
        if name.lower() in label.lower() and index == 0:
            return str(Path("/dev") / node.name)
    if by_id.is_dir():
        for link in sorted(by_id.iterdir()):
            if name.lower() in link.name.lower() and link.name.endswith("index0"):
                return str(link)
            seen.append(link.name)
    found = ", ".join(seen) if seen else "none"
    raise SensorError(f"no GelSight Mini found (video devices: {found}); plug it in, or pass "
                      "--device INDEX|PATH")


def open_capture(device: str | int, *, buffer_size: int = 1) -> Any:
    """Open ``device`` with OpenCV (V4L2 for devices on Linux), MJPG, a short buffer.

    Raises
    ------
    SensorError
        If the device or file does not exist, or exists but cannot be opened
        (busy: another program holds it, or it is not a camera).
    """
    cv2 = _cv2()
    if isinstance(device, str) and device.isdigit():
        device = int(device)
    if isinstance(device, str):
        path = Path(device)
        if not path.exists():
            raise SensorError(f"{device}: no such camera device or video file")
        is_device = path.resolve().as_posix().startswith("/dev/")
        backend = cv2.CAP_V4L2 if is_device and os.name == "posix" else cv2.CAP_ANY
        cap = cv2.VideoCapture(str(path), backend)
    else:
        is_device = True
        backend = cv2.CAP_V4L2 if os.name == "posix" else cv2.CAP_ANY
        cap = cv2.VideoCapture(int(device), backend)
    if not cap.isOpened():
        cap.release()
        if isinstance(device, int):
            raise SensorError(f"camera index {device}: cannot open (no such camera, or it is "
                              "busy: close other programs using it)")
        raise SensorError(f"{device}: cannot open (busy: another program, e.g. a viewer or "
                          "the GelSight app, holds it; or it is not a camera)")
    if is_device:
        cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*"MJPG"))
    cap.set(cv2.CAP_PROP_BUFFERSIZE, buffer_size)
    return cap


class GelSightSensor(Sensor):
    """A GelSight Mini read through OpenCV (see the module docstring).

    Parameters
    ----------
    device
        ``None`` (find by name), an OpenCV index, or a device or video-file path.
    crop
        Border fraction cropped before the resize to 320×240.
    flush
        Frames grabbed and dropped before each capture (stale buffered frames).
    timeout_s
        Longest wait for a frame before the device counts as stalled.
    fabrics
        The fabrics on the platforms, if known: touching another one is an error.
    opener
        Opens the device (default :func:`open_capture`); for tests and other backends.
    sysfs, by_id
        Where :func:`find_gelsight` looks.
    """

    name = "gelsight"

    def __init__(self, device: str | int | None = None, *, crop: float = DEFAULT_CROP,
                 flush: int = 2, timeout_s: float = DEFAULT_TIMEOUT_S,
                 fabrics: Sequence[str] | None = None,
                 opener: Callable[[str | int], Any] | None = None,
                 sysfs: str | Path = "/sys/class/video4linux",
                 by_id: str | Path = "/dev/v4l/by-id"):
        try:  # the limits of GelSightSettings, stated there once
            GelSightSettings(kind=self.name, crop=crop, timeout_s=timeout_s)
        except ValidationError as exc:
            error = exc.errors()[0]
            raise SensorError(f"gelsight: {error['loc'][0]} must satisfy: {error['msg']}, "
                              f"got {error['input']!r}") from None
        if flush < 0:
            raise SensorError(f"gelsight: flush must be >= 0, got {flush}")
        self.device = find_gelsight(sysfs, by_id) if device is None else device
        self.crop = crop
        self.flush = flush
        self.timeout_s = timeout_s
        self._fabrics = tuple(fabrics) if fabrics else None
        self._cap = (opener or open_capture)(self.device)
        self._lock = threading.Lock()
        self._stalled = False
        self.frames_read = 0

    @property
    def fabrics(self) -> tuple[str, ...] | None:
        return self._fabrics

    def _call(self, what: str, fn: Callable[[], Any]) -> Any:
        """Run a blocking OpenCV call with the timeout; a hung call stalls the sensor."""
        if self._stalled:
            raise SensorError(f"gelsight {self.device}: stalled earlier; reconnect the sensor "
                              "and restart")
        result: list[Any] = []
        error: list[BaseException] = []

        def work() -> None:
            try:
                result.append(fn())
            except BaseException as exc:  # pragma: no cover - OpenCV rarely raises
                error.append(exc)

        worker = threading.Thread(target=work, daemon=True, name="gelsight-read")
        worker.start()
        worker.join(self.timeout_s)
        if worker.is_alive():
            self._stalled = True
            raise SensorError(f"gelsight {self.device}: no frame within {self.timeout_s:g} s "
                              f"({what}); is the cable loose or the device stalled?")
        if error:
            raise SensorError(f"gelsight {self.device}: {what} failed: {error[0]}")
        return result[0]

    def read_frame(self) -> np.ndarray:
        """Flush stale frames, then read one fresh raw frame (BGR, device resolution)."""
        with self._lock:
            for _ in range(self.flush):
                if not self._call("grab", self._cap.grab):
                    raise SensorError(f"gelsight {self.device}: stopped delivering frames")
            ok, frame = self._call("read", self._cap.read)
            if not ok or frame is None:
                raise SensorError(f"gelsight {self.device}: stopped delivering frames")
            self.frames_read += 1
            return frame

    def capture(self) -> np.ndarray:
        """One fresh tactile image: ``(240, 320, 3)`` ``uint8`` RGB."""
        return crop_resize(self.read_frame(), self.crop)

    def no_contact_frame(self) -> np.ndarray:
        """A fresh frame taken now. A trial asks for it before its first touch, while the
        arm holds the sensor clear of the platforms, so the gel is unpressed: the frame a
        background-subtracting trunk (``tactile-v1``) needs, taken in today's light."""
        return self.capture()

    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        """Capture what the gel is pressed on now (the arm has pressed it at ``pose``)."""
        if self._fabrics is not None and fabric not in self._fabrics:
            raise SensorError(f"gelsight: fabric {fabric!r} is not on the platforms "
                              f"({', '.join(self._fabrics)})")
        started = time.perf_counter()
        image = self.capture()
        return TactileReading(image, time.perf_counter() - started,
                              {"fabric": fabric, "pose": pose.as_dict(), "source": self.name,
                               "device": str(self.device), "pose_applied": False})

    def close(self) -> None:
        cap, self._cap = self._cap, None
        if cap is not None and not self._stalled:
            cap.release()


register_sensor("gelsight", GelSightSensor, settings=GelSightSettings)
