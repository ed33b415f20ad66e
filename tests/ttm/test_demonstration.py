"""Demonstration files: the JSON format, bimacs ground truth, and clear errors for bad input."""

import json
import math

import pytest

from ttm.demonstration import (
    Demonstration, DemonstrationError, Segment, load_bimacs, load_demonstrations, save_demonstrations,
)

GOOD = {
    "format": "ttm-demonstration/1", "name": "take_0", "weight": 1.0,
    "tracks": {"left": [{"action": "hold", "object": "bowl", "start": 0.4, "end": 5.1}],
               "right": [{"action": "pour", "object": "cereals", "start": 1.0, "end": 4.2},
                         {"action": "idle", "start": 4.2, "end": 5.0}]},
}


def test_round_trip_and_action_names(tmp_path):
    d = Demonstration.from_dict(GOOD)
    assert d.actions == {"hold bowl", "pour cereals", "idle"}
    assert Demonstration.from_dict(d.to_dict()) == d
    save_demonstrations([d, d], tmp_path / "two.json")
    assert load_demonstrations(tmp_path / "two.json") == [d, d]


def test_directory_is_read_in_name_order(tmp_path):
    for k in (2, 1):
        (tmp_path / f"d{k}.json").write_text(json.dumps({**GOOD, "name": f"d{k}"}))
    assert [d.name for d in load_demonstrations(tmp_path)] == ["d1", "d2"]


def test_clean_up_demonstrations_are_valid():
    demos = load_demonstrations("tasks/cleanup/demonstrations")
    assert len(demos) == 10
    human = [d for d in demos if d.name.startswith("human")]
    assert len(human) == 1 and human[0].weight == 9.0


def _with_segment(**changes):
    d = json.loads(json.dumps(GOOD))
    d["tracks"]["right"][0].update(changes)
    return d


@pytest.mark.parametrize(
    "data, message",
    [
        (_with_segment(end=1.0), "end <= start"),
        (_with_segment(start=math.nan), "not finite"),
        (_with_segment(end=math.inf), "not finite"),
        (_with_segment(start="soon"), "must be a number"),
        (_with_segment(end=4.5, start=4.0), None),  # fine on its own, but...
        ({**GOOD, "format": "other/2"}, "unknown format tag"),
        ({**GOOD, "weight": -1}, "negative weight"),
        ({k: v for k, v in GOOD.items() if k != "tracks"}, "missing key 'tracks'"),
    ],
)
def test_bad_segments_name_file_demo_and_segment(tmp_path, data, message):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    if message is None:  # ...overlaps the idle segment that follows in the same track
        message = "overlapping segments"
    with pytest.raises(DemonstrationError) as e:
        load_demonstrations(path)
    assert message in str(e.value)
    assert str(path) in str(e.value) and "take_0" in str(e.value)


def test_missing_segment_key_names_the_segment(tmp_path):
    d = json.loads(json.dumps(GOOD))
    del d["tracks"]["right"][0]["start"]
    (tmp_path / "m.json").write_text(json.dumps(d))
    with pytest.raises(DemonstrationError, match=r"m.json: demonstration 'take_0': track 'right', segment 0: missing key 'start'"):
        load_demonstrations(tmp_path / "m.json")


@pytest.mark.parametrize("text, message", [("", "empty file"), ("{not json", "malformed JSON"), ("[]", "empty array")])
def test_malformed_files(tmp_path, text, message):
    (tmp_path / "x.json").write_text(text)
    with pytest.raises(DemonstrationError, match=message):
        load_demonstrations(tmp_path / "x.json")


def test_one_bad_file_in_a_directory_fails_the_whole_read(tmp_path):
    (tmp_path / "a.json").write_text(json.dumps(GOOD))
    (tmp_path / "b.json").write_text(json.dumps(_with_segment(end=0.5)))
    with pytest.raises(DemonstrationError, match="b.json"):
        load_demonstrations(tmp_path)


def test_bimacs_ground_truth(tmp_path):
    take = {"right_hand": [0, 1, 30, 3, 60, 6, 150, 0, 180], "left_hand": [0, 5, 90, None, 120, 2, 180],
            "objects": {"right_hand": [9, 9, 9, None]}}
    (tmp_path / "take_0.json").write_text(json.dumps(take))
    with pytest.warns(UserWarning, match="left_hand, segment 1: null action id skipped"):
        [d] = load_bimacs(tmp_path, fps=30)
    assert d.tracks["right"] == (Segment(0, 1, "approach", "cereals"), Segment(1, 2, "lift", "cereals"),
                                 Segment(2, 5, "pour", "cereals"))  # idle skipped
    assert d.tracks["left"] == (Segment(0, 3, "hold"), Segment(4, 6, "retreat"))
    with pytest.warns(UserWarning):
        assert load_bimacs(tmp_path, fps=15)[0].tracks["left"][0].end == 6


def test_bimacs_unknown_action_id(tmp_path):
    (tmp_path / "t.json").write_text(json.dumps({"right_hand": [0, 99, 10]}))
    with pytest.raises(DemonstrationError, match=r"t.json: demonstration 't': right_hand, segment 0: unknown action id 99"):
        load_bimacs(tmp_path / "t.json")


def test_empty_tracks_are_not_called_missing(tmp_path):
    (tmp_path / "e.json").write_text(json.dumps({**GOOD, "tracks": {}}))
    with pytest.raises(DemonstrationError, match="'tracks' must be a non-empty object"):
        load_demonstrations(tmp_path / "e.json")
