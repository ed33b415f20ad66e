"""One DOT quoting function (``ttm.dot.quote``) for every DOT writer: a name cannot break the file."""

import pytest

from ttm.dot import quote, structure_dot
from ttm.structure import Subtask, TaskStructure


@pytest.mark.parametrize("text, quoted", [
    ("pour milk", '"pour milk"'), ('say "hi"', '"say \\"hi\\""'), ("a\\b", '"a\\\\b"'),
    ("two\nlines", '"two\\nlines"'), ("cr\r\nlf", '"cr\\nlf"'), ("cr\ronly", '"cr\\nonly"'),
])
def test_quote_escapes_what_would_end_a_dot_string(text, quoted):
    assert quote(text) == quoted


def test_a_structure_with_hostile_names_stays_one_dot_statement_per_line():
    s = TaskStructure((Subtask("S1", 'bad"\nname', ('lift x\n} digraph {',), (('lift x\n} digraph {',),), "unimanual"),))
    dot = structure_dot(s)
    assert "\n} digraph {" not in dot and 'bad\\"\\nname' in dot
    pydot = pytest.importorskip("pydot")
    (graph,) = pydot.graph_from_dot_data(dot)
    assert graph.get_name() == "task_structure"
