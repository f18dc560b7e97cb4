"""``tart analyze`` end to end: every output, same bytes twice, the paper's totals, bad input."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from analysis.report import build_report
from analysis.synthetic import write_synthetic_records
from protocols import read_table
from tart.cli import main


def files_of(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


@pytest.mark.slow
def test_analyze_writes_every_table_and_figure_deterministically(small_records, tmp_path,
                                                                  capsys):
    out1, out2 = tmp_path / "r1", tmp_path / "r2"
    assert main(["analyze", small_records, "--out", str(out1)]) == 0
    assert "report.html" in capsys.readouterr().out
    assert main(["analyze", small_records, "--out", str(out2)]) == 0
    first, second = files_of(out1), files_of(out2)
    assert first.keys() == second.keys()
    differing = [name for name in first if first[name] != second[name]]
    assert differing == []  # same input, same bytes (PNG, PDF, CSV, HTML alike)

    html = (out1 / "report.html").read_text(encoding="utf-8")
    tables = sorted(p.stem for p in (out1 / "tables").glob("*.csv"))
    figures = sorted(p.stem for p in (out1 / "figures").glob("*.png"))
    expected_tables = {"table2_accuracy", "table1_configurations", "accuracy_groups",
                       "accuracy_participants", "touches_per_trial", "touches_distribution",
                       "dwell_by_group", "js_inter_participant", "js_participant_strategy",
                       "js_strategy_strategy", "most_touched", "confusion_humans",
                       "confusion_variance", "fabric_accuracy", "learning_curves",
                       "stats_mixed", "stats_mcnemar", "stats_paired", "stats_friedman"}
    assert expected_tables <= set(tables)
    assert {"accuracy", "touches_per_trial", "touches_distribution", "js_inter_participant",
            "js_participant_strategy", "js_strategy_strategy", "confusion", "most_touched",
            "learning_curves_DA", "learning_curves_noDA"} <= set(figures)
    for name in tables:
        for ext in ("csv", "md", "tex"):
            assert (out1 / "tables" / f"{name}.{ext}").stat().st_size > 0
        assert f'href="tables/{name}.csv"' in html
    for name in figures:
        assert (out1 / "figures" / f"{name}.pdf").read_bytes().startswith(b"%PDF")
        assert f'src="figures/{name}.png"' in html
    assert b"CreationDate" not in (out1 / "figures" / "accuracy.pdf").read_bytes()
    tex = (out1 / "tables" / "table2_accuracy.tex").read_text()
    assert "\\toprule" in tex and "\\midrule" in tex and "\\bottomrule" in tex
    # Table I has one row per configuration named in the sweep's sidecars
    md = (out1 / "tables" / "table1_configurations.md").read_text()
    assert "| DA |" in md and "| noDA |" in md
    assert "Jensen–Shannon distances leave out YOTO" in html


def test_no_figures_and_rerun_replaces_report(small_records, tmp_path):
    out = tmp_path / "r"
    assert main(["analyze", small_records, "--out", str(out), "--no-figures"]) == 0
    assert not (out / "figures").exists()
    assert "--no-figures" in (out / "report.html").read_text()
    assert main(["analyze", small_records, "--out", str(out), "--no-figures"]) == 0
    assert [p.name for p in tmp_path.iterdir()] == ["r"]  # no temporary folders left


def test_paper_totals_print_paper_percentages(tmp_path):
    # The paper's totals of k/320 (issue 3): Table II 66.88/90.00/88.13/89.38/80.63 %,
    # most-touched = chosen 63.75/56.25/32.50 %.
    root = tmp_path / "data"
    write_synthetic_records(
        root, participants=10, seeds=0, seed=11,
        n_correct={"humans": 214, "variance": 288, "entropy": 282, "random": 286, "yoto": 258},
        n_most_touched={"humans": 204, "variance": 180, "entropy": 104})
    report = build_report(root)
    tables = {item.name: item for s in report.sections for item in s.items
              if hasattr(item, "display")}
    row = tables["table2_accuracy"].display.loc["Accuracy (mean ± SD)"]
    means = {k: v.split(" ± ")[0] for k, v in row.items()}
    assert means == {"Humans": "66.88%", "Variance": "90.00%", "Entropy": "88.13%",
                     "Random": "89.38%", "YOTO": "80.63%"}
    shares = dict(zip(tables["most_touched"].display["Group"],
                      tables["most_touched"].display["Most touched = chosen"], strict=True))
    assert (shares["Humans"], shares["Variance"], shares["Entropy"]) == \
        ("63.75%", "56.25%", "32.50%")


def run_error(argv, capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all(line.startswith("tart: error: ") for line in err)
    return "\n".join(err)


def test_malformed_record_is_one_located_line_and_no_output(small_records, tmp_path, capsys):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    path = next(data.rglob("sub-01_ses-01_task-fabric4afc_beh.tsv"))
    lines = path.read_text().splitlines()
    cells = lines[3].split("\t")
    cells[14] = "yes"  # correct
    lines[3] = "\t".join(cells)
    path.write_text("\n".join(lines) + "\n")
    err = run_error(["analyze", str(data), "--out", str(tmp_path / "r")], capsys)
    assert str(path) in err and "row 4" in err and "'correct'" in err
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "r").exists()


def test_empty_folder_and_missing_folder(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    err = run_error(["analyze", str(tmp_path / "empty"), "--out", str(tmp_path / "r")], capsys)
    assert "no trials records" in err
    err = run_error(["analyze", str(tmp_path / "nope"), "--out", str(tmp_path / "r")], capsys)
    assert "no such data folder" in err


def test_refuses_to_replace_a_folder_that_is_not_a_report(small_records, tmp_path, capsys):
    out = tmp_path / "precious"
    out.mkdir()
    (out / "thesis.tex").write_text("keep me")
    err = run_error(["analyze", small_records, "--out", str(out), "--no-figures"], capsys)
    assert "not an earlier report" in err
    assert (out / "thesis.tex").read_text() == "keep me"


def test_bad_configuration_in_sidecar(small_records, tmp_path, capsys):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    beh = next((data / "derivatives" / "tart-robot").rglob("*_beh.tsv"))
    side = beh.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["configuration"] = {"dropout": 0.5}
    side.write_text(json.dumps(meta))
    err = run_error(["analyze", str(data), "--out", str(tmp_path / "r")], capsys)
    assert side.name in err and "configuration" in err


def test_duplicate_trial_across_files(small_records, tmp_path, capsys):
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    src = next(data.rglob("sub-01_ses-01_task-fabric4afc_beh.tsv"))
    copy = data / "extra" / src.name
    copy.parent.mkdir()
    shutil.copy(src, copy)
    err = run_error(["analyze", str(data), "--out", str(tmp_path / "r")], capsys)
    assert "is also in" in err and "row 2" in err


def test_partial_inputs_are_left_out_with_a_note(small_records, tmp_path):
    humans_only = tmp_path / "humans"
    shutil.copytree(small_records, humans_only, ignore=shutil.ignore_patterns("derivatives"))
    report = build_report(humans_only)
    assert any("No robot trials" in n for n in report.notes)
    names = {i.name for s in report.sections for i in s.items}
    assert "table2_accuracy" in names and "table1_configurations" not in names

    robots_only = tmp_path / "robots"
    shutil.copytree(Path(small_records) / "derivatives", robots_only / "derivatives")
    report = build_report(robots_only)
    assert any("No participant trials" in n for n in report.notes)
    names = {i.name for s in report.sections for i in s.items}
    assert "stats_friedman" in names and "accuracy_participants" not in names

    # a session cut short: touches of a trial that has no completed trial record
    cut = tmp_path / "cut"
    shutil.copytree(small_records, cut, ignore=shutil.ignore_patterns("derivatives"))
    beh = next(cut.rglob("sub-02_ses-01_task-fabric4afc_beh.tsv"))
    lines = beh.read_text().splitlines()
    beh.write_text("\n".join(lines[:-1]) + "\n")
    report = build_report(cut)
    assert any("belong to no completed trial" in n and "sub-02" in n for n in report.notes)
    assert read_table(beh).shape[0] == len(lines) - 2


def test_unanswered_trials_and_runs_without_design_trials(small_records, tmp_path):
    # A participant who gave no answer in a trial, and a robot run on random fabric subsets
    # (no design trial): the report still builds and counts them where they belong.
    data = tmp_path / "data"
    shutil.copytree(small_records, data)
    beh = next(data.rglob("sub-01_ses-01_task-fabric4afc_beh.tsv"))
    header, *rows = beh.read_text().splitlines()
    names = header.split("\t")
    cells = rows[0].split("\t")
    cells[names.index("response")] = "n/a"
    cells[names.index("correct")] = "0"
    rows[0] = "\t".join(cells)
    beh.write_text("\n".join([header, *rows]) + "\n")
    run = next(p for p in (data / "derivatives").rglob("*_beh.tsv") if "noDAs0" in p.name)
    header, *rows = run.read_text().splitlines()
    column = header.split("\t").index("design_trial")
    rows = ["\t".join(c if i != column else "n/a" for i, c in enumerate(r.split("\t")))
            for r in rows]
    run.write_text("\n".join([header, *rows]) + "\n")
    report = build_report(data)
    tables = {i.name: i for s in report.sections for i in s.items if hasattr(i, "display")}
    assert "(1 unanswered trials left out)" in tables["confusion_humans"].how
    assert int(tables["confusion_humans"].data.to_numpy().sum()) == 3 * 16 - 1
    assert "table1_configurations" in tables
