"""ELAN files with every tier type: times as ELAN shows them, numbered trial tiers, refused tiers.

Two hand-written EAF 3.0 fixtures (``fixtures/coding/``), laid out as ELAN
writes them (pympi-ling's ``test/sample_3.0.eaf`` shows the same structures):

- ``elan_subdivisions.eaf``: a top-level tier ``trials`` whose annotation
  values are trial numbers; a *Time Subdivision* child ``touch`` whose inner
  time slots carry no ``TIME_VALUE``; a *Symbolic Subdivision* child
  ``touch-sym`` listed out of chain order.
- ``elan_included.eaf``: a top-level ``trial`` tier, an *Included In* child
  ``contact`` and a *Symbolic Association* ``object`` on it naming the
  object, and a top-level ``notes`` tier that is not read.

The times ELAN gives unaligned slots follow ELAN's ``TimeProposer`` (a run of
unaligned slots between two known ones at ``b`` and ``e`` gets
``b + k * ((e - b) // count)``, integer milliseconds) and a symbolic
subdivision divides its parent evenly (``b + int(k * d / n)``). The session
has trial 1 at session 10-20 s and trial 2 at 30-40 s; the markers put them
in the video. Each expected value is worked out by hand above its test.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from study.coding import CodingError, import_video_coding, load_mapping, read_elan
from tests.study.test_coding_import import make_session, video_rows

FIXTURES = Path(__file__).parent / "fixtures" / "coding"


@pytest.fixture
def session(tmp_path):
    return make_session(tmp_path)


def mapping(tmp: Path, extra: str):
    path = tmp / "elan.yaml"
    path.write_text("kind: video-coding\nobjects: {ref: 0, c1: 1, c2: 2, c3: 3, c4: 4}\n"
                    "ignore: [lift]\n" + extra)
    return load_mapping(path)


# elan_subdivisions.eaf, tier by tier (milliseconds):
# trials (top-level): a1 15000-25000 value "2", a2 35000-45000 value "1" (numbered: the coder
#   wrote each trial's number; trial 2 happens to be coded first in this video).
# touch (Time Subdivision of a1): slots ts1=15000, ts2 -, ts3 -, ts4=21001, ts5 -, ts6=25000.
#   ts2, ts3 lie between 15000 and 21001: count = 3, step = (21001-15000)//3 = 2000
#     -> ts2 = 17000, ts3 = 19000
#   ts5 lies between 21001 and 25000: count = 2, step = 3999//2 = 1999 -> ts5 = 23000
#   ref 15000-17000, c1 17000-19000, lift 19000-21001, c2 21001-23000, lift 23000-25000
# touch-sym (Symbolic Subdivision of a2, chain a8 -> a9 -> a10): n = 3, d = 10000
#   c3 35000 + int(0) .. 35000 + int(10000/3) = 35000-38333
#   lift 38333-41666, ref 41666 .. 35000 + int(30000/3) = 41666-45000
# Trial 2 = a1 (15-25 s): ref onset 0.0 dur 2.0; c1 2.0, 2.0; c2 21.001-15 = 6.001, 1.999
# Trial 1 = a2 (35-45 s): c3 onset 0.0 dur 3.333; ref 41.666-35 = 6.666, 45-41.666 = 3.334
SUBDIVISIONS = [(1, 0.0, 3.333, 3), (1, 6.666, 3.334, 0),
                (2, 0.0, 2.0, 0), (2, 2.0, 2.0, 1), (2, 6.001, 1.999, 2)]


def test_elan_reader_gives_the_times_elan_shows():
    events, faults = read_elan(FIXTURES / "elan_subdivisions.eaf")
    assert faults == []
    spans = [(e.tier, e.code, e.start, e.stop) for e in events]
    assert spans == [
        ("trials", "2", 15.0, 25.0), ("trials", "1", 35.0, 45.0),
        ("touch", "ref", 15.0, 17.0), ("touch", "c1", 17.0, 19.0),
        ("touch", "lift", 19.0, 21.001), ("touch", "c2", 21.001, 23.0),
        ("touch", "lift", 23.0, 25.0),
        ("touch-sym", "c3", 35.0, 38.333), ("touch-sym", "lift", 38.333, 41.666),
        ("touch-sym", "ref", 41.666, 45.0)]


def test_elan_time_and_symbolic_subdivisions_with_a_numbered_trial_tier(session):
    tmp, data, paths = session
    src = Path(shutil.copy(FIXTURES / "elan_subdivisions.eaf", tmp))
    result = import_video_coding(src, data, "01", "01",
                                 mapping(tmp, "trial: {tier: trials, numbered: true}\n"))
    assert result.format == "elan" and result.trials_from == "markers"
    assert video_rows(paths) == SUBDIVISIONS


# elan_included.eaf: trial a1 15000-25000, a2 35000-45000 (the n-th annotation is trial n);
# contact (Included In trial): 16000-17500, 18000-20000, 36000-39000;
# object (Symbolic Association of contact): ref, c2, c4 -> the times of their contact.
# trial 1 (15-25 s): ref onset 1.0 dur 1.5; c2 onset 3.0 dur 2.0
# trial 2 (35-45 s): c4 onset 1.0 dur 3.0
def test_elan_included_in_and_symbolic_association(session):
    tmp, data, paths = session
    src = Path(shutil.copy(FIXTURES / "elan_included.eaf", tmp))
    import_video_coding(src, data, "01", "01",
                        mapping(tmp, "trial: {tier: trial}\ntiers: [object]\n"))
    assert video_rows(paths) == [(1, 1.0, 1.5, 0), (1, 3.0, 2.0, 2), (2, 1.0, 3.0, 4)]


def test_numbered_trial_markers_that_name_no_trial_of_the_record(session):
    tmp, data, _ = session
    src = tmp / "renumbered.eaf"
    text = (FIXTURES / "elan_subdivisions.eaf").read_text()
    src.write_text(text.replace("<ANNOTATION_VALUE>1</ANNOTATION_VALUE>",
                                "<ANNOTATION_VALUE>3</ANNOTATION_VALUE>"))
    with pytest.raises(CodingError) as error:
        import_video_coding(src, data, "01", "01",
                            mapping(tmp, "trial: {tier: trials, numbered: true}\n"))
    lines = str(error.value).splitlines()
    assert f"{src}: tier 'trials' at 35.000 s: trial marker of trial 3, which" in lines[0]
    assert "does not have (trials 1-2)" in lines[0]
    assert lines[1].startswith(f"{src}: no trial marker of trial(s) 1 (1 of 2 trials in ")


def test_a_tier_elan_cannot_time_is_refused_in_one_line_naming_it(tmp_path):
    # the included-in annotation a5 loses its begin time: ELAN finds no parent for it, so its
    # association 'object' has no time either
    src = tmp_path / "unaligned.eaf"
    text = (FIXTURES / "elan_included.eaf").read_text()
    src.write_text(text.replace('TIME_SLOT_ID="ts8" TIME_VALUE="36000"', 'TIME_SLOT_ID="ts8"'))
    events, faults = read_elan(src, ["object"])
    assert events == []
    assert faults == [
        f"{src}: tier 'object' refused: its parent tier 'contact' cannot be timed: annotation a5 "
        "('contact') of an Included In tier begins at a time slot without a time, so ELAN finds "
        "no parent for it; align it in ELAN (or leave the tier out with 'tiers:' in the mapping "
        "file)"]


def test_an_unaligned_top_level_annotation_refuses_its_tier(tmp_path):
    src = tmp_path / "toplevel.eaf"
    text = (FIXTURES / "elan_subdivisions.eaf").read_text()
    src.write_text(text.replace('TIME_SLOT_ID="ts7" TIME_VALUE="35000"', 'TIME_SLOT_ID="ts7"'))
    _, faults = read_elan(src, ["trials"])
    assert faults == [f"{src}: tier 'trials' refused: annotation a2 ('1') of a top-level tier "
                      "has a time slot without a time, which ELAN cannot show either; align it "
                      "in ELAN (or leave the tier out with 'tiers:' in the mapping file)"]


def test_a_subdivision_slot_without_a_bound_is_refused(tmp_path):
    # the last child of the subdivision ends on an unaligned slot that is not its parent's end:
    # no known slot after it, so ELAN proposes no time
    src = tmp_path / "nobound.eaf"
    text = (FIXTURES / "elan_subdivisions.eaf").read_text()
    text = text.replace('<TIME_SLOT TIME_SLOT_ID="ts8" TIME_VALUE="45000"/>',
                        '<TIME_SLOT TIME_SLOT_ID="ts8" TIME_VALUE="45000"/>\n'
                        '        <TIME_SLOT TIME_SLOT_ID="ts9"/>')
    src.write_text(text.replace('TIME_SLOT_REF1="ts5" TIME_SLOT_REF2="ts6"',
                                'TIME_SLOT_REF1="ts5" TIME_SLOT_REF2="ts9"'))
    _, faults = read_elan(src, ["touch"])
    assert faults == [f"{src}: tier 'touch' refused: time slot ts5 has no time and no aligned "
                      "slot after it within its parent annotation, so ELAN cannot place it "
                      "either; align it in ELAN (or leave the tier out with 'tiers:' in the "
                      "mapping file)"]


def test_a_broken_symbolic_subdivision_chain_is_refused(tmp_path):
    # a9 loses its PREVIOUS_ANNOTATION: the subdivision of a2 has two first annotations
    src = tmp_path / "chain.eaf"
    text = (FIXTURES / "elan_subdivisions.eaf").read_text()
    src.write_text(text.replace('ANNOTATION_REF="a2" PREVIOUS_ANNOTATION="a8"',
                                'ANNOTATION_REF="a2"'))
    _, faults = read_elan(src, ["touch-sym"])
    assert faults == [f"{src}: tier 'touch-sym' refused: the subdivision of a2 has 2 first "
                      "annotations (no PREVIOUS_ANNOTATION); it needs one (or leave the tier out "
                      "with 'tiers:' in the mapping file)"]
