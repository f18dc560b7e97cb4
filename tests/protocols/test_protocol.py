"""Protocol YAML files load into validated objects with located errors."""

from __future__ import annotations

import pytest

from protocols import ProtocolError, load_protocol, packaged_protocol


def test_paper_protocol_describes_the_paper_design():
    protocol = load_protocol(packaged_protocol("paper-human-study"))
    # The paper (section IV-C): 10 participants, 8 fabrics, each the reference
    # four times with its match once in each position; two-point test at 2 mm.
    assert protocol.participants == 10
    assert len(protocol.fabrics.ids) == 8
    assert protocol.design.repeats_per_reference == 4
    assert protocol.session.screening.threshold_mm == 2.0
    assert protocol.session.feedback is False


def write(tmp_path, text):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    return path


def test_wrong_value_names_line_and_field(tmp_path):
    path = write(tmp_path, "kind: human-study\nname: x\nfabrics:\n  ids: [A, B, C, D]\n"
                           "design:\n  repeats_per_reference: -4\n")
    with pytest.raises(ProtocolError) as err:
        load_protocol(path)
    assert str(err.value) == (f"{path}: line 6: design.repeats_per_reference: "
                              "Input should be greater than 0")


def test_unknown_key_is_an_error(tmp_path):
    path = write(tmp_path, "kind: human-study\nname: x\nfabrics: {ids: [A, B, C, D]}\n"
                           "particpants: 3\n")
    with pytest.raises(ProtocolError, match=r"line 4: particpants: unknown key"):
        load_protocol(path)


def test_bad_fabric_id_is_an_error(tmp_path):
    path = write(tmp_path, "kind: human-study\nname: x\nfabrics:\n  ids: [A, B-2, C, D]\n")
    with pytest.raises(ProtocolError, match=r"line 4: fabrics.ids: Value error, fabric id 'B-2'"):
        load_protocol(path)


def test_unknown_kind_and_bad_yaml(tmp_path):
    with pytest.raises(ProtocolError, match=r"kind 'robot-dance' is not one of"):
        load_protocol(write(tmp_path, "kind: robot-dance\n"))
    with pytest.raises(ProtocolError, match=r"line 2: not valid YAML"):
        load_protocol(write(tmp_path, "kind: human-study\n  name: [\n"))
    with pytest.raises(ProtocolError, match="no such protocol file"):
        load_protocol(tmp_path / "missing.yaml")
