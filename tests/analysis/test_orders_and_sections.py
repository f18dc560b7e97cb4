"""Orders, colours and sections come from the records and the registry, not from lists.

A strategy or a model the analysis has never heard of appears in every table and
figure, in the place its records give it and with one colour throughout; the
supervised experiment's record is read through its schema in ``protocols``; a report
section is one registered function; figures drawn by two processes are the same files.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from matplotlib.colors import to_hex

from analysis.groups import PALETTE, PARTICIPANT_COLOURS
from analysis.load import load_records
from analysis.report import build_report, write_report
from analysis.report.items import SECTIONS, Plot, Table, section
from analysis.report.sections import load_sections
from analysis.synthetic import write_synthetic_records
from protocols import RecordError, TartError
from tart.cli import main

DEMO = Path(__file__).parent / "data" / "demo-small"
CLASSIFY = Path(__file__).parent / "data" / "classify" / "fig2_classify.tsv"


def items(report) -> dict[str, Table | Plot]:
    return {(type(i).__name__, i.name): i for s in report.sections for i in s.items}


@pytest.fixture(scope="module")
def zigzag(tmp_path_factory) -> Path:
    """Synthetic records of a strategy no module names, listed between two the paper has."""
    root = tmp_path_factory.mktemp("zigzag") / "data"
    write_synthetic_records(root, participants=2, strategies=("variance", "zigzag", "yoto"),
                            rounds=4, seeds=1, n_fabrics=4, seed=5)
    return root


def test_a_new_strategy_takes_its_place_in_every_table(zigzag):
    report = build_report(zigzag)
    found = items(report)
    want = ["Humans", "Variance", "zigzag", "YOTO"]  # the sidecars' order; shown as written
    assert list(found["Table", "table2_accuracy"].display.columns) == want
    assert list(found["Table", "table1_configurations"].display.columns) == want[1:]
    for name in ("accuracy_groups", "most_touched", "touches_distribution"):
        assert list(found["Table", name].display["Group"]) == want, name
    assert list(found["Table", "fabric_accuracy"].display.columns) == want
    assert list(found["Table", "stats_mcnemar"].display["Strategy"]) == want[1:]
    learning = found["Table", "learning_curves"].data
    assert list(dict.fromkeys(learning["group"])) == ["variance", "zigzag", "yoto"]
    # YOTO is left out of the Jensen–Shannon comparison (the paper's rule), zigzag is not
    assert list(found["Table", "js_strategy_strategy"].display.columns) == ["Variance",
                                                                           "zigzag"]
    assert ("Table", "confusion_zigzag") in found


def test_a_new_strategy_keeps_one_colour_in_every_figure(zigzag):
    found = items(build_report(zigzag))
    # by place in the order: humans grey, then the palette in turn
    expected = {"Humans": PARTICIPANT_COLOURS["humans"], "Variance": PALETTE[0],
                "zigzag": PALETTE[1], "YOTO": PALETTE[2]}
    acc = found["Plot", "accuracy"].draw()
    bars = acc.axes[0].patches
    assert [to_hex(b.get_facecolor()) for b in bars] == list(expected.values())
    curves = found["Plot", "learning_curves_default"].draw()
    lines = {line.get_label(): to_hex(line.get_color()) for line in curves.axes[0].lines}
    assert lines == {k: v for k, v in expected.items() if k != "Humans"}
    dist = found["Plot", "touches_distribution"].draw()
    legend = dist.axes[0].get_legend_handles_labels()
    shades = {label: to_hex(handle.patches[0].get_facecolor())
              for handle, label in zip(*legend, strict=True)}
    assert shades == expected


def test_order_from_the_protocol_file_beside_a_moved_folder(tmp_path):
    demo = tmp_path / "demo"
    shutil.copytree(DEMO, demo)
    for sidecar in (demo / "data" / "robot").rglob("*_beh.json"):  # recorded elsewhere
        meta = json.loads(sidecar.read_text(encoding="utf-8"))
        meta["Provenance"]["protocol"] = str(tmp_path / "gone" / "robot-demo.yaml")
        sidecar.write_text(json.dumps(meta), encoding="utf-8")
    # robot-demo.yaml lists [variance, random, yoto]
    assert load_records(demo / "data").strategies == ("variance", "random", "yoto")
    (demo / "robot-demo.yaml").unlink()
    # no order anywhere: as first met, the run folders in name order
    assert load_records(demo / "data").strategies == ("random", "variance", "yoto")


def test_a_malformed_strategy_order_is_refused_naming_the_sidecar(tmp_path):
    data = tmp_path / "data"
    shutil.copytree(DEMO / "data", data)
    sidecar = next((data / "robot").rglob("run-yotomsim01s7_task-fabric4afc_beh.json"))
    meta = json.loads(sidecar.read_text(encoding="utf-8"))
    meta["Provenance"]["strategies"] = "variance, yoto"
    sidecar.write_text(json.dumps(meta), encoding="utf-8")
    with pytest.raises(RecordError, match=r"run-yotomsim01s7_task-fabric4afc_beh.json: "
                                          r"'strategies' must be a list"):
        load_records(data)


def test_classify_record_is_read_through_its_protocols_schema(tmp_path, capsys):
    data = tmp_path / "data"
    target = data / "derivatives" / "tart-robot" / "classify" / "fig2_classify.tsv"
    target.parent.mkdir(parents=True)
    lines = CLASSIFY.read_text(encoding="utf-8").splitlines()
    lines[2] = lines[2].replace("0.375", "1.5")  # an accuracy of 150 %, data row 2
    target.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp_path / "report"
    assert main(["analyze", str(data), "--out", str(out), "--no-figures"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"tart: error: {target}: row 3: column 'accuracy': '1.5' is not a finite "
                   "number in [0, 1]"]
    assert not out.exists()


def test_a_new_model_is_drawn_in_the_records_order(tmp_path):
    data = tmp_path / "data"
    (data / "derivatives" / "tart-robot" / "classify").mkdir(parents=True)
    shutil.copy(CLASSIFY, data / "derivatives" / "tart-robot" / "classify")
    found = items(build_report(data))
    final = found["Table", "classify_final"].data
    assert sorted(final["model"]) == ["inception-s", "toy-net"]  # a model no list names
    # toy-net, val at step 20: runs 0.5 and 0.625 -> mean 0.5625
    assert final.set_index("model").loc["toy-net", "val_mean"] == 0.5625
    fig = found["Plot", "classify_curves"].draw()
    lines = [(line.get_label(), to_hex(line.get_color())) for line in fig.axes[0].lines]
    # the figure's order and colours: as the record first names the models
    assert lines == [("toy-net", PALETTE[0]), ("inception-s", PALETTE[1])]


def test_sections_register_themselves_in_order():
    titles = [s.title for s in load_sections()]
    assert titles == ["Accuracy", "Touches", "Dwell distributions and Jensen–Shannon distances",
                      "Most-touched object", "Confusion over fabrics", "Press forces",
                      "Learning curves", "Entropy over rounds (the paper's Fig. 4)",
                      "Supervised classification (the paper's Fig. 2)",
                      "Statistics"]


def test_a_new_section_is_one_registered_function(small_records):
    @section(85, "Trials per agent")
    def trials_per_agent(ctx):
        counts = ctx.comparison.groupby("unit").size().rename("trials").reset_index()
        yield Table("trials_per_agent", "Trials per agent", "Trials in the comparison set.",
                    counts, counts)

    try:
        report = build_report(small_records)
    finally:
        SECTIONS.pop("Trials per agent")
    titles = [s.title for s in report.sections]
    assert titles.index("Trials per agent") == titles.index("Statistics") - 1
    table = next(i for s in report.sections for i in s.items if i.name == "trials_per_agent")
    # small_records: 3 participants × 16 design trials each
    assert table.data.set_index("unit").loc["01", "trials"] == 16


@pytest.mark.slow
def test_figures_are_the_same_files_whichever_process_draws_them(small_records, tmp_path):
    report = build_report(small_records)
    one, two = tmp_path / "one", tmp_path / "two"
    write_report(report, one, workers=1)
    write_report(report, two, workers=2)
    files = sorted(p.relative_to(one) for p in (one / "figures").iterdir())
    assert len(files) >= 10
    assert [f for f in files if (one / f).read_bytes() != (two / f).read_bytes()] == []
    assert (one / "report.html").read_bytes() == (two / "report.html").read_bytes()


def test_a_failing_figure_worker_stops_the_report(small_records, tmp_path):
    report = build_report(small_records)

    def broken():
        raise ValueError("no such colour")

    plots = [i for s in report.sections for i in s.items if isinstance(i, Plot)]
    plots[-1].draw = broken  # drawn by whichever process takes it
    with pytest.raises((ValueError, RuntimeError), match="no such colour"):
        write_report(report, tmp_path / "r", workers=2)
    assert not (tmp_path / "r").exists()


def test_unknown_simulated_rule_is_one_clear_error(tmp_path):
    with pytest.raises(TartError, match="simulated 'some' is not one of include, exclude, "
                                        "only"):
        load_records(DEMO / "data", simulated="some")
