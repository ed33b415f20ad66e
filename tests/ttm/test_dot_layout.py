"""The structure drawing keeps each ``before`` label outside every subtask cluster (not on a border)."""

import pathlib
import shlex
import shutil
import subprocess

import pytest

from ttm.demonstration import load_demonstrations
from ttm.inference import infer
from ttm.model import TemporalTaskModel
from ttm.dot import structure_dot

MUESLI = pathlib.Path(__file__).parents[2] / "tasks" / "muesli" / "demonstrations"


def _muesli_dot() -> str:
    model = TemporalTaskModel()
    model.update(load_demonstrations(MUESLI))
    return structure_dot(infer(model))


def test_each_before_is_a_label_node_at_top_level():
    depth, labels = 0, []
    for line in _muesli_dot().splitlines():
        if "label=before" in line:
            labels.append((depth, line))
        depth += line.count("{") - line.count("}")
    assert labels and all(d == 1 for d, _ in labels)  # inside the digraph, outside every cluster
    assert all("shape=plaintext" in line for _, line in labels)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
def test_graphviz_places_the_label_between_the_clusters_not_on_them():
    out = subprocess.run(["dot", "-Tplain"], input=_muesli_dot(), capture_output=True, text=True, check=True).stdout
    nodes = {}
    for row in out.splitlines():
        f = shlex.split(row)
        if f[0] == "node":
            nodes[f[1]] = tuple(map(float, f[2:6]))  # x, y, width, height
    label = next(v for k, v in nodes.items() if " before " in k)
    s1 = [v for k, v in nodes.items() if k.startswith("S1:")]
    s3 = [v for k, v in nodes.items() if k.startswith("S3:")]
    # rankdir=LR stacks the clusters; the label lies in the gap between their nodes, touching neither
    span = lambda nodes: (min(y - h / 2 for _, y, _, h in nodes), max(y + h / 2 for _, y, _, h in nodes))
    (lo1, hi1), (lo3, hi3) = span(s1), span(s3)
    assert hi3 < label[1] < lo1 or hi1 < label[1] < lo3
