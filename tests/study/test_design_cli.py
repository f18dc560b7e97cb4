"""`tart design` and `tart design check` as a study designer uses them."""

from __future__ import annotations

import json

import pytest

from protocols import DESIGN, read_table
from tart.cli import main

FABRICS = "F01,F02,F03,F04,F05,F06,F07,F08"


def test_issue_command_writes_ten_checked_designs(tmp_path, capsys):
    out = tmp_path / "design"
    assert main(["design", "--fabrics", FABRICS, "--participants", "10", "--seed", "7",
                 "--out", str(out)]) == 0
    files = sorted(out.glob("sub-*/ses-01/beh/sub-*_ses-01_task-fabric4afc_design.tsv"))
    assert [f.parent.parent.parent.name for f in files] == [f"sub-{i:02d}" for i in range(1, 11)]
    for f in files:
        table = read_table(f, DESIGN)
        assert len(table) == 32
        side = json.loads(f.with_suffix(".json").read_text())
        assert side["Provenance"]["seed"] == 7
        assert side["Balance"]["distractor_position_spread"] == 0
        assert side["Balance"]["distractor_counts"] == {fab: 12 for fab in FABRICS.split(",")}
        sheet = f.with_name(f.name.replace("_design.tsv", "_setup.html"))
        html = sheet.read_text()
        assert html.count("<tr><td>") == 32
    capsys.readouterr()
    assert main(["design", "check", *map(str, files)]) == 0
    assert "ok: 10 participant design(s), 320 trials" in capsys.readouterr().out


def test_same_seed_same_bytes(tmp_path):
    for name in ("a", "b"):
        assert main(["design", "--fabrics", FABRICS, "--participants", "3", "--seed", "5",
                     "--out", str(tmp_path / name)]) == 0
    for f in sorted((tmp_path / "a").rglob("*.tsv")):
        twin = tmp_path / "b" / f.relative_to(tmp_path / "a")
        assert f.read_bytes() == twin.read_bytes()


def test_check_lists_violations_of_a_hand_made_design(tmp_path, capsys):
    path = tmp_path / "sub-01_ses-01_task-fabric4afc_design.tsv"
    rows = ["01\t1\t1\tA\tA\tB\tC\tD\t1", "01\t2\t2\tA\tB\tA\tC\tC\t2"]
    path.write_text("\t".join(DESIGN.column_names) + "\n" + "\n".join(rows) + "\n")
    assert main(["design", "check", str(path)]) == 1
    out = capsys.readouterr().out
    assert "participant 01, trial 2: [repeat-reference]" in out
    assert "participant 01, trial 2: [distractor-twice] distractor C" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--fabrics", "F01,F02,F01,F03,F04"], "fabric id 'F01' is given more than once"),
        (["--fabrics", "F01,F02,F03"], "at least 4 fabrics"),
        (["--fabrics", "F01,F0 2,F03,F04"], "must be letters and digits"),
        (["--fabrics", FABRICS, "--repeats", "6"], "multiple of 4"),
        (["--fabrics", FABRICS, "--participants", "0"], "at least 1"),
        ([], "no fabrics"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, capsys, args, message):
    out = tmp_path / "design"
    assert main(["design", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1 and err.startswith("tart: error: ")
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # no staging folder left behind either


def test_existing_design_is_not_overwritten(tmp_path, capsys):
    out = tmp_path / "design"
    args = ["design", "--fabrics", FABRICS, "--participants", "1", "--out", str(out)]
    assert main(args) == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert main([*args, "--seed", "9"]) == 2
    assert "already exists" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def write_confusion(path, fabrics, counts):
    lines = ["reference\t" + "\t".join(fabrics)]
    lines += [f + "\t" + "\t".join(str(c) for c in row) for f, row in zip(fabrics, counts,
                                                                          strict=True)]
    path.write_text("\n".join(lines) + "\n")


def test_confusion_matrix_picks_the_most_confused(tmp_path, capsys):
    fabrics = [f"F{i:02d}" for i in range(1, 7)]
    # By hand: F01-F02, F03-F04 are confused pairs; F05, F06 are always recognised.
    counts = [[6, 4, 0, 0, 0, 0], [3, 7, 0, 0, 0, 0], [0, 0, 5, 5, 0, 0],
              [0, 0, 2, 8, 0, 0], [0, 0, 0, 0, 10, 0], [0, 1, 0, 0, 0, 9]]
    confusion = tmp_path / "confusion.tsv"
    write_confusion(confusion, fabrics, counts)
    catalogue = tmp_path / "catalogue.tsv"
    catalogue.write_text("fabric\tname\n" + "".join(f"{f}\tcloth {f}\n" for f in fabrics))
    out = tmp_path / "design"
    assert main(["design", "--catalogue", str(catalogue), "--confusion", str(confusion),
                 "--k", "4", "--participants", "1", "--out", str(out)]) == 0
    assert "fabrics F01,F02,F03,F04" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("reference\tA\tB\tC\tD\nA\t1\t0\t0\t0\nB\t0\t1\t0\t0\nC\t0\t0\t1\t0\nD\t0\t0\t0\t-1\n",
         "row 5: column 'D': '-1' is not a non-negative count"),
        ("reference\tA\tB\tC\tD\nA\t1\t0\t0\nB\t0\t1\t0\t0\n", "row 2: 4 cells, the header has 5"),
        ("reference\tA\tB\tC\tD\nA\t1\t0\t0\t0\nB\t0\t1\t0\t0\nC\t0\t0\t1\t0\nE\t0\t0\t0\t1\n",
         "rows and columns must name the same fabrics"),
        ("reference\tA\tB\tC\tD\nA\t1\t0\t0\t0\nB\t0\t1\t0\t0\nC\t0\t0\t1\t0\nD\t0\t0\t0\tx\n",
         "'x' is not a non-negative count"),
    ],
)
def test_malformed_confusion_matrix(tmp_path, capsys, body, message):
    confusion = tmp_path / "confusion.tsv"
    confusion.write_text(body)
    out = tmp_path / "design"
    assert main(["design", "--confusion", str(confusion), "--k", "4", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and str(confusion) in err
    assert not out.exists()


def test_protocol_gives_the_defaults(tmp_path, capsys):
    from protocols import packaged_protocol

    out = tmp_path / "design"
    assert main(["design", "--protocol", str(packaged_protocol("paper-human-study")),
                 "--out", str(out)]) == 0
    assert len(list(out.glob("sub-*/ses-01/beh/*_design.tsv"))) == 10
    assert "(seed 7)" in capsys.readouterr().out


def test_unreadable_design_file_exits_2(tmp_path, capsys):
    path = tmp_path / "x_design.tsv"
    path.write_text("participant\ttrial\n01\t1\n")
    assert main(["design", "check", str(path)]) == 2
    assert "missing column(s) design_trial" in capsys.readouterr().err
