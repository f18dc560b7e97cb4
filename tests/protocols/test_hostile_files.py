"""Hostile protocol YAML, JSON sidecars and event logs: each refused in one line, exit 2,
nothing written, in bounded memory and time (the bombs run in a capped child process,
:func:`tests.hostile.run_bounded`).

The YAML bombs are valid YAML that ``yaml.safe_load`` accepts: anchors of ten aliases of
the anchor before ("billion laughs", 10^9 nodes from 400 bytes), a list nested 5,000
deep, an alias inside itself, and a file over the size limit.
"""

from __future__ import annotations

import pytest

from protocols import EventLog, RecordError, read_event_log, read_sidecar, write_table
from protocols.records import DESIGN, DesignRow
from protocols.safe_yaml import MAX_YAML_BYTES, load_yaml
from tart.cli import main
from tests.hostile import billion_laughs_yaml, run_bounded, tree_digest

ROBOT_HEAD = "kind: robot-run\nname: hostile\n"
HUMAN_HEAD = "kind: human-study\nname: hostile\nfabrics: {ids: [F1, F2, F3, F4]}\n"

BOMBS = {
    # name -> (protocol text, what the one line must say)
    "billion-laughs": (ROBOT_HEAD + billion_laughs_yaml() + "strategies: *a9\n",
                       "its aliases expand to more than 100000 nodes (a 'billion laughs' "
                       "file?); refused unread"),
    "deep-nesting": (ROBOT_HEAD + "strategies: " + "[" * 5000 + "]" * 5000 + "\n",
                     "collections nested more than 100 deep; refused unread"),
    "alias-in-itself": (ROBOT_HEAD + "strategies: &s [variance, *s]\n",
                        "an alias refers to a collection that contains it; refused unread"),
}


@pytest.mark.parametrize("name", sorted(BOMBS))
def test_a_robot_protocol_bomb_is_refused_in_one_line(tmp_path, name):
    text, message = BOMBS[name]
    (tmp_path / "p.yaml").write_text(text, encoding="utf-8")
    before = tree_digest(tmp_path)
    status, lines = run_bounded(["robot", "run", "p.yaml", "--out", "out", "--no-progress"],
                                tmp_path)
    assert status == 2, lines
    assert len(lines) == 1, lines
    assert lines[0].startswith("tart: error: p.yaml: line ")
    assert lines[0].endswith(message)
    assert tree_digest(tmp_path) == before  # no --out folder, nothing else written


def test_a_human_study_protocol_bomb_is_refused_before_a_design_is_written(tmp_path):
    (tmp_path / "study.yaml").write_text(HUMAN_HEAD + billion_laughs_yaml()
                                         + "description: *a9\n", encoding="utf-8")
    status, lines = run_bounded(["design", "--protocol", "study.yaml", "--out", "out"], tmp_path)
    assert (status, len(lines)) == (2, 1), lines
    assert "its aliases expand to more than 100000 nodes" in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_protocol_over_the_size_limit_is_refused_unread(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text(ROBOT_HEAD + "# padding\n" * (MAX_YAML_BYTES // 10 + 1), encoding="utf-8")
    assert main(["robot", "run", str(path), "--out", str(tmp_path / "out")]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line == (f"tart: error: {path}: the file is {path.stat().st_size} bytes, over the "
                    f"{MAX_YAML_BYTES} a YAML file may be; refused unread")
    assert not (tmp_path / "out").exists()


def test_aliases_a_protocol_really_uses_still_load():
    """The limits count expanded nodes: a sweep that reuses a block by alias is fine."""
    text = "base: &m {dropout: 0.25, epochs: 10}\ncells: [{model: *m}, {model: *m}]\n"
    data = load_yaml(text)
    assert data["cells"][1]["model"] == {"dropout": 0.25, "epochs": 10}


def test_a_sidecar_nested_past_the_parser_is_one_line(tmp_path):
    table = write_table(tmp_path / "design.tsv", [DesignRow("01", 1, 1, "F1", "F1", "F2", "F3",
                                                            "F4", 1)], DESIGN)
    table.with_suffix(".json").write_text("[" * 100_000 + "]" * 100_000, encoding="utf-8")
    with pytest.raises(RecordError) as caught:
        read_sidecar(table)
    assert str(caught.value) == (f"{table.with_suffix('.json')}: not a valid JSON sidecar "
                                 "(nested too deeply)")


def test_a_sidecar_that_is_no_object_is_one_line(tmp_path):
    table = write_table(tmp_path / "design.tsv", [DesignRow("01", 1, 1, "F1", "F1", "F2", "F3",
                                                            "F4", 1)], DESIGN)
    table.with_suffix(".json").write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(RecordError, match=r"a JSON sidecar must be an object"):
        read_sidecar(table)


def test_an_event_log_line_nested_past_the_parser_is_located(tmp_path):
    path = tmp_path / "log.jsonl"
    with EventLog(path) as log:
        log.append({"event": "session_start"})
    with path.open("ab") as handle:
        handle.write(b"[" * 100_000 + b"]" * 100_000 + b"\n")
    before = path.read_bytes()
    with pytest.raises(RecordError) as caught:
        list(read_event_log(path))
    assert str(caught.value) == f"{path}: line 2: not a JSON event (nested too deeply)"
    assert path.read_bytes() == before
