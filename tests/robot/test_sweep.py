"""robot-sweep files: validation before anything runs, cells = base + overrides, in-process runs.

The Ray side (local Ray, two nodes, killed workers and drivers) is in
``test_sweep_ray.py``; everything here runs without Ray.
"""

from __future__ import annotations

import sys
import types

import pytest

from protocols import ProtocolError, TartError
from robot.execution.driver import run_protocol
from robot.execution.sweep import load_sweep, run_sweep
from tart.cli import main
from tests.robot.sweep_helpers import (
    TWO_CELLS,
    record_files,
    trial_keys,
    write_base,
    write_gratings,
    write_sweep,
)


@pytest.fixture(scope="module")
def gratings(tmp_path_factory):
    return write_gratings(tmp_path_factory.mktemp("gratings"))


@pytest.fixture
def folder(tmp_path, gratings):
    write_base(tmp_path, gratings, trials=2)
    return tmp_path


def test_shipped_ablation_sweep_is_the_papers_table_one():
    sweep = load_sweep("robot-sweep-ablation")
    # the paper's Table I rows: DA with DR 0.25, no DA (DR 0.25), DA with DR 0.5 / 0.15 / 0.05
    expected = [("DA, DR=0.25", True, 0.25), ("No DA", False, 0.25), ("DR=0.5", True, 0.5),
                ("DR=0.15", True, 0.15), ("DR=0.05", True, 0.05)]
    got = [(c.name, c.protocol.model.augment, c.protocol.model.dropout) for c in sweep.cells]
    assert got == expected
    for cell in sweep.cells:
        assert cell.protocol.name == cell.name  # the configuration Table I groups by
        assert sorted(cell.protocol.strategies) == ["entropy", "random", "variance", "yoto"]
        assert cell.protocol.budgets == [25]
    assert len({c.label for c in sweep.cells}) == 5


def test_shipped_models_sweep_names_the_missing_weights_file(capsys, tmp_path):
    code = main(["robot", "sweep", "robot-sweep-models", "--out", str(tmp_path / "out"),
                 "--workers", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "robot-sweep-models.yaml: line" in err[0] and "cell 'Inception-PT'" in err[0]
    assert "inception_v3_imagenet.pth: no such file" in err[0]
    assert not (tmp_path / "out").exists()


def test_shipped_acp_sweep_is_a_replay_of_the_ablation():
    with pytest.raises(TartError, match=r"cell 'DA, DR=0.25'.*replay data set folder"):
        run_sweep("robot-sweep-ablation-acp", "unused", workers=1, progress=False)
    sweep = load_sweep("robot-sweep-ablation-acp", ["sensor.path=/data/acp"])
    assert {c.protocol.sensor.kind for c in sweep.cells} == {"replay"}
    assert [c.name for c in sweep.cells] == [c.name for c in load_sweep(
        "robot-sweep-ablation").cells]


def test_shipped_hard_sweep_is_the_ablation_on_the_hard_set_with_its_learner_pinned():
    from robot.fabrics.catalogue import catalogue_path

    sweep = load_sweep("robot-sweep-ablation-hard")
    assert [(c.name, c.label) for c in sweep.cells] == [
        (c.name, c.label) for c in load_sweep("robot-sweep-ablation").cells]
    for cell in sweep.cells:
        p = cell.protocol
        assert p.sensor.kind == "synthetic" and p.sensor.catalogue == "ablation-hard"
        assert p.layouts.random.trials == 100 and p.seeds == 1 and p.budgets == [25]
        assert p.layouts.random.fabrics == [f"H{i:02d}" for i in range(1, 9)]
        # the learner does not follow a new default: the paper's MC-dropout head on the
        # frozen tactile-v1 trunk
        assert (p.model.name, p.model.weights, p.model.train_layers) == (
            "inception-s", "tactile-v1", "head")
    assert catalogue_path("ablation-hard").is_file()


def test_the_hard_sweep_at_fewer_trials_is_the_first_trials_of_the_full_one():
    # the sweep is run in stages (25, 50, ... trials a cell, each resuming the last): that
    # is one sweep only if a cell's trial t has the same layout and seeds whatever the
    # number of trials, and the same in every cell (the effects pair trials across cells)
    from robot.runs.plan import plan_protocol

    def planned(trials: int) -> dict[str, list[tuple]]:
        sweep = load_sweep("robot-sweep-ablation-hard", [f"layouts.random.trials={trials}"])
        return {c.label: [(t.strategy.name, t.layout, t.seeds)
                          for t in plan_protocol(c.protocol).trials] for c in sweep.cells}

    few, full = planned(3), planned(100)
    for label, trials in few.items():
        kept = [t for t in full[label] if t[1].trial <= 3]
        assert trials == kept and len(trials) == 4 * 3
    layouts = {label: [(t[1], t[2]) for t in trials] for label, trials in few.items()}
    assert len({repr(v) for v in layouts.values()}) == 1  # every cell: the same trials


def test_grid_and_cells_cross_and_name_the_cells(folder):
    path = write_sweep(folder, TWO_CELLS + "grid:\n  seed: [0, 5]\n  model.dropout: [0.15]\n")
    sweep = load_sweep(path)
    got = [(c.name, c.label, c.protocol.seed, c.protocol.model.dropout, c.protocol.model.augment)
           for c in sweep.cells]
    assert got == [("DA, DR=0.25, seed=0, dropout=0.15", "daseed0dropout015", 0, 0.15, True),
                   ("DA, DR=0.25, seed=5, dropout=0.15", "daseed5dropout015", 5, 0.15, True),
                   ("No DA, seed=0, dropout=0.15", "nodaseed0dropout015", 0, 0.15, False),
                   ("No DA, seed=5, dropout=0.15", "nodaseed5dropout015", 5, 0.15, False)]


@pytest.mark.parametrize("body,line,message", [
    # an unknown field of the protocol, in a cell
    ('cells:\n  - name: a\n    set: {model.dropuot: 0.1}\n', 6,
     "cell 'a': model.dropuot: unknown key"),
    # an unknown field in the grid
    ("grid:\n  model.augmnt: [true, false]\n", 5, "cell 'augmnt=true': model.augmnt: unknown key"),
    # an empty grid field
    ("grid:\n  model.dropout: []\n", 5, "grid.model.dropout: no values (give at least one)"),
    # a value the protocol refuses (the second of the grid's values)
    ("grid:\n  model.dropout: [0.25, 1.5]\n", 5, "cell 'dropout=1.5': model.dropout: "
                                                 "Value error, "),
    # a refused strategy in the sweep-wide set
    ("set: {strategies: [variance, greedy]}\ngrid: {seed: [0]}\n", 4,
     "cell 'seed=0': strategies: Value error, unknown strategy 'greedy'"),
    # an unknown key of the sweep itself
    ("cells: [{name: a}]\ngird: {seed: [1]}\n", 5, "gird: unknown key"),
])
def test_bad_sweep_is_one_located_line_before_anything_runs(folder, capsys, body, line,
                                                            message):
    path = write_sweep(folder, body)
    out = folder / "out"
    assert main(["robot", "sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(f"tart: error: {path}: line {line}: "), err[0]
    assert message in err[0], err[0]
    assert not out.exists()


def test_a_sweep_without_cells_and_two_cells_sharing_a_label_are_refused(folder):
    with pytest.raises(ProtocolError, match="the sweep has no cells"):
        load_sweep(write_sweep(folder, "set: {seed: 1}\n"))
    path = write_sweep(folder, "cells:\n  - {name: a, label: x}\n  - {name: b, label: x}\n")
    with pytest.raises(ProtocolError, match=r"line 6: cells 'a' and 'b' would share the label"):
        load_sweep(path)


def test_a_refused_command_line_set_names_it(folder):
    path = write_sweep(folder, TWO_CELLS)
    with pytest.raises(ProtocolError) as info:
        load_sweep(path, ["model.dropout=2"])
    assert str(info.value).startswith(f"{path} (--set model.dropout=2): cell 'DA, DR=0.25': "
                                      "model.dropout: ")


def test_without_ray_more_than_one_worker_is_a_one_line_error(folder, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    path = write_sweep(folder, TWO_CELLS)
    assert main(["robot", "sweep", str(path), "--out", str(folder / "out"),
                 "--workers", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ['tart: error: a sweep with more than one worker runs on Ray, which is not '
                   'installed: pip install -e ".[sweep]" (or run with --workers 1, in this '
                   'process)']
    assert not (folder / "out").exists()


def test_a_local_ray_that_does_not_start_is_a_one_line_error(folder, capsys, monkeypatch):
    # what Ray 2.x raises (a bare Exception) when its node misses its own startup wait
    said = ("The current node timed out during startup. This could happen because some of "
            "the raylet failed to startup or the GCS has become overloaded.")

    def init(**_options):
        raise Exception(said)

    fake = types.SimpleNamespace(is_initialized=lambda: False, init=init)
    monkeypatch.setitem(sys.modules, "ray", fake)
    path = write_sweep(folder, TWO_CELLS)
    assert main(["robot", "sweep", str(path), "--out", str(folder / "out"),
                 "--workers", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()  # the cells' progress bars, then:
    assert err[-1] == f"tart: error: cannot start a local Ray: {said}"
    assert not any("Traceback" in line for line in err)
    assert not list((folder / "out").rglob("*.tsv"))  # no trial began


def test_a_bug_under_ray_init_keeps_its_traceback(folder, monkeypatch):
    # only Ray's own start-up failures become one line; anything else is a bug
    def init(**_options):
        raise TypeError("init() got an unexpected keyword argument 'num_gpu'")

    monkeypatch.setitem(sys.modules, "ray", types.SimpleNamespace(
        is_initialized=lambda: False, init=init))
    path = write_sweep(folder, TWO_CELLS)
    with pytest.raises(TypeError, match="num_gpu"):
        main(["robot", "sweep", str(path), "--out", str(folder / "out"), "--workers", "2"])


@pytest.mark.slow
def test_in_process_sweep_equals_the_cells_run_alone_and_resumes(folder, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # --workers 1 must not need Ray
    path = write_sweep(folder, TWO_CELLS)
    assert main(["robot", "sweep", str(path), "--out", str(folder / "sweep"), "--workers", "1",
                 "--no-progress"]) == 0
    shown = capsys.readouterr().out
    assert "2 cell(s), 8 trial(s) run in this process, 0 already done" in shown
    assert "DA, DR=0.25" in shown and "No DA" in shown
    for cell in load_sweep(path).cells:
        run_protocol(folder / "base.yaml", folder / "alone" / cell.label,
                     overrides=cell.overrides, progress=False)
    alone, swept = record_files(folder / "alone"), record_files(folder / "sweep")
    # 2 cells x (2 strategies x (trials, touches, rounds) x (tsv + json), and the
    # dataset_description.json of the cell's data folder and of its robot derivative)
    assert len(swept) == 2 * (2 * 3 * 2 + 2)
    assert swept == alone
    sidecar = swept["noda/derivatives/tart-robot/sub-nodavariance07s3/beh/"
                    "sub-nodavariance07s3_task-fabric4afc_beh.json"]
    assert sidecar["Provenance"]["configuration"] == "No DA"
    assert sorted(trial_keys(folder / "sweep")) == sorted(set(trial_keys(folder / "sweep")))
    again = run_sweep(path, folder / "sweep", workers=1, progress=False)
    assert [(s.trials_run, s.trials_skipped) for s in again.summaries] == [(0, 4), (0, 4)]


@pytest.mark.slow
def test_tart_analyze_turns_a_sweep_folder_into_table_one(folder):
    import numpy as np
    import pandas as pd

    path = write_sweep(folder, TWO_CELLS)
    run_sweep(path, folder / "sweep", workers=1, overrides=["seeds=2"], progress=False)
    assert main(["analyze", str(folder / "sweep"), "--out", str(folder / "report"),
                 "--no-figures"]) == 0
    table = pd.read_csv(folder / "report" / "tables" / "table1_configurations.csv")
    # expected, from the trials files alone: per run (one cell, strategy and repetition)
    # the share of correct trials; per cell and strategy the mean and SD (ddof 1) of the
    # two repetitions' shares
    expected = {}
    for beh in (folder / "sweep").rglob("*_beh.tsv"):
        cell = {"da": "DA, DR=0.25", "noda": "No DA"}[beh.relative_to(folder / "sweep").parts[0]]
        trials = pd.read_csv(beh, sep="\t")
        expected.setdefault((cell, trials["strategy"].iloc[0]), []).append(
            trials["correct"].mean())
    assert len(expected) == 4 and all(len(v) == 2 for v in expected.values())
    got = {(r.configuration, r.group): (r.mean, r.sd, r.n_units) for r in table.itertuples()}
    assert set(got) == set(expected)
    for key, shares in expected.items():
        assert got[key][0] == pytest.approx(np.mean(shares))
        assert got[key][1] == pytest.approx(np.std(shares, ddof=1))
        assert got[key][2] == 2
    curves = pd.read_csv(folder / "report" / "tables" / "learning_curves.csv")
    assert set(curves["configuration"]) == {"DA, DR=0.25", "No DA"}
    assert sorted(curves["round"].unique()) == [0, 1, 2]  # budget 7: rounds 0..2


def test_an_inline_base_is_located_in_the_sweep_file(tmp_path, gratings):
    path = tmp_path / "inline.yaml"
    path.write_text("kind: robot-sweep\nname: inline\nbase:\n  kind: robot-run\n  name: x\n"
                    "  layouts: {random: {trials: 2}}\n"
                    f"  sensor: {{kind: replay, path: {gratings}}}\n"
                    "  budgets: [4]\n"
                    "cells: [{name: '007', set: {seed: 1}}]\n")
    with pytest.raises(ProtocolError) as info:
        load_sweep(path)
    # the fault is the inline base's own: its line in the sweep file, no cell named
    assert str(info.value) == (f"{path}: line 8: budgets: Value error, budget 4 is under 5 "
                               "(the initial touches of all five objects)")
    path.write_text(path.read_text().replace("budgets: [4]", "budgets: [6]"))
    (cell,) = load_sweep(path).cells
    # a label of digits stays text; an inline base's paths resolve in the sweep's folder
    assert (cell.label, cell.protocol.label, cell.protocol.seed) == ("007", "007", 1)
    assert cell.protocol_path == path and cell.base_dir == tmp_path.resolve()


def test_tart_robot_run_on_a_sweep_file_points_at_tart_robot_sweep(tmp_path, capsys):
    assert main(["robot", "run", "robot-sweep-ablation", "--out", str(tmp_path / "o")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert ("robot-sweep-ablation.yaml: line 14: kind: a robot-sweep file: run it with "
            "`tart robot sweep " in line)
    assert not (tmp_path / "o").exists()


# --------------------------------------------------------------------------- refused options


@pytest.mark.parametrize(("option", "argv", "message"), [
    ("no-such-sweep.yaml", ["{tmp}/no-such-sweep.yaml"], "no-such-sweep.yaml"),  # SWEEP.yaml
    ("--out", ["{sweep}", "--out", "{file}"], "a-file.txt: is a file, not a folder"),
    ("--workers", ["{sweep}", "--workers", "0"], "--workers must be at least 1 (got 0)"),
    ("--workers", ["{sweep}", "--workers", "two"], "expected a whole number, got 'two'"),
    ("--address", ["{sweep}", "--address", "my cluster"], "should match pattern"),
    ("--set", ["{sweep}", "--set", "seed"], "expected KEY=VALUE, got 'seed'"),
    ("--set", ["{sweep}", "--set", "model.dropout=2"], "(--set model.dropout=2)"),
])
def test_every_bad_sweep_option_is_one_line_before_any_work(folder, capsys, option, argv,
                                                             message):
    file = folder / "a-file.txt"
    file.write_text("not a folder\n")
    sweep = write_sweep(folder, TWO_CELLS)
    argv = [a.format(tmp=folder, file=file, sweep=sweep) for a in argv]
    out = folder / "out"
    if "--out" not in argv:
        argv += ["--out", str(out)]
    assert main(["robot", "sweep", "--no-progress", *argv]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("tart: error: ") and option in err[0] and message in err[0], err[0]
    assert captured.out == "" and not out.exists()
    assert file.read_text() == "not a folder\n"


@pytest.mark.parametrize(("cell", "message"), [
    # Inception-v3 cannot run on the tiny model's 48 x 64 input
    ("{model.name: inception-ri}", "model: Value error, input_size 48x64: inception-ri "
                                   "(Inception-v3) needs at least 75x75"),
    ("{model.name: filterbank, model.weights: trunk.pt}",
     "model.weights: the filterbank model takes no weights file"),
    ("{model.weights: missing.pt}", "model.weights: {folder}/missing.pt: no such file "
                                    "(inception-s takes a trunk written by tart robot pretrain"),
    ("{model.name: inception-pt, model.input_size: [75, 100]}",
     "model.weights: inception-pt needs a local ImageNet weights file"),
])
def test_a_cell_whose_model_cannot_run_is_refused_with_its_line(folder, capsys, cell, message):
    path = write_sweep(folder, f"cells:\n  - name: a\n    set: {cell}\n")
    out = folder / "out"
    assert main(["robot", "sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    message = message.format(folder=folder)
    # line 5 names the cell; a fault the protocol's own check finds names the line of the
    # cell's `set:` that caused it (line 6)
    line = 6 if message.startswith("model: ") else 5
    assert err[0].startswith(f"tart: error: {path}: line {line}: cell 'a': {message}"), err[0]
    assert not out.exists()
