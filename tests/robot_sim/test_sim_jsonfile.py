"""robot_sim.jsonfile is the copy of ttm.files' reader for scenes (robot_sim must not import ttm): the same
documents are refused by both, with the same reasons."""

import math
import tracemalloc

import pytest

import robot_sim.jsonfile as scene_reader
import ttm.files as reader


class Refused(ValueError):
    pass


def _read(module, path):
    return module.read_json(path, "file", Refused)


BAD = {
    "nested beyond the limit": ("[" * 33 + "]" * 33, "nested more than 32 levels deep"),
    "nested beyond the interpreter's recursion": ("[" * 100_000 + "]" * 100_000, "nested more than 32 levels deep"),
    "an integer beyond float range": ('{"a": ' + "1" * 400 + "}", "beyond the range of a number"),
    "a duplicate key": ('{"a": 1, "b": 2, "a": 3}', "duplicate key 'a'"),
    "malformed": ('{"a": ', "line 1"),
}


@pytest.mark.parametrize("module", [reader, scene_reader], ids=["ttm.files", "robot_sim.jsonfile"])
@pytest.mark.parametrize("case", BAD)
def test_both_readers_refuse_the_same_documents(tmp_path, module, case):
    text, reason = BAD[case]
    (tmp_path / "f.json").write_text(text)
    with pytest.raises(Refused) as e:
        _read(module, tmp_path / "f.json")
    assert str(e.value).startswith(str(tmp_path / "f.json") + ": ") and reason in str(e.value)
    assert len(str(e.value)) < 400


@pytest.mark.parametrize("module", [reader, scene_reader], ids=["ttm.files", "robot_sim.jsonfile"])
def test_both_readers_accept_what_the_formats_need(tmp_path, module):
    doc = {"a": [[[[[[1, 2.5, -3e10, 10**300]]]]]], "b": "x" * 1000, "c": None}
    (tmp_path / "f.json").write_text(__import__("json").dumps(doc))
    assert _read(module, tmp_path / "f.json") == doc


@pytest.mark.parametrize("module", [reader, scene_reader], ids=["ttm.files", "robot_sim.jsonfile"])
@pytest.mark.parametrize("value, reason", [
    (math.nan, "is not finite"), (math.inf, "is not finite"), ("1", "must be a number, got '1'"), (True, "must be a number"),
    (-1, "must be a number >= 0 and <= 10, got -1"), (11, "<= 10"), ([0] * 10_000, "must be a number, got [0, 0"),
])
def test_both_number_checks_agree(module, value, reason):
    with pytest.raises(module.Invalid) as e:
        module.number(value, "x", 0, 10)
    assert reason in str(e.value) and len(str(e.value)) <= module.SHOWN + 60


@pytest.mark.parametrize("module", [reader, scene_reader], ids=["ttm.files", "robot_sim.jsonfile"])
def test_both_refuse_files_too_big_and_files_that_are_not_regular(tmp_path, module, monkeypatch):
    monkeypatch.setattr(module, "MAX_BYTES", 100)
    (tmp_path / "big.json").write_text("[" + "0," * 100 + "0]")
    with pytest.raises(Refused, match="larger than"):
        _read(module, tmp_path / "big.json")
    with pytest.raises(Refused, match="not a regular file|is a folder"):
        _read(module, tmp_path)


@pytest.mark.parametrize("module", [reader, scene_reader], ids=["ttm.files", "robot_sim.jsonfile"])
@pytest.mark.parametrize("digits", [308, 309, 5000, 100_000])  # Python refuses to convert more than 4300
def test_huge_integers_are_refused_without_converting_them(tmp_path, module, digits):
    (tmp_path / "f.json").write_text('{"a": -' + "9" * digits + "}")
    with pytest.raises(Refused, match=f"beyond the range of a number \\({digits} digits\\)"):
        _read(module, tmp_path / "f.json")
    with pytest.raises(module.Invalid, match="got an integer of about 5001 digits"):
        module.number(10**5000, "x")


@pytest.mark.parametrize("module", [reader, scene_reader], ids=["ttm.files", "robot_sim.jsonfile"])
def test_a_small_file_is_read_without_reserving_the_size_limit(tmp_path, module):
    # f.read(n) allocates n bytes before reading: a reader that asks for its whole limit (16+ MiB) per small
    # scene multiplies memory by the number of files read at once
    (tmp_path / "f.json").write_text('{"a": [1, 2, 3]}')
    tracemalloc.start()
    try:
        assert _read(module, tmp_path / "f.json") == {"a": [1, 2, 3]}
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2**20
