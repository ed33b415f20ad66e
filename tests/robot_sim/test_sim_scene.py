"""Scene files: stacks resolve to positions, impossible scenes are clear errors naming the file and the item."""

import json
import random

import pytest

from robot_sim.scene import SceneError, load_scene
from tasks.cleanup.arena import cleanup_world


def test_cleanup_scene_puts_the_milk_on_the_rusk(cleanup_path):
    scene = load_scene(cleanup_path)
    place = scene.placements()
    rusk, milk = scene.object("rusk"), scene.object("soy_milk")
    assert milk.on == "rusk"
    top_of_rusk = place["rusk"].position[2] + rusk.size[2] / 2
    assert place["soy_milk"].position[2] == pytest.approx(top_of_rusk + milk.size[2] / 2)
    assert place["soy_milk"].position[0] == pytest.approx(place["rusk"].position[0] + milk.offset[0])
    assert place["rusk"].position[2] == pytest.approx(scene.table.height + rusk.size[2] / 2)


def _write(tmp_path, doc) -> str:
    path = tmp_path / "my_scene.json"
    path.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return str(path)


@pytest.mark.parametrize(
    "change, expected",
    [
        (lambda d: d["objects"][1].update(on="rusks"), ["'soy_milk'", "unknown 'on' target 'rusks'"]),
        (lambda d: d["objects"][2].update(pose=[0.47, 0.02]), ["'rusk' and 'cereal_bars' overlap"]),
        (lambda d: d["objects"][0].update(on="soy_milk", pose=None) or d["objects"][0].pop("pose"), ["'rusk'", "cycle"]),
        (lambda d: d["objects"][2].pop("size"), ["objects[2] 'cereal_bars'", "'size' is missing"]),
        (lambda d: d["objects"][2].update(size=[0.1, -0.1, 0.03]), ["'cereal_bars'", "'size': every value must be a number > 0"]),
        (lambda d: d["objects"][2].update(pose=[2.0, 0.0]), ["'cereal_bars'", "off the table"]),
        (lambda d: d["objects"][2].update(colour="blue"), ["'cereal_bars'", "'colour'"]),
        (lambda d: d["objects"][2].update(pose=[0.36, -0.42]), ["'cereal_bars' overlaps the box"]),
        (lambda d: d["objects"].append(dict(d["objects"][2])), ["'cereal_bars' appears twice"]),
        (lambda d: d["objects"][1].update(pose=[0.4, 0.0]), ["'soy_milk'", "either 'pose' or 'on'"]),
        (lambda d: d.update(tabel={}), ["unknown key(s) tabel"]),
        (lambda d: d["table"].update(hieght=0.7), ["table: unknown key(s) hieght (expected 'centre', 'size', 'height')"]),
        (lambda d: d.update(box=[0.3, 0.4]), ["box: expected an object with 'centre', 'inner_size'"]),
        (lambda d: d["objects"][2].update(shape="sphere"), ["'cereal_bars'", "'shape' must be one of 'box', 'cylinder'"]),
        (lambda d: d["objects"][2].update(shape="cylinder"), ["'cereal_bars'", "a cylinder's 'size' is [diameter, diameter, height]"]),
        # found by the reader property test: a 3 cm table left its legs no height, and MuJoCo refused the model
        (lambda d: d["table"].update(height=0.03125), ["table: 'height' must be at least 0.05 m"]),
    ],
)
def test_impossible_scenes_are_errors_naming_file_and_item(tmp_path, cleanup_doc, change, expected):
    change(cleanup_doc)
    path = _write(tmp_path, cleanup_doc)
    with pytest.raises(SceneError) as e:
        load_scene(path)
    assert str(e.value).startswith(path + ":")
    for text in expected:
        assert text in str(e.value)


def test_unreadable_files_are_scene_errors(tmp_path):
    with pytest.raises(SceneError, match=r"not JSON: .* line 1"):
        load_scene(_write(tmp_path, "{objects: []"))
    with pytest.raises(SceneError, match="cannot read scene"):
        load_scene(tmp_path / "missing.json")


def test_jitter_moves_every_object_by_at_most_the_amount_and_keeps_stacks(cleanup_path):
    scene = load_scene(cleanup_path)
    before = scene.placements()
    for seed in range(10):
        after = scene.jittered(random.Random(seed), 0.01).placements()
        moved = [max(abs(after[n].position[i] - before[n].position[i]) for i in range(2)) for n in scene.names]
        assert all(0 < m for m in moved)
        rusk_shift = [after["rusk"].position[i] - before["rusk"].position[i] for i in range(2)]
        milk_vs_rusk = [after["soy_milk"].position[i] - after["rusk"].position[i] - (before["soy_milk"].position[i] - before["rusk"].position[i]) for i in range(2)]
        assert max(map(abs, rusk_shift)) <= 0.01 and max(map(abs, milk_vs_rusk)) <= 0.01
        assert after["soy_milk"].position[2] == pytest.approx(before["soy_milk"].position[2])


@pytest.mark.parametrize("name", ["torso", "r_j1", "box_front"])
def test_an_object_named_like_a_part_of_the_robot_or_the_box_is_an_error_naming_it(tmp_path, cleanup_doc, name):
    cleanup_doc["objects"][2]["name"] = name
    scene = load_scene(_write(tmp_path, cleanup_doc))
    with pytest.raises(SceneError, match=f"my_scene.json: object '{name}': the name is taken by the robot"):
        cleanup_world(scene)


def test_a_file_that_is_not_text_is_a_scene_error(tmp_path):
    path = tmp_path / "scene.json"
    path.write_bytes(b"\xff\xfe\x00 not a scene")
    with pytest.raises(SceneError, match="scene.json: cannot read scene: not UTF-8"):
        load_scene(path)
