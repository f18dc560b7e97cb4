"""The loader's derived columns and rules, and the synthetic record generator."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from analysis.load import comparison_set, load_records, sweep_set
from analysis.synthetic import write_synthetic_records
from protocols import TartError, find_records, read_table


def test_synthetic_records_are_valid_and_reproducible(tmp_path):
    a = write_synthetic_records(tmp_path / "a", participants=2, rounds=3, seeds=1, seed=5)
    b = write_synthetic_records(tmp_path / "b", participants=2, rounds=3, seeds=1, seed=5)
    assert [p.relative_to(tmp_path / "a") for p in a] == [p.relative_to(tmp_path / "b")
                                                          for p in b]
    for pa, pb in zip(a, b, strict=True):
        assert pa.read_bytes() == pb.read_bytes()
        read_table(pa)  # every file passes the contract's validation
    found = find_records(tmp_path / "a")
    assert len(found["trials"]) == 2 + 4 + 4 and len(found["rounds"]) == 8
    trials = read_table(found["trials"][0])
    assert len(trials) == 32 and sorted(trials["design_trial"]) == list(range(1, 33))


def test_matched_budget_follows_the_human_and_yoto_stays_at_five(tmp_path):
    write_synthetic_records(tmp_path, participants=2, seeds=0)
    records = load_records(tmp_path)
    t = records.trials
    human = t[t["agent_kind"] == "human"].set_index(["agent", "design_trial"])["n_touches"]
    for strategy in ("variance", "yoto"):
        robot = t[t["group"] == strategy].set_index(["matched_to", "design_trial"])["n_touches"]
        expected = human.to_numpy() if strategy == "variance" else 5
        assert (robot.reindex(human.index).to_numpy() == expected).all()
    r = records.rounds.merge(t[["agent", "trial", "n_touches"]], on=["agent", "trial"],
                             suffixes=("", "_trial"))
    assert (r["round"] <= r["n_touches_trial"] - 5).all()


def test_configuration_from_sidecar_and_provenance(tmp_path, small_records):
    records = load_records(small_records)
    robot = records.trials[records.trials["agent_kind"] == "robot"]
    assert set(robot["configuration"]) == {"DA", "noDA"}
    assert records.trials.loc[records.trials["agent_kind"] == "human",
                              "configuration"].isna().all()
    comp, conf = comparison_set(records.trials)
    assert conf == "DA"  # the matched runs' configuration
    assert comp.loc[comp["agent_kind"] == "robot", "matched_to"].notna().all()
    assert sweep_set(records.trials)["matched_to"].isna().all()
    with pytest.raises(TartError, match="not in the records"):
        comparison_set(records.trials, "DR05")

    # a sidecar that names its configuration inside Provenance counts too; none -> "default"
    root = tmp_path / "d"
    paths = write_synthetic_records(root, participants=1, seeds=0, strategies=("random",))
    beh = next(p for p in paths if p.name.endswith("_beh.tsv") and "derivatives" in p.parts)
    side = beh.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta.pop("configuration")
    side.write_text(json.dumps(meta))
    assert set(load_records(root).trials["configuration"].dropna()) == {"default"}
    meta["Provenance"]["configuration"] = "DR05"
    side.write_text(json.dumps(meta))
    assert set(load_records(root).trials["configuration"].dropna()) == {"DR05"}


def test_units(small_records):
    t = load_records(small_records).trials
    human = t[t["agent_kind"] == "human"]
    assert (human["unit"] == human["agent"]).all()
    matched = t[t["matched_to"].notna()]
    assert (matched["unit"] == matched["agent"] + ":" + matched["matched_to"]).all()
    assert matched.groupby("group")["unit"].nunique().eq(3).all()
    assert pd.api.types.is_string_dtype(t["group"])
