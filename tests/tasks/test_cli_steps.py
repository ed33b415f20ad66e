"""``ttm infer --steps``: one block per inference step, as text or drawn in DOT."""

import pytest

from tasks.cli import main


@pytest.fixture(scope="module")
def muesli_model(tmp_path_factory):
    model = tmp_path_factory.mktemp("steps") / "m.json"
    assert main(["learn", "tasks/muesli/demonstrations", "-o", str(model)]) == 0
    return model


def test_steps_text_has_one_block_per_step(muesli_model, capsys):
    capsys.readouterr()
    assert main(["infer", str(muesli_model), "--steps"]) == 0
    out = capsys.readouterr().out
    heads = [line for line in out.splitlines() if line.startswith("step ")]
    assert [h.split(",")[0] for h in heads] == [f"step {k}" for k in range(1, 6)]
    assert "  cut banana / pour milk" in out  # Table V: removed as contradictory in step 1
    assert "  lift milk -> pour milk -> place milk" in out  # a thread of step 2
    assert "  pour milk during hold bowl" in out  # concurrency of step 3
    assert "  S1 banana before S3 cutting_board" in out.replace("(", "").replace(")", "")


def test_steps_dot_draws_five_clusters(muesli_model, tmp_path):
    out = tmp_path / "steps.dot"
    assert main(["infer", str(muesli_model), "--steps", "--format", "dot", "-o", str(out)]) == 0
    dot = out.read_text()
    assert dot.startswith("digraph inference_steps {") and dot.count("{") == dot.count("}")
    assert [f"cluster_s{k} " in dot for k in range(1, 6)] == [True] * 5
    pydot = pytest.importorskip("pydot")
    assert pydot.graph_from_dot_data(dot)


@pytest.mark.parametrize("extra", [["--format", "json"], ["--closure"], ["--explain", "pour milk", "cut banana"]])
def test_steps_refuses_what_applies_to_the_structure(muesli_model, extra, capsys):
    assert main(["infer", str(muesli_model), "--steps", *extra]) == 2
    assert "--steps prints text or dot" in capsys.readouterr().err
