"""robot-run protocol files: the shipped ones load, bad ones fail with located one-line errors."""

from __future__ import annotations

import pytest

from protocols import ProtocolError, packaged_protocol
from robot.protocol import load_robot_protocol
from tart.cli import main


def test_the_paper_protocol_is_the_paper_configuration():
    p = load_robot_protocol(packaged_protocol("robot-paper"))
    # the paper, section IV-B/C: Inception-S, dropout 0.25, all layers trained at the
    # sensor's 320 x 240, 10 rotations, 10 epochs + 10 per round, 20 rounds, 4 strategies
    assert p.model.name == "inception-s" and p.model.train_layers == "all"
    assert p.model.input_size == (240, 320) and p.model.dropout == 0.25
    assert (p.model.rotations, p.model.epochs_initial, p.model.epochs_per_round) == (10, 10, 10)
    assert max(p.budgets) == 25
    assert sorted(p.strategies) == ["entropy", "random", "variance", "yoto"]


@pytest.mark.parametrize("tag,augment,dropout", [
    ("noda", False, 0.25), ("dr005", True, 0.05), ("dr015", True, 0.15),
    ("dr025", True, 0.25), ("dr05", True, 0.5)])
def test_ablation_protocols(tag, augment, dropout):
    p = load_robot_protocol(packaged_protocol(f"robot-ablation-{tag}"))
    assert (p.model.augment, p.model.dropout) == (augment, dropout)


def test_bad_protocol_is_one_located_line(tmp_path, capsys):
    path = tmp_path / "run.yaml"
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 2}}\nbudgets: [3]\n")
    assert main(["robot", "run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tart: error: {path}: line 4: budgets: Value error, budget 3 is under 5 "
                   "(the initial touches of all five objects)"]
    assert not (tmp_path / "out").exists()
    path.write_text("kind: robot-run\nname: x\nlayouts: {random: {trials: 2}}\n"
                    "strategies: [variance, greedy]\n")
    with pytest.raises(ProtocolError, match=r"line 4: strategies: .*unknown strategy 'greedy'"):
        load_robot_protocol(path)
