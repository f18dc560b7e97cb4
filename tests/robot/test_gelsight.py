"""The live GelSight Mini capture path, run end to end on video files written here.

OpenCV reads a video file through the same ``VideoCapture`` calls (grab, read)
as a camera, so the flush, crop, resize and colour order are tested for real.
Expected values are worked out by hand from the frames written (see each test).
"""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from robot.core.errors import SensorError  # noqa: E402
from robot.sensors.gelsight import GelSightSensor, crop_resize, find_gelsight  # noqa: E402
from robot.sensors.interface import TouchPose, check_image  # noqa: E402

H, W = 480, 640
# crop 0.15: int(480 * 0.15) = 72 rows off top and bottom, int(640 * 0.15) = 96 columns off
# left and right; the 336 x 448 interior is resized to 240 x 320 (factor 5/7).
DY, DX = 72, 96
GREEN_BGR, BLUE_BGR, WHITE_BGR, RED_BGR = (0, 255, 0), (255, 0, 0), (255, 255, 255), (0, 0, 255)


def frame(k: int) -> np.ndarray:
    """A red border band exactly as wide as the crop; the interior in quadrants.

    Top left green, top right blue, bottom left white, bottom right grey ``10 + 20 k``
    (the frame number, to see which frame a capture returned).
    """
    img = np.empty((H, W, 3), np.uint8)
    img[:] = RED_BGR
    cy, cx = DY + (H - 2 * DY) // 2, DX + (W - 2 * DX) // 2  # 240, 320
    img[DY:cy, DX:cx] = GREEN_BGR
    img[DY:cy, cx:W - DX] = BLUE_BGR
    img[cy:H - DY, DX:cx] = WHITE_BGR
    img[cy:H - DY, cx:W - DX] = 10 + 20 * k
    return img


@pytest.fixture
def video(tmp_path):
    def write(n: int = 8):
        path = tmp_path / f"gel{n}.avi"
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 25, (W, H))
        assert writer.isOpened()
        for k in range(n):
            writer.write(frame(k))
        writer.release()
        return path
    return write


def test_capture_end_to_end_crops_resizes_and_flushes(video):
    with GelSightSensor(str(video(8)), flush=2) as sensor:
        first = sensor.capture()
        second = sensor.capture()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    # RGB out: green, blue, white quadrants at the quadrant centres of 240 x 320
    assert tuple(first[60, 80]) == (0, 255, 0)
    assert tuple(first[60, 240]) == (0, 0, 255)
    assert tuple(first[180, 80]) == (255, 255, 255)
    # flush=2: the first capture drops frames 0, 1 and returns frame 2 (grey 10 + 40 = 50);
    # the second drops 3, 4 and returns frame 5 (grey 110)
    assert tuple(first[180, 240]) == (50, 50, 50)
    assert tuple(second[180, 240]) == (110, 110, 110)
    # no pixel of the red border band survives the crop
    red = (first[..., 0] > 200) & (first[..., 1] < 60) & (first[..., 2] < 60)
    assert not red.any()


def test_touch_returns_a_contract_reading(video):
    with GelSightSensor(str(video(4)), flush=0, fabrics=["F01", "F02"]) as sensor:
        reading = sensor.touch("F01", TouchPose(yaw_deg=10.0))
        assert check_image(reading.image) == []
        assert reading.metadata["fabric"] == "F01" and reading.metadata["source"] == "gelsight"
        assert reading.metadata["pose"]["yaw_deg"] == 10.0
        assert reading.duration >= 0
        with pytest.raises(SensorError, match="not on the platforms"):
            sensor.touch("F09", TouchPose())


def test_stream_that_ends_is_a_clear_error(video):
    with GelSightSensor(str(video(3)), flush=2) as sensor:
        sensor.capture()  # frames 0, 1 flushed, frame 2 read
        with pytest.raises(SensorError, match="stopped delivering frames"):
            sensor.capture()


def test_missing_device_and_unopenable_file(tmp_path):
    with pytest.raises(SensorError, match="no such camera device"):
        GelSightSensor(str(tmp_path / "video9"))
    not_video = tmp_path / "notes.txt"
    not_video.write_text("not a camera")
    with pytest.raises(SensorError, match="cannot open"):
        GelSightSensor(str(not_video))


def test_find_by_name_in_sysfs(tmp_path):
    sysfs = tmp_path / "video4linux"
    for node, name, index in [("video0", "Integrated Camera", 0),
                              ("video2", "GelSight Mini R0B 2BG8-WDKW: Ge", 0),
                              ("video3", "GelSight Mini R0B 2BG8-WDKW: Ge", 1),
                              ("video10", "GelSight Mini second", 0)]:
        (sysfs / node).mkdir(parents=True)
        (sysfs / node / "name").write_text(name + "\n")
        (sysfs / node / "index").write_text(f"{index}\n")
    # the capture node (index 0) of the first GelSight, in numeric order
    assert find_gelsight(sysfs, tmp_path / "none") == "/dev/video2"
    by_id = tmp_path / "by-id"
    by_id.mkdir()
    (by_id / "usb-GelSight_GelSight_Mini_R0B-video-index0").write_text("")
    assert find_gelsight(tmp_path / "empty", by_id).endswith("Mini_R0B-video-index0")
    (sysfs / "video2" / "name").write_text("Other\n")
    (sysfs / "video3" / "name").write_text("Other\n")
    (sysfs / "video10" / "name").write_text("Other\n")
    with pytest.raises(SensorError, match=r"no GelSight Mini found .*video0 \(Integrated"):
        find_gelsight(sysfs, tmp_path / "none")


class StallingCapture:
    """A real VideoCapture of a file whose reads hang after ``good`` frames (a stalled device)."""

    def __init__(self, path, good: int):
        self.cap = cv2.VideoCapture(str(path))
        self.good = good
        self.release_hang = threading.Event()

    def grab(self):
        return self.cap.grab()

    def read(self):
        if self.good <= 0:
            self.release_hang.wait(10)
            return False, None
        self.good -= 1
        return self.cap.read()

    def release(self):
        self.cap.release()


def test_stalled_device_times_out(video):
    path = video(4)
    stalling = StallingCapture(path, good=1)
    sensor = GelSightSensor("stalling", flush=0, timeout_s=0.2, opener=lambda _d: stalling)
    try:
        assert sensor.capture().shape == (240, 320, 3)
        started = time.perf_counter()
        with pytest.raises(SensorError, match=r"no frame within 0.2 s"):
            sensor.capture()
        assert time.perf_counter() - started < 1.5
        with pytest.raises(SensorError, match="stalled earlier"):
            sensor.capture()
    finally:
        stalling.release_hang.set()
        stalling.release()


def test_crop_resize_by_hand():
    # 100 x 200 frame, crop 0.25: rows 25..74 and columns 50..149 stay
    img = np.zeros((100, 200, 3), np.uint8)
    img[25:75, 50:150] = (10, 20, 30)  # BGR
    out = crop_resize(img, 0.25)
    assert out.shape == (240, 320, 3)
    assert (out == (30, 20, 10)).all()  # only the interior, in RGB order
    assert (crop_resize(img, 0.25, bgr=False) == (10, 20, 30)).all()
    with pytest.raises(SensorError, match="crop must be"):
        crop_resize(img, 0.5)
    with pytest.raises(SensorError, match="expected"):
        crop_resize(np.zeros((10, 10), np.uint8))


def test_cli_snapshot_and_missing_device(video, tmp_path, capsys):
    from PIL import Image

    from tart.cli import main

    out = tmp_path / "snap.png"
    assert main(["robot", "sensor", "--device", str(video(6)), "--snapshot", str(out)]) == 0
    image = np.asarray(Image.open(out))
    assert image.shape == (240, 320, 3)
    assert tuple(image[180, 240]) == (50, 50, 50)  # frame 2 after the default flush of 2
    assert main(["robot", "sensor", "--device", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such camera device" in err[0]


def test_the_defaults_are_declared_once_in_the_settings_model(tmp_path):
    from robot.runs.run_protocol import RobotRunProtocol
    from robot.sensors.gelsight import DEFAULT_CROP, DEFAULT_TIMEOUT_S, GelSightSettings
    from tart.cli import build_parser

    # the GelSight SDK's border fraction and the stall timeout, stated on the model
    assert (GelSightSettings.model_fields["crop"].default,
            GelSightSettings.model_fields["timeout_s"].default) == (0.15, 2.0)
    assert (DEFAULT_CROP, DEFAULT_TIMEOUT_S) == (0.15, 2.0)
    # the protocol's sensor block and `tart robot sensor` take them from there
    spec = RobotRunProtocol(kind="robot-run", name="x", layouts={"random": {"trials": 1}},
                            sensor={"kind": "gelsight"})
    assert isinstance(spec.sensor, GelSightSettings)
    assert (spec.sensor.crop, spec.sensor.timeout_s) == (0.15, 2.0)
    args = build_parser().parse_args(["robot", "sensor"])
    assert (args.crop, args.timeout) == (0.15, 2.0)


@pytest.mark.parametrize("option,message", [
    (["--crop", "0.5"], "--crop 0.5: Input should be less than 0.5"),
    (["--timeout", "0"], "--timeout 0.0: Input should be greater than 0"),
])
def test_cli_refuses_a_bad_option_before_opening_a_device(tmp_path, capsys, option, message):
    from tart.cli import main

    # the device does not exist: the option is refused first, as the protocol's would be
    assert main(["robot", "sensor", "--device", str(tmp_path / "nope"), *option]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tart: error: {message}"]


def test_the_sensor_checks_its_arguments_with_the_models_limits(video):
    with pytest.raises(SensorError, match=r"gelsight: crop must satisfy: Input should be less "
                                          r"than 0.5, got 0.5"):
        GelSightSensor(str(video(2)), crop=0.5)
    with pytest.raises(SensorError, match="gelsight: timeout_s must satisfy"):
        GelSightSensor(str(video(2)), timeout_s=-1.0)
