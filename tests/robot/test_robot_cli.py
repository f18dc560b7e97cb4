"""`tart robot fabrics` and `tart robot difficulty` from the command line."""

from __future__ import annotations

import json

import pytest
from PIL import Image

from tart.cli import main

pytest.importorskip("taxim")


def test_fabrics_writes_a_contact_sheet(tmp_path, capsys):
    out = tmp_path / "sheet"
    code = main(["robot", "fabrics", "--out", str(out), "--fabrics", "F01,F14,F18",
                 "--touches", "2", "--scale", "0.25", "--columns", "2"])
    assert code == 0
    path = out / "fabrics-contact-sheet.png"
    with Image.open(path) as im:
        # 2 cells across of 2 thumbnails 80 px wide, 6 px gaps: 2*160 + 3*6 = 338;
        # 2 rows of (16 px label + one 60 px row of thumbnails), 3 gaps: 2*76 + 18 = 170
        assert im.size == (338, 170)
    assert "3 fabrics x 2 touches" in capsys.readouterr().out


def test_unknown_fabric_is_one_error_line(tmp_path, capsys):
    code = main(["robot", "fabrics", "--out", str(tmp_path / "x"), "--fabrics", "F01,Q7"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tart: error: --fabrics: not in the catalogue: Q7")
    assert not (tmp_path / "x").exists()


def test_bad_catalogue_is_reported_with_its_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: fabric-catalogue\nfabrics:\n  - id: A1\n    ends_per_cm: 0\n",
                   encoding="utf-8")
    code = main(["robot", "fabrics", "--out", str(tmp_path / "x"), "--catalogue", str(bad)])
    assert code == 2
    err = capsys.readouterr().err
    assert f"tart: error: {bad}: line 3: fabrics[0] (A1): ends_per_cm" in err
    assert "Traceback" not in err


def test_difficulty_command_writes_json(tmp_path, capsys):
    code = main(["robot", "difficulty", "--fabrics", "F14,F18,F16", "--touches", "3",
                 "--trials", "50", "--out", str(tmp_path)])
    assert code == 0
    result = json.loads((tmp_path / "difficulty.json").read_text(encoding="utf-8"))
    assert result["fabrics"] == ["F14", "F18", "F16"] and result["touches"] == 3
    assert 0.0 <= result["afc_accuracy"] <= 1.0
    assert "1-NN accuracy" in capsys.readouterr().out


def test_unwritable_output_is_one_error_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")  # --out names a file, not a folder
    code = main(["robot", "fabrics", "--out", str(blocker), "--fabrics", "F14", "--touches", "1",
                 "--scale", "0.1"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot write" in err[0]


def test_dataset_command_checks_every_image(tmp_path, capsys):
    for fabric, n in (("F1", 2), ("F2", 3)):
        (tmp_path / fabric).mkdir()
        for k in range(n):
            Image.new("RGB", (320, 240), (k, 9, 9)).save(tmp_path / fabric / f"{k}.png")
    assert main(["robot", "dataset", str(tmp_path)]) == 0
    assert "2 fabrics, 5 images, 2-3 per fabric" in capsys.readouterr().out
    Image.new("RGB", (64, 48)).save(tmp_path / "F2" / "small.jpg")
    (tmp_path / "F1" / "broken.png").write_bytes(b"\x89PNG broken")
    assert main(["robot", "dataset", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert any("F1/broken.png: cannot read image" in line for line in err)
    assert any("F2/small.jpg: image is 64x48, expected 320x240" in line for line in err)


def test_difficulty_runs_on_the_packaged_families_by_name(tmp_path, capsys):
    code = main(["robot", "difficulty", "--catalogue", "families", "--fabrics", "K01,P05,N01",
                 "--touches", "3", "--trials", "50", "--out", str(tmp_path)])
    assert code == 0
    result = json.loads((tmp_path / "difficulty.json").read_text(encoding="utf-8"))
    assert result["fabrics"] == ["K01", "P05", "N01"] and result["touches"] == 3
    capsys.readouterr()
    # a woven id is not in the families catalogue: one line, listing what is
    assert main(["robot", "fabrics", "--catalogue", "families", "--fabrics", "F01",
                 "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not in the catalogue: F01 (known: K01, K02" in err[0]


def test_the_command_line_builds_without_torch():
    """The session window's PsychoPy environment has no torch: building ``tart``'s parser
    (every wing registers its commands) must not import it."""
    import subprocess
    import sys

    code = ("import sys; sys.modules['torch'] = None\n"
            "from tart.cli import build_parser; build_parser()\n"
            "assert 'torch' not in [m for m in sys.modules if sys.modules[m] is not None]")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_classify_lists_the_registrys_models_and_their_needs_without_torch():
    """``--models`` and its help come from the model registry, read without torch."""
    import os
    import subprocess
    import sys

    code = ("import sys, argparse; sys.modules['torch'] = None\n"
            "from robot.cli import commands\n"
            "parser = argparse.ArgumentParser(prog='tart'); sub = parser.add_subparsers()\n"
            "commands.register(sub)\n"
            "print(sub.choices['robot'].format_help())\n"
            "sub.choices['robot'].parse_args(['classify', '--help'])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "COLUMNS": "400"})
    assert done.returncode == 0, done.stderr
    assert ("comma-separated: inception-s, inception-ri, inception-pt (needs "
            "--imagenet-weights), inception-tactile (needs --trunk)") in done.stdout
    assert "or 96x128 when an Inception-v3 model is asked for" in done.stdout
