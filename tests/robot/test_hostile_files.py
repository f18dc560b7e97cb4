"""Hostile files on the robot side: a trunk or ImageNet weights file with a pickle payload,
a replay data set whose images point outside its folder, a pattern leaving it, an image
declaring gigapixels, and labels with ``../``. Each is refused in one line (exit 2 through
``tart``), the payload's marker file never appears, and nothing is written under ``--out``
or anywhere else. (Policy files: ``test_policy_file.py``.)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch
from PIL import Image

from robot.model.inception import InceptionNet, ModelError, load_pretrained
from tart.cli import main
from tests.hostile import tree_digest


class WritesMarker:
    """Unpickled, it writes its marker file (``exec`` named in the pickle)."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({str(self.marker)!r}, 'w').write('the payload ran')",))


def refused(capsys, args: list[str], root: Path) -> str:
    """Run ``tart ARGS``; assert exit 2, one line and ``root`` untouched; return the line."""
    before = tree_digest(root)
    status = main(args)
    captured = capsys.readouterr()
    assert status == 2, captured.err
    assert "Traceback" not in captured.err
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, lines
    assert tree_digest(root) == before
    return lines[0]


def test_a_trunk_file_with_a_payload_is_refused_and_never_runs(tmp_path, capsys):
    marker = tmp_path / "payload-ran"
    trunk = tmp_path / "evil.pt"
    torch.save({"state_dict": {"Conv2d_1a_3x3.conv.weight": WritesMarker(marker)},
                "card": {"format": "tart-trunk-1", "model": "inception-s"}}, trunk)
    line = refused(capsys, ["robot", "run", "robot-default", "--set", f"model.weights={trunk}",
                            "--out", str(tmp_path / "out"), "--no-progress"], tmp_path)
    assert line == (f"tart: error: {trunk}: not a tart trunk file (it holds more than tensors "
                    "(Unsupported global: GLOBAL exec was not an allowed global by default); "
                    "nothing in it was run)")
    assert not marker.exists()
    torch.load(trunk, weights_only=False)  # the file is live: unpickled, it runs
    assert marker.exists()


def test_imagenet_weights_with_a_payload_are_refused_and_never_run(tmp_path, capsys):
    marker = tmp_path / "payload-ran"
    weights = tmp_path / "inception_v3.pth"
    torch.save({"Conv2d_1a_3x3.conv.weight": WritesMarker(marker)}, weights)
    line = refused(capsys, ["robot", "run", "robot-default", "--set", "model.name=inception-pt",
                            "--set", f"model.weights={weights}", "--set",
                            "model.input_size=[80, 96]", "--out", str(tmp_path / "out"),
                            "--no-progress"], tmp_path)
    assert line == (f"tart: error: {weights}: not a readable torch state dict (it holds more "
                    "than tensors (Unsupported global: GLOBAL exec was not an allowed global by "
                    "default); nothing in it was run)")
    assert not marker.exists()
    with pytest.raises(ModelError, match="holds more than tensors"):  # the library call too
        load_pretrained(InceptionNet("s", num_classes=4, dropout=0.25), weights)
    assert not marker.exists()


# --- replay data sets ----------------------------------------------------------------


def replay_set(root: Path) -> Path:
    """Two fabrics, three 320x240 images each, in the default layout."""
    for fabric in ("F01", "F02"):
        (root / fabric).mkdir(parents=True)
        for k in range(3):
            Image.fromarray(np.full((240, 320, 3), 30 * k + 10, np.uint8)).save(
                root / fabric / f"{k:04d}.png")
    return root


@pytest.mark.parametrize("link", ["relative", "absolute"])
def test_a_data_set_image_linking_outside_its_folder_is_refused(tmp_path, capsys, link):
    data = replay_set(tmp_path / "ds")
    secret = tmp_path / "outside" / "secret.png"
    secret.parent.mkdir()
    Image.fromarray(np.zeros((240, 320, 3), np.uint8)).save(secret)
    target = "../../outside/secret.png" if link == "relative" else str(secret)
    os.symlink(target, data / "F01" / "0009.png")
    line = refused(capsys, ["robot", "dataset", str(data)], tmp_path)
    assert line == (f"tart: error: {data / 'F01' / '0009.png'}: links to {secret.resolve()}, "
                    f"outside the data set's folder {data.resolve()}; refused")
    protocol = tmp_path / "replay.yaml"
    protocol.write_text("kind: robot-run\nname: hostile\nlayouts: {random: {trials: 1}}\n"
                        "strategies: [random]\nbudgets: [5]\n"
                        "sensor: {kind: replay, path: ds}\nmodel: {weights: null}\n",
                        encoding="utf-8")
    line = refused(capsys, ["robot", "run", str(protocol), "--out", str(tmp_path / "out"),
                            "--no-progress"], tmp_path)
    assert "outside the data set's folder" in line
    assert not (tmp_path / "out").exists()


def test_a_pattern_leaving_the_data_set_is_refused(tmp_path, capsys):
    data = replay_set(tmp_path / "ds")
    line = refused(capsys, ["robot", "dataset", str(data), "--pattern",
                            "../{fabric}/{sample}.{ext}"], tmp_path)
    assert line == ("tart: error: replay pattern '../{fabric}/{sample}.{ext}' must be a path "
                    "inside the data set (relative, no '..')")


def test_an_image_declaring_gigapixels_is_refused_before_it_is_decoded(tmp_path, capsys):
    data = replay_set(tmp_path / "ds")
    Image.new("L", (5_000, 5_000)).save(data / "F02" / "0003.png")  # 25 Mpx in ~25 kB
    assert (data / "F02" / "0003.png").stat().st_size < 2**20
    line = refused(capsys, ["robot", "dataset", str(data)], tmp_path)
    assert line == (f"tart: error: {data / 'F02' / '0003.png'}: image is 5000x5000 pixels, "
                    "over the 16777216 a tactile frame may have; refused undecoded")


def test_an_image_of_another_format_under_a_png_name_is_never_decoded(tmp_path, capsys):
    """Image.open goes by the bytes: an EPS named .png would reach Ghostscript."""
    data = replay_set(tmp_path / "ds")
    Image.new("RGB", (320, 240)).save(data / "F01" / "0003.png", format="EPS")
    assert (data / "F01" / "0003.png").read_bytes().startswith(b"%!PS-Adobe")
    line = refused(capsys, ["robot", "dataset", str(data)], tmp_path)
    assert line == (f"tart: error: {data / 'F01' / '0003.png'}: cannot read image (not a PNG "
                    "or JPEG file; other formats are not decoded)")


def test_a_touch_cache_entry_with_a_pickle_or_a_huge_header_is_a_miss(tmp_path):
    """A shared cache folder is a file from outside too: an object array (a pickle) or a
    header declaring 30 GB is a miss, rewritten by the next render, and never loaded."""
    import io as _io

    from robot.core.cache import TouchCache

    cache = TouchCache(tmp_path / "cache")
    marker = tmp_path / "payload-ran"
    path = cache.path("ab" * 32)
    path.parent.mkdir(parents=True)
    np.save(path, np.array([WritesMarker(marker)], dtype=object), allow_pickle=True)
    assert cache.get("ab" * 32) is None
    assert not marker.exists()
    header = _io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "|u1", "fortran_order": False,
                                                  "shape": (100_000, 100_000, 3)})
    path.write_bytes(header.getvalue() + b"\0" * 64)
    assert cache.get("ab" * 32) is None
    image = np.zeros((240, 320, 3), np.uint8)
    cache.put("ab" * 32, image)
    assert np.array_equal(cache.get("ab" * 32), image)


# --- labels --------------------------------------------------------------------------


@pytest.mark.parametrize("label", ["../x", "../../etc", "a/b", "x."])
def test_a_run_label_with_a_path_is_refused_at_parse_time(tmp_path, capsys, label):
    line = refused(capsys, ["robot", "run", "robot-default", "--set", f"label={label}",
                            "--out", str(tmp_path / "out"), "--no-progress"], tmp_path)
    assert line.endswith(f"(--set label={label}): label: String should match pattern "
                         "'^[0-9a-zA-Z]*$'")
