"""``ttm eval DATASET... [--scenarios N] [--seed S] [--noise K=V,...] [--plot FILE.png] [--json FILE]
[--workers K | --ray [ADDRESS]]``:
learning curves against ground truth (the paper's Fig. 3 and 4) for the model and two baselines.

DATASET is ``motor_disassembly``, ``muesli`` (the datasets shipped in ``tasks/``) or any folder with
demonstrations and a ``ground_truth.json``. Every scenario starts from one random demonstration and adds
the unseen ones one at a time, inferring after each; the version-space precedence graph and the naive
most-frequent relation run on the same scenarios and the same (noisy) data. Scenarios run in processes
(``--workers``, default: every core) or on Ray (``--ray``: a local Ray, ``--ray ADDRESS``: a cluster),
with the same result.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import pathlib
import time

import tasks
from tasks.cli import UsageError, progress
from tasks.commands.infer import add_inference_flags, inference_params
from tasks.sweep.command import executor
from ttm.allen import DEFAULT_MARGIN, MAX_MARGIN
from ttm.evaluation import METHODS, Evaluation, Noise, check_noise, evaluate, load_dataset
from ttm.files import check_output, write_atomic
from ttm.inference import InferenceParams

SHIPPED = ("motor_disassembly", "muesli")
COLORS = {"ttm": "tab:blue", "version_space": "tab:orange", "naive": "tab:gray"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="learning curves against ground truth, with baselines (Fig. 3 and 4)",
                       description=__doc__.split(":", 1)[1].strip())
    p.add_argument("datasets", nargs="+", metavar="DATASET", help=f"{' | '.join(SHIPPED)} | DIR")
    p.add_argument("--scenarios", type=int, default=100, help="learning scenarios per dataset (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seeds the scenario orders and the noise (default 0)")
    p.add_argument("--noise", default="", metavar="K=V,...",
                   help="jitter=SECONDS (boundary std), drop=P (per segment), spurious=RATE (extra segments per "
                        "segment), errors=FRACTION (demonstrations violating a true constraint), e.g. errors=0.1")
    p.add_argument("--plot", metavar="FILE.png", help="write Fig. 3 (per dataset) and Fig. 4 (all datasets) here")
    p.add_argument("--json", metavar="FILE", help="write the curves here (one object per dataset; an array for several)")
    engine = p.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, default=None, help="processes (default: the machine's cores)")
    engine.add_argument("--ray", nargs="?", const="", metavar="ADDRESS",
                        help="run on Ray: a local one, or the cluster at ADDRESS (e.g. auto); needs the ray extra")
    p.add_argument("--margin", type=float, default=DEFAULT_MARGIN,
                   help=f"soft Allen margin in seconds, 0..{MAX_MARGIN:g} (default {DEFAULT_MARGIN})")
    p.add_argument("--quiet", action="store_true", help="no progress bar (one is drawn only when stderr is a terminal)")
    add_inference_flags(p)
    p.set_defaults(run=run)


def dataset_folder(name: str) -> pathlib.Path:
    """The folder of a shipped dataset name, else ``name`` as a path.

    Raises:
        UsageError: when it is neither.
    """
    if name in SHIPPED:
        return pathlib.Path(tasks.__file__).parent / name
    path = pathlib.Path(name)
    if not path.is_dir():
        raise UsageError(f"{name}: no such dataset (shipped: {', '.join(SHIPPED)}) and no such folder")
    return path


def run(args: argparse.Namespace) -> int:
    noise, params = checked_options(args)
    datasets = [load_dataset(dataset_folder(name)) for name in args.datasets]
    for ds in datasets:  # before any evaluation runs, not after the first dataset's
        check_noise(ds, noise)
    results = []
    runner = executor(args) if args.ray is not None else None
    try:
        for ds in datasets:
            bar = None if args.quiet else progress(ds.name, "scenario")
            t0 = time.perf_counter()
            ev = evaluate(ds, args.scenarios, args.seed, noise, args.margin, params, args.workers, bar, runner)
            print(summary(ev, len(ds.demonstrations), time.perf_counter() - t0))
            results.append(ev)
    finally:
        if runner is not None:
            runner.close()
    if args.json:
        docs = [ev.to_dict() for ev in results]
        write_atomic(args.json, json.dumps(docs[0] if len(docs) == 1 else docs, indent=1) + "\n")
    if args.plot:
        write_atomic(args.plot, plot(results))
    return 0


def checked_options(args: argparse.Namespace) -> tuple[Noise, dict[str, float]]:
    """The noise and the inference parameters of the command line, every flag checked before any work.

    Raises:
        UsageError, InputError: naming the flag at fault.
    """
    if args.scenarios < 1:
        raise UsageError(f"--scenarios must be >= 1, got {args.scenarios}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if not 0 <= args.margin <= MAX_MARGIN:
        raise UsageError(f"--margin must be a number of seconds >= 0 and <= {MAX_MARGIN:g}, got {args.margin}")
    if args.plot and pathlib.Path(args.plot).suffix.lower() != ".png":
        raise UsageError(f"--plot {args.plot}: the figure is written as PNG; name a .png file")
    outputs = [(flag, out) for flag, out in (("--plot", args.plot), ("--json", args.json)) if out]
    for flag, out in outputs:  # before the evaluation runs, not after it
        check_output(out, flag, [d for d in args.datasets if d not in SHIPPED])
    if len(outputs) == 2 and os.path.realpath(args.plot) == os.path.realpath(args.json):
        raise UsageError(f"--json {args.json}: is also the --plot file; name two files")
    noise = Noise.parse(args.noise)
    params = inference_params(args)
    InferenceParams(**params)  # bad values fail now, not in a worker
    return noise, params


def summary(ev: Evaluation, n_demos: int, seconds: float) -> str:
    """A short table: precision, recall and correct fraction after 1, 10 and all demonstrations."""
    points = sorted({1, min(10, n_demos), n_demos})
    noise = ev.noise.to_text() or "none"
    lines = [f"{ev.dataset}: {n_demos} demonstrations, {ev.scenarios} scenarios, seed {ev.seed}, noise {noise}, "
             f"{seconds:.1f} s",
             f"  {'method':<14}" + "".join(f"  {'n=' + str(n) + ': P / R / correct':>30}" for n in points)]
    for m in METHODS:
        cells = []
        for n in points:
            a = ev.at(m, n)
            cells.append(f"{a['precision_mean']:.3f} / {a['recall_mean']:.3f} / {a['correct_fraction']:.2f}")
        lines.append(f"  {m:<14}" + "".join(f"  {c:>30}" for c in cells))
    return "\n".join(lines)


def figure(results: list[Evaluation]):
    """Fig. 3 (mean precision and recall, with a band of mean +- 1 sd clipped to [0, 1], over the
    demonstrations) for each dataset and Fig. 4 (the share of scenarios with exactly the true inter-subtask
    relations) for all, every method on the same axes and legends below the axes. Lines that coincide
    (every method's recall is 1 on clean data) stay visible: the model's line is drawn widest and
    underneath, each method has its own marker."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    n = len(results)
    fig, axes = plt.subplots(1, n + 1, figsize=(5.2 * (n + 1), 5.2), squeeze=False)
    styles = {"precision": "-", "recall": "--"}
    width = {"ttm": 3.2, "version_space": 1.8, "naive": 1.1}
    marker = {"ttm": "o", "version_space": "s", "naive": "^"}
    for ax, ev in zip(axes[0], results):
        for z, m in enumerate(METHODS):  # the widest first, so the thinner lines show on top of it
            c = ev.methods[m]
            every = (0.02 + 0.03 * z, 0.12)  # evenly spaced on screen (the x axis is logarithmic), staggered per method
            for measure, style in styles.items():
                mean, std = (getattr(c, f"{measure}_{s}") for s in ("mean", "std"))
                lo = [max(0.0, a - b) for a, b in zip(mean, std)]
                hi = [min(1.0, a + b) for a, b in zip(mean, std)]
                ax.plot(c.n_demos, mean, style, color=COLORS[m], linewidth=width[m], marker=marker[m], markevery=every,
                        markersize=4 + width[m], markerfacecolor="none", label=f"{m} {measure}", zorder=3 + z)
                ax.fill_between(c.n_demos, lo, hi, color=COLORS[m], alpha=0.12, linewidth=0, zorder=1)
        ax.set(title=f"Fig. 3: {ev.dataset}{_noise_title(ev)}", xlabel="demonstrations", ylabel="score", ylim=(-0.02, 1.05))
        ax.set_xscale("log")
        ax.grid(alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        handles.append(Patch(color="grey", alpha=0.25, label="mean \u00b1 1 sd (clipped to [0, 1])"))
        ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, frameon=False)
    ax = axes[0][n]
    dash = ["-", "--", ":", "-."]
    for k, ev in enumerate(results):
        for z, m in enumerate(METHODS):
            c = ev.methods[m]
            ax.plot(c.n_demos, [100 * x for x in c.correct_fraction], dash[k % 4], color=COLORS[m], linewidth=width[m],
                    marker=marker[m], markevery=(0.02 + 0.03 * z, 0.12), markersize=4 + width[m], markerfacecolor="none",
                    label=f"{ev.dataset}: {m}", zorder=3 + z)
    ax.set(title="Fig. 4: scenarios with the true inter-subtask relations", xlabel="demonstrations",
           ylabel="% of scenarios", ylim=(-2, 102))
    ax.set_xscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, frameon=False)
    fig.tight_layout()
    return fig


def plot(results: list[Evaluation]) -> bytes:
    """PNG bytes of :func:`figure`."""
    import matplotlib.pyplot as plt

    fig = figure(results)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def _noise_title(ev: Evaluation) -> str:
    text = ev.noise.to_text()
    return f" ({text})" if text else ""

