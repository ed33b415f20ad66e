"""The evaluation figure does not mislead: bands clipped to [0, 1] and named, legends outside the axes,
every method's lines drawn and told apart even where they coincide."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

from tasks.commands.eval import dataset_folder, figure  # noqa: E402
from ttm.evaluation import METHODS, Noise, evaluate, load_dataset  # noqa: E402


def test_bands_legends_and_lines(tmp_path):
    ds = load_dataset(dataset_folder("muesli"))
    ev = evaluate(ds, 3, 2, Noise(errors=0.1), workers=1)
    fig = figure([ev])
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    fig3, fig4 = fig.axes
    bands = [c for c in fig3.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 2 * len(METHODS)
    for band in bands:
        y = np.concatenate([path.vertices[:, 1] for path in band.get_paths()])
        assert y.min() >= 0.0 and y.max() <= 1.0
    raw = [m + s for m, s in zip(ev.methods["ttm"].precision_mean, ev.methods["ttm"].precision_std)]
    assert max(raw) > 1.0 or min(m - s for m, s in zip(ev.methods["ttm"].precision_mean, ev.methods["ttm"].precision_std)) < 0  # clipping mattered
    for ax in (fig3, fig4):
        legend = ax.get_legend()
        assert not legend.get_window_extent(renderer).overlaps(ax.get_window_extent(renderer))
    assert any("mean \u00b1 1 sd" in t.get_text() for t in fig3.get_legend().get_texts())
    lines = {line.get_label(): line for line in fig3.get_lines()}
    assert set(lines) == {f"{m} {k}" for m in METHODS for k in ("precision", "recall")}
    assert len({lines[f"{m} recall"].get_marker() for m in METHODS}) == len(METHODS)
    widths = [lines[f"{m} recall"].get_linewidth() for m in METHODS]
    orders = [lines[f"{m} recall"].get_zorder() for m in METHODS]
    assert widths == sorted(widths, reverse=True) and orders == sorted(orders)  # the widest underneath
