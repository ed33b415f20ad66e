"""Text and DOT views, the JSON-lines tick log and ``ttm tree show|render``."""

import json
import shutil

import py_trees
import pytest

from bt_fakes import cleanup_structure, cleanup_world
from bt_nodes import build_tree, display
from bt_nodes.ticklog import TickLogVisitor, read_tick_log, record_at
from tasks.cli import main
from ttm.errors import InputError


@pytest.fixture
def log_path(tmp_path):
    """A tick log of the paper's clean-up run."""
    world = cleanup_world()
    root = build_tree(cleanup_structure(), world.skills(), name="clean up")
    tree = py_trees.trees.BehaviourTree(root)
    path = tmp_path / "run.jsonl"
    with TickLogVisitor(path) as log:
        tree.add_visitor(log)
        for n in range(1, 50):
            world.tick = n
            tree.tick()
            if root.status != py_trees.common.Status.RUNNING:
                break
    return path


def test_the_log_has_one_py_trees_js_record_per_tick_with_every_node(log_path):
    records = read_tick_log(log_path)
    assert [r["tick"] for r in records] == list(range(len(records))) and len(records) > 3
    first = records[0]
    assert set(first) >= {"tick", "timestamp", "changed", "root", "tip", "visited_path", "behaviours"}
    nodes = first["behaviours"]
    assert len(nodes) == 1 + 3 * 4  # the selector, 3 subtasks of acquire + lift + drop
    for i, node in nodes.items():
        assert node["id"] == i and {"name", "status", "message", "colour", "data"} <= set(node)
        assert node["data"]["Feedback"] == node["message"]
    root = nodes[first["root"]]
    assert root["name"] == "clean up" and root["data"]["Kind"] == "admissible"
    assert root["data"]["Subtasks"]["deferred"] == {"cereal_bars": "not visible"}
    assert root["data"]["Subtasks"]["precedence"] == [["soy_milk", "rusk"]]
    visited = {nodes[i]["name"] for i in first["visited_path"]}
    assert {"lift cereal_bars", "lift soy_milk", "clean up"} <= visited and "lift rusk" not in visited
    assert nodes[first["tip"]]["name"] == "lift soy_milk"
    last = records[-1]["behaviours"][records[-1]["root"]]
    assert last["status"] == "SUCCESS" and last["data"]["Subtasks"]["done"] == ["soy_milk", "cereal_bars", "rusk"]


def test_text_of_a_live_tree_marks_done_deferred_and_waiting_children():
    world = cleanup_world()
    root = build_tree(cleanup_structure(), world.skills(), name="clean up")
    root.tick_once()
    lines = display.text(root).splitlines()
    assert lines[0].startswith("{&} clean up [") and lines[0].endswith("-- soy_milk running; deferred: cereal_bars (not visible)")
    assert any(line.strip().startswith("{-} cereal_bars {deferred: not visible (1/10)}") for line in lines)
    assert any(line.strip().startswith("{-} rusk {waits for soy_milk}") for line in lines)
    assert any("lift cereal_bars" in line and line.endswith("-- not visible") for line in lines)


def test_dot_draws_the_precedence_between_the_selector_children(log_path):
    record = record_at(read_tick_log(log_path), 0)
    ids = {n["name"]: i for i, n in record["behaviours"].items()}
    source = display.dot(record)
    assert source.startswith('digraph "clean up" {')
    assert f'"{ids["soy_milk"]}" -> "{ids["rusk"]}" [style=dashed' in source
    assert f'"{ids["clean up"]}" -> "{ids["cereal_bars"]}";' in source
    assert "{deferred: not visible (1/10)}" in source
    assert f'"{ids["clean up"]}" [label="{{&}} clean up' in source and "shape=hexagon" in source


def test_cli_show_replays_a_tick(log_path, capsys):
    assert main(["tree", "show", str(log_path), "--tick", "0"]) == 0
    head, tree = capsys.readouterr().out.split("\n", 1)
    records = read_tick_log(log_path)
    assert head.startswith(f"tick 0 (of 0..{records[-1]['tick']})")  # which tick is shown
    assert tree == display.text(record_at(records, 0))
    assert main(["tree", "show", str(log_path)]) == 0
    assert "{done #3}" in capsys.readouterr().out


def test_cli_render_dot(log_path, tmp_path):
    out = tmp_path / "tree.dot"
    assert main(["tree", "render", str(log_path), "--tick", "1", "-o", str(out)]) == 0
    assert out.read_text() == display.dot(record_at(read_tick_log(log_path), 1))


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz 'dot' is not installed")
@pytest.mark.parametrize("suffix, magic", [(".svg", b"<svg"), (".png", b"\x89PNG")])
def test_cli_render_svg_and_png_with_graphviz(log_path, tmp_path, suffix, magic):
    out = tmp_path / f"tree{suffix}"
    assert main(["tree", "render", str(log_path), "-o", str(out)]) == 0
    assert magic in out.read_bytes()[:400]


def test_render_without_graphviz_is_a_one_line_usage_error(log_path, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert main(["tree", "render", str(log_path), "-o", str(tmp_path / "t.svg")]) == 2
    err = capsys.readouterr().err
    assert err == "ttm tree: error: Graphviz 'dot' is not installed (apt-get install graphviz); write a .dot file instead\n"
    assert not (tmp_path / "t.svg").exists()


def _one_node(**node) -> str:
    """A one-behaviour tick log line, with ``node`` overriding the behaviour's fields."""
    behaviour = {"id": "1", "name": "r", "status": "RUNNING", **node}
    return json.dumps({"tick": 0, "root": "1", "visited_path": [], "behaviours": {"1": behaviour}}) + "\n"


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "cannot read the tick log"),
        ("", "empty tick log"),
        ("{not json\n", "line 1: malformed JSON"),
        ('{"tick": 0}\n', "line 1: missing or invalid 'root'"),
        ('[1, 2]\n', "line 1: expected a JSON object, got list"),
        (_one_node(children=["1"]), "line 1: behaviour '1' appears twice in the tree"),
        (_one_node(name=5), "line 1: behaviour '1': 'name' must be a non-empty name, got 5"),
        (_one_node(status=["RUNNING"]), "line 1: behaviour '1' has an unknown status"),
        (_one_node(children="2"), "line 1: behaviour '1': 'children' must be a list"),
        (_one_node(data={"Subtasks": {"done": []}}), "line 1: behaviour '1': 'data.Subtasks' needs done, deferred"),
    ],
)
def test_bad_logs_exit_2_with_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "bad.jsonl"
    if content is not None:
        path.write_text(content)
    assert main(["tree", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(path) in err


def test_a_tick_not_in_the_log_exits_2(log_path, capsys):
    assert main(["tree", "show", str(log_path), "--tick", "999"]) == 2
    err = capsys.readouterr().err
    assert "no tick 999 (ticks 0.." in err and err.count("\n") == 1


def test_unknown_render_format_exits_2(log_path, tmp_path, capsys):
    assert main(["tree", "render", str(log_path), "-o", str(tmp_path / "t.pdf")]) == 2
    assert "unknown format" in capsys.readouterr().err


def test_a_record_with_a_dangling_child_is_rejected(tmp_path):
    node = {"id": "1", "name": "r", "status": "RUNNING", "children": ["2"]}
    path = tmp_path / "x.jsonl"
    path.write_text(json.dumps({"tick": 0, "root": "1", "visited_path": [], "behaviours": {"1": node}}) + "\n")
    with pytest.raises(InputError, match="unknown child '2'"):
        read_tick_log(path)


def _mission():
    """The clean-up selector inside a user's mission Sequence, one tick in (soy milk running)."""
    world = cleanup_world()
    selector = build_tree(cleanup_structure(), world.skills(), name="clean up")
    mission = py_trees.composites.Sequence("mission", memory=True, children=[selector])
    world.tick = 1
    mission.tick_once()
    return mission, selector


def test_py_trees_own_views_do_not_draw_the_composite_as_a_selector():
    """py_trees picks symbols by isinstance among its own composites: ours is none of them, so it is never {o}."""
    mission, _ = _mission()
    for view in (py_trees.display.unicode_tree, py_trees.display.ascii_tree, py_trees.display.xhtml_tree):
        out = view(mission)
        assert "{o}" not in out and "[o]" not in out and "clean up" in out
    node = py_trees.display.dot_tree(mission).get_node("clean up")[0]
    assert node.get("shape") != "octagon" and node.get("fillcolor") != "cyan"


@pytest.mark.parametrize("view, symbol", [
    (display.unicode_tree, "{&}"), (display.ascii_tree, "{&}"), (display.xhtml_tree, "<text>{&amp;}</text>"),
])
def test_the_view_hook_draws_the_composite_with_its_own_symbol_in_py_trees_text(view, symbol):
    mission, selector = _mission()
    out = view(mission, show_status=True)
    lines = [line for line in out.splitlines() if "clean up" in line]
    assert len(lines) == 1 and symbol + " clean up" in lines[0]
    assert out.count(symbol) == 1  # only the composite; every other line as py_trees draws it
    plain = getattr(py_trees.display, view.__name__)(mission, show_status=True)
    leaf = {"unicode_tree": "-->", "ascii_tree": "-->", "xhtml_tree": "<text>--></text>"}[view.__name__]
    assert out.replace(symbol, leaf, 1) == plain
    # children in an admissible order, as build_tree gives them
    names = [c.name for c in selector.children]
    assert names == ["cereal_bars", "soy_milk", "rusk"] and names.index("soy_milk") < names.index("rusk")


def test_the_view_hook_with_only_visited_nodes_marks_the_right_line():
    mission, selector = _mission()
    visited = {b.id: b.status for b in (mission, selector, selector.children[1])}
    out = display.unicode_tree(mission, show_only_visited=True, visited=visited)
    assert [line.split()[0] for line in out.splitlines()[:3]] == ["{-}", "{&}", "{-}"]
    assert "..." in out


def test_the_view_hook_draws_dot_with_a_hexagon_and_the_precedence(tmp_path):
    mission, _ = _mission()
    graph = display.dot_tree(mission)
    node = graph.get_node("clean up")[0]
    assert node.get("shape") == "hexagon" and node.get("fillcolor") == "plum"
    assert node.get("label").strip('"') == "{&} clean up"
    dashed = [(e.get_source(), e.get_destination()) for e in graph.get_edges() if e.get("style") == "dashed"]
    assert dashed == [("soy_milk", "rusk")]
    if shutil.which("dot") is None:
        pytest.skip("Graphviz 'dot' is not installed")
    files = display.render_dot_tree(mission, target_directory=str(tmp_path))
    assert set(files) == {"dot", "png", "svg"}
    assert "hexagon" in (tmp_path / "mission.dot").read_text() and b"<svg" in (tmp_path / "mission.svg").read_bytes()[:400]
