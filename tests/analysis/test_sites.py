"""Several data folders in one analysis: the pooled numbers are each folder's own, put together.

Two synthetic sites whose participants share labels (01, 02, 03 at both): the
pooled report must hold seven people, not four, and every number it shows per
participant, per site or pooled must follow from the sites analysed alone. The
expected pooled values are computed here from the record files themselves (pandas on
the TSVs), not through the analysis.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.load import data_sites, load_records
from analysis.report import Table, build_report
from analysis.report.page import _write_table
from analysis.synthetic import write_synthetic_records
from protocols import TartError
from tart.cli import main

from .conftest import DATA
from .latex_tools import NO_PDFLATEX, PDFLATEX, compile_tables


@pytest.fixture(scope="module")
def two_sites(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("sites")
    write_synthetic_records(root / "lab-north", participants=3, seeds=0, n_fabrics=4, seed=5)
    write_synthetic_records(root / "lab-south", participants=4, seeds=0, n_fabrics=4, seed=6)
    return {"N": root / "lab-north", "S": root / "lab-south"}


def tables(report) -> dict[str, Table]:
    return {i.name: i for s in report.sections for i in s.items if isinstance(i, Table)}


def raw_trials(folder: Path) -> pd.DataFrame:
    """Every trials row under ``folder``, read as plain TSV (no analysis code)."""
    return pd.concat([pd.read_csv(p, sep="\t", dtype={"agent": str, "matched_to": str})
                      for p in sorted(folder.rglob("*_beh.tsv"))], ignore_index=True)


def same_layouts(two_sites) -> set[int]:
    """The design trials both sites ran with the same fabrics in the same places."""
    cols = ["reference", "comparison_1", "comparison_2", "comparison_3", "comparison_4",
            "match_position"]
    own = {site: raw_trials(folder).query("agent_kind == 'human'").drop_duplicates(
        "design_trial").set_index("design_trial")[cols] for site, folder in two_sites.items()}
    return {t for t in own["N"].index if own["N"].loc[t].tolist() == own["S"].loc[t].tolist()}


@pytest.fixture(scope="module")
def reports(two_sites):
    return ({site: tables(build_report(folder)) for site, folder in two_sites.items()},
            tables(build_report(two_sites)))


def test_participants_with_one_label_at_two_sites_are_two_people(reports):
    _, pooled = reports
    people = pooled["accuracy_participants"].data
    assert sorted(people["participant"]) == ["N/01", "N/02", "N/03", "S/01", "S/02", "S/03",
                                             "S/04"]
    assert people.set_index("participant")["site"].to_dict() == {
        "N/01": "N", "N/02": "N", "N/03": "N", "S/01": "S", "S/02": "S", "S/03": "S",
        "S/04": "S"}
    groups = pooled["accuracy_groups"].data.set_index("group")
    assert groups.loc["humans", "n_units"] == 7
    # a strategy matched to every participant of both sites: one agent per participant
    assert groups.loc["variance", "n_units"] == 7


def test_per_participant_rows_are_each_sites_own(reports):
    alone, pooled = reports
    people = pooled["accuracy_participants"].data.set_index("participant")
    for site, own in alone.items():
        mine = own["accuracy_participants"].data.set_index("participant")
        mine.index = site + "/" + mine.index
        cols = ["n_trials", "n_correct", "accuracy", "ci_low", "ci_high", "p_val",
                "mean_touches"]
        pd.testing.assert_frame_equal(people.loc[mine.index, cols], mine[cols])


def test_pooled_accuracy_follows_from_the_record_files(two_sites, reports):
    _, pooled = reports
    raw = pd.concat([raw_trials(f).assign(site=s) for s, f in two_sites.items()])
    groups = pooled["accuracy_groups"].data.set_index("group")
    humans = raw[raw["agent_kind"] == "human"]
    per_person = humans.groupby(["site", "agent"])["correct"].mean()
    assert groups.loc["humans", "n_trials"] == len(humans)
    assert groups.loc["humans", "n_correct"] == humans["correct"].sum()
    assert groups.loc["humans", "mean"] == pytest.approx(per_person.mean(), abs=1e-12)
    assert groups.loc["humans", "sd"] == pytest.approx(per_person.std(ddof=1), abs=1e-12)
    robots = raw[(raw["agent_kind"] == "robot") & (raw["strategy"] == "entropy")]
    per_unit = robots.groupby(["site", "agent", "matched_to"])["correct"].mean()
    assert groups.loc["entropy", "n_units"] == len(per_unit) == 7
    assert groups.loc["entropy", "mean"] == pytest.approx(per_unit.mean(), abs=1e-12)


def test_the_by_site_table_is_each_sites_own_table(reports):
    alone, pooled = reports
    by_site = pooled["accuracy_sites"].data
    assert list(dict.fromkeys(by_site["site"])) == ["N", "S"]  # the order given
    cols = ["group", "n_units", "n_trials", "n_correct", "mean", "sd", "pooled"]
    for site, own in alone.items():
        mine = by_site[by_site["site"] == site][cols].reset_index(drop=True)
        pd.testing.assert_frame_equal(mine, own["accuracy_groups"].data[cols])
    overview = pooled["sites"].data.set_index("site")
    assert overview.loc["N", "humans"] == 3 and overview.loc["S", "humans"] == 4
    assert overview.loc["N", "human_trials"] == 3 * 16


def test_distances_within_a_site_are_that_sites_own(two_sites, reports):
    alone, pooled = reports
    inter = pooled["js_inter_participant"].data
    for site, own in alone.items():
        mine = own["js_inter_participant"].data.copy()
        mine["row"] = site + "/" + mine["row"]
        mine["col"] = site + "/" + mine["col"]
        got = inter[inter["row"].str.startswith(site + "/")
                    & inter["col"].str.startswith(site + "/")].reset_index(drop=True)
        pd.testing.assert_frame_equal(got, mine.reset_index(drop=True))
    between = pooled["js_inter_participant_sites"].data.set_index(["row", "col"])
    own_n = alone["N"]["js_inter_participant"].data
    once = own_n[own_n["row"] < own_n["col"]]
    assert between.loc[("N", "N"), "n_pairs"] == len(once) == 3
    assert between.loc[("N", "N"), "mean"] == pytest.approx(once["mean"].mean(), abs=1e-12)
    across = inter[inter["row"].str.startswith("N/") & inter["col"].str.startswith("S/")]
    assert between.loc[("N", "S"), "n_pairs"] == len(across) == 12
    # two sites' participants are paired on the layouts both sites ran, not on the ids
    assert (across["n_pairs"] == len(same_layouts(two_sites))).all()
    assert between.loc[("S", "N"), "mean"] == pytest.approx(across["mean"].mean(), abs=1e-12)


def test_paired_tests_pair_each_robot_with_its_own_sites_participant(reports):
    alone, pooled = reports
    paired = pooled["stats_paired"].data.set_index(["versus", "group"])
    for strategy in ("variance", "random"):
        n = [own["stats_paired"].data.set_index(["versus", "group"]).loc[
            ("humans", strategy), "n"] for own in alone.values()]
        assert paired.loc[("humans", strategy), "n"] == sum(n) == 7
    mc = pooled["stats_mcnemar"].data.set_index(["versus", "group"])
    own = [o["stats_mcnemar"].data.set_index(["versus", "group"]).loc[("humans", "yoto")]
           for o in alone.values()]
    for col in ("n_pairs", "both_correct", "human_only", "robot_only", "both_wrong"):
        assert mc.loc[("humans", "yoto"), col] == sum(o[col] for o in own)


def test_a_folder_in_the_old_layout_pools_with_one_in_the_bids_layout(two_sites, tmp_path):
    old = tmp_path / "demo"
    shutil.copytree(DATA / "demo-small" / "data", old)
    assert (old / "robot").is_dir()  # robot/<run>/run-<run>_... (before BIDS)
    assert (two_sites["N"] / "derivatives" / "tart-robot").is_dir()
    pooled = load_records({"old": old, "bids": two_sites["N"]})
    alone = {"old": load_records(old), "bids": load_records(two_sites["N"])}
    for site, records in alone.items():
        mine = pooled.trials[pooled.trials["site"] == site]
        assert len(mine) == len(records.trials)
        assert sorted(mine["agent"]) == sorted(site + "/" + records.trials["agent"])
        assert (pooled.touches["site"] == site).sum() == len(records.touches)
        assert (pooled.rounds["site"] == site).sum() == len(records.rounds)


def test_two_sites_replaying_one_robot_trajectory_count_it_once(tmp_path):
    # two copies of one demo: the robot runs of the second replay the first's (same seeds,
    # matched to participants of the same labels), so they are one sample, not two
    for name in ("one", "two"):
        shutil.copytree(DATA / "demo-small" / "data", tmp_path / name)
    alone = load_records(tmp_path / "one")
    pooled = load_records([tmp_path / "one", tmp_path / "two"])
    robot = pooled.trials[pooled.trials["agent_kind"] == "robot"]
    assert len(robot) == int((alone.trials["agent_kind"] == "robot").sum())
    assert set(robot["site"]) == {"one"}
    assert any("two sites' runs with the same seed" in note for note in pooled.notes)


def test_tart_analyze_of_two_folders_shows_every_participants_site(two_sites, tmp_path,
                                                                    capsys):
    out = tmp_path / "report"
    assert main(["analyze", f"N={two_sites['N']}", str(two_sites["S"]), "--out", str(out),
                 "--no-figures"]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "Sites — the data folders pooled in this report" in html
    assert "Accuracy per site and group" in html
    sites = pd.read_csv(out / "tables" / "sites.csv")
    assert sites["site"].tolist() == ["N", "lab-south"]  # a plain path: its folder's name
    people = pd.read_csv(out / "tables" / "accuracy_participants.csv", dtype=str)
    assert people["site"].notna().all() and len(people) == 7
    assert all(p.startswith(s + "/") for p, s in zip(people["participant"], people["site"],
                                                    strict=True))
    for participant in people["participant"]:
        assert f"<td>{participant}</td>" in html
    assert "Sites (2, pooled" in html


@pytest.mark.skipif(PDFLATEX is None, reason=NO_PDFLATEX)
def test_the_sites_latex_tables_compile(reports, tmp_path):
    # as every other table of a report does (tests/analysis/test_latex_tables.py)
    _, pooled = reports
    (tmp_path / "t").mkdir()
    mine = ["sites", "accuracy_sites", "js_inter_participant_sites"]
    for name in mine:
        _write_table(tmp_path / "t", pooled[name])
    errors, pages, _ = compile_tables([tmp_path / "t" / f"{n}.tex" for n in mine],
                                      tmp_path / "latex")
    assert errors == {} and pages == 3


@pytest.mark.parametrize("args, message", [
    (["A={n}", "A={s}"], "site 'A' is also"),
    (["{n}", "{n}"], "is also"),
    (["A={n}", "B={n}/derivatives"], "overlaps"),
    (["bad label={n}", "{s}"], "not a label"),
    (["A={n}", "B={missing}"], "no such data folder"),
])
def test_bad_site_arguments_are_one_line_and_exit_2(two_sites, tmp_path, capsys, args,
                                                     message):
    given = [a.format(n=two_sites["N"], s=two_sites["S"], missing=tmp_path / "nowhere")
             for a in args]
    out = tmp_path / "report"
    assert main(["analyze", *given, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tart: error:") and message in err[0]
    assert not out.exists()


def test_one_folder_keeps_its_labels_and_shows_no_sites(two_sites):
    records = load_records(two_sites["N"])
    assert not records.multi_site and set(records.trials["site"]) == {"lab-north"}
    assert "01" in set(records.trials["agent"])
    report = tables(build_report(two_sites["N"]))
    assert "sites" not in report and "site" not in report["accuracy_participants"].data
    with pytest.raises(TartError, match="not a label"):
        data_sites({"a/b": two_sites["N"]})


def test_many_participants_give_a_summary_table_and_the_whole_matrix_in_the_csv(tmp_path):
    root = tmp_path / "data"
    n = 33  # beyond LEGIBLE_AGENTS (30)
    write_synthetic_records(root, participants=n, strategies=(), seeds=0, n_fabrics=4,
                            seed=9)  # participants only: the matrix is theirs
    report = build_report(root)
    inter = tables(report)["js_inter_participant"]
    assert len(inter.data) == n * (n - 1)  # every ordered pair, as before
    assert len(inter.display) == n and "Mean" in inter.display.columns
    shown = inter.display.set_index("Participant")
    own = inter.data[inter.data["row"] == "07"]
    assert int(shown.loc["07", "Others"]) == n - 1
    assert float(shown.loc["07", "Mean"]) == pytest.approx(own["mean"].mean(), abs=5e-4)
    assert float(shown.loc["07", "Max"]) == pytest.approx(own["mean"].max(), abs=5e-4)
    plots = {i.name: i for s in report.sections for i in s.items if not isinstance(i, Table)}
    fig = plots["js_inter_participant"].draw()
    texts = [t for ax in fig.axes for t in ax.texts]
    assert texts == []  # no number written in a cell
    assert np.isfinite(fig.axes[0].images[0].get_array()).sum() == n * (n - 1)


def test_the_mixed_model_of_several_sites_has_the_site_as_a_crossed_grouping(reports):
    alone, pooled = reports
    mixed = pooled["stats_mixed"].data
    assert (mixed["n_units"] == 7).all()  # participants of both sites, once each
    assert all(len(sd.split(";")) == 2 for sd in mixed["sd_shared"])  # layouts; sites
    assert "(1 | site)" in pooled["stats_mixed"].how
    for own in alone.values():
        assert all(len(sd.split(";")) == 1 for sd in own["stats_mixed"].data["sd_shared"])


def test_a_design_trial_is_one_layout_across_sites_only_when_its_fabrics_are_the_same(
        two_sites, tmp_path):
    from analysis.load import comparison_set
    from analysis.report.items import Context
    from analysis.report.sections.stats import _groupings

    def layouts(sites):
        records = load_records(sites)
        comp, conf = comparison_set(records.trials)
        ctx = Context(records=records, comparison=comp, configuration=conf,
                      classify=pd.DataFrame(), notes=[])
        data, shared = _groupings(ctx, comp)
        assert shared == ("layout", "site")
        return data

    # the two synthetic sites drew their designs with different seeds: a design trial is
    # one layout where both drew the same fabrics in the same places, else one per site
    same = same_layouts(two_sites)
    assert 0 < len(same) < 16  # both cases occur in this fixture
    differ = layouts(two_sites)
    assert differ["layout"].nunique() == len(same) + 2 * (16 - len(same))
    north = set(differ.loc[differ["site"] == "N", "layout"])
    assert north == {str(t) if t in same else f"N/{t}" for t in range(1, 17)}
    # one design run at both sites (a copy of the north site as a second site)
    shutil.copytree(two_sites["N"], tmp_path / "copy")
    same = layouts({"N": two_sites["N"], "C": tmp_path / "copy"})
    assert same["layout"].nunique() == 16
