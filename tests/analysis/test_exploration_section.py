"""The report's "How each participant explores": shown from the fit file, its numbers the
file's, kept apart by kind of participant, and the paired tests over participants."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.stats import t as student_t

from analysis.report.sections.exploration import model_tests, parameters_wide, read_exploration
from protocols import read_table
from protocols.exploration import EXPLORATION
from tart.cli import main

from .latex_tools import NO_PDFLATEX, PDFLATEX, compile_tables


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from study.design_files import write_study_design
    from study.simulate import SimulationModel, simulate_participants

    root = tmp_path_factory.mktemp("explores")
    write_study_design(["F01", "F02", "F03", "F04", "F05"], 3, 7, root / "design")
    simulate_participants(root / "design", 3, 4, root / "data",
                          SimulationModel(video_share=0.2), trials=10)
    # participant 3 stands in for a person: the same records as a human's
    from protocols import TOUCHES, TRIALS, human_path, write_table

    for suffix, schema in (("beh", TRIALS), ("events", TOUCHES)):
        path = human_path(root / "data", "sim03", "01", suffix)
        frame = read_table(path, schema).assign(agent="03")
        if suffix == "beh":
            frame = frame.assign(agent_kind="human")
        write_table(human_path(root / "data", "03", "01", suffix), frame, schema)
    import shutil

    shutil.rmtree(root / "data" / "sub-sim03")
    return root


def analyze(data, out, *options):
    assert main(["analyze", str(data), "--out", str(out), "--no-figures", *options]) == 0
    return out / "tables"


def test_without_a_fit_the_report_says_how_to_make_one(study, tmp_path):
    tables = analyze(study / "data", tmp_path / "report")
    assert not list(tables.glob("exploration*"))
    assert "tart fit exploration" in (tmp_path / "report" / "report.html").read_text("utf-8")


def test_the_fitted_parameters_are_the_fit_files(study, tmp_path, capsys):
    assert main(["fit", "exploration", str(study / "data")]) == 0
    capsys.readouterr()
    fit = next((study / "data" / "derivatives").rglob("*_exploration.tsv"))
    tables = analyze(study / "data", tmp_path / "report")
    shown = pd.read_csv(tables / "exploration_parameters_simulated.csv")
    humans = pd.read_csv(tables / "exploration_parameters.csv", dtype={"agent": str})
    expected = read_table(fit, EXPLORATION)
    for _, row in expected.iterrows():
        table = humans if row["agent_kind"] == "human" else shown
        got = table.loc[table["agent"] == row["agent"], row["parameter"]].iloc[0]
        if pd.isna(row["estimate"]):
            assert pd.isna(got)
        else:
            assert got == pytest.approx(row["estimate"], abs=1e-9)
    markdown = (tables / "exploration_parameters_simulated.md").read_text("utf-8")
    assert "Exploration model per participant (simulated participants)" in markdown
    assert (tables / "exploration_models_simulated.csv").exists()
    assert (tables / "exploration_model_tests_simulated.csv").exists()
    assert humans["agent"].tolist() == ["03"] and set(shown["agent"]) == {"sim01", "sim02"}
    # simulated participants left out: so is their fit
    tables = analyze(study / "data", tmp_path / "without", "--simulated", "exclude")
    assert sorted(p.name for p in tables.glob("exploration_parameters*")) == [
        "exploration_parameters.csv", "exploration_parameters.md", "exploration_parameters.tex"]


def test_a_malformed_fit_file_stops_the_report_with_its_line(study, tmp_path, capsys):
    import shutil

    data = tmp_path / "data"
    shutil.copytree(study / "data", data)
    fit = next(data.rglob("*_exploration.tsv"), None)
    if fit is None:
        assert main(["fit", "exploration", str(data)]) == 0
        fit = next(data.rglob("*_exploration.tsv"))
    lines = fit.read_text("utf-8").splitlines()
    cells = lines[3].split("\t")
    cells[3] = "lots"
    lines[3] = "\t".join(cells)
    fit.write_text("\n".join(lines) + "\n", encoding="utf-8")
    capsys.readouterr()
    assert main(["analyze", str(data), "--out", str(tmp_path / "r"), "--no-figures"]) == 2
    assert f"{fit}: row 4: column 'estimate'" in capsys.readouterr().err


def test_the_full_model_against_a_simpler_one_over_participants():
    rows = []
    full = [-1.10, -1.05, -1.20, -0.95, -1.00]
    uniform = [np.log(0.25)] * 5
    for i, (f, u) in enumerate(zip(full, uniform, strict=True)):
        rows += [{"agent": f"p{i}", "agent_kind": "human", "model": "full",
                  "loglik_per_touch": f, "n_touches": 40, "best": 1},
                 {"agent": f"p{i}", "agent_kind": "human", "model": "uniform",
                  "loglik_per_touch": u, "n_touches": 40, "best": 0}]
    (row,) = model_tests(pd.DataFrame(rows)).to_dict("records")
    d = np.array(full) - np.log(0.25)
    assert row["participants"] == 5 and row["better"] == 5
    assert row["difference"] == pytest.approx(d.mean())
    # all five differences positive: the exact two-sided signed-rank p is 2 / 2^5
    assert row["wilcoxon_p"] == pytest.approx(2 / 32)
    t = d.mean() / (d.std(ddof=1) / np.sqrt(5))
    assert row["t_p"] == pytest.approx(2 * student_t.sf(t, 4))


def test_a_later_fit_of_a_participant_supersedes_an_earlier_one(tmp_path):
    from protocols import write_table
    from protocols.exploration import PARAMETERS

    def fit(path, value):
        rows = [{"agent": "01", "agent_kind": "human", "parameter": p,
                 "estimate": value if p == "revisit_reference" else 0.25, "ci_low": 0.0,
                 "ci_high": 1.0, "identified": 0, "n_trials": 8, "n_events": 10}
                for p in PARAMETERS]
        write_table(path, rows, EXPLORATION)

    fit(tmp_path / "a" / "x_exploration.tsv", 0.1)
    fit(tmp_path / "b" / "x_exploration.tsv", 0.4)
    parameters, models = read_exploration(tmp_path)
    wide = parameters_wide(parameters)
    assert wide["revisit_reference"].tolist() == [0.4] and models.empty


@pytest.mark.skipif(PDFLATEX is None, reason=NO_PDFLATEX)
def test_the_exploration_latex_tables_compile(study, tmp_path, capsys):
    # as every other table of a report does (tests/analysis/test_latex_tables.py)
    import shutil

    data = tmp_path / "data"
    shutil.copytree(study / "data", data)
    if next(data.rglob("*_exploration.tsv"), None) is None:
        assert main(["fit", "exploration", str(data)]) == 0
    capsys.readouterr()
    tables = sorted(analyze(data, tmp_path / "report").glob("exploration*.tex"))
    assert len(tables) >= 4  # parameters, models and tests; participants and simulated apart
    errors, pages, _ = compile_tables(tables, tmp_path / "latex")
    assert errors == {} and pages == len(tables)
