"""What a sweep shows: the text summary, the figure (``--plot``) and the HTML report (``--report``)."""

from __future__ import annotations

import base64
import html
import io
import os
import shlex

import numpy as np

from tasks.sweep.stats import Statistics, statistics
from tasks.sweep.sweep import Sweep


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def _source(sweep: Sweep) -> str:
    p = sweep.parameters
    if p.scene_dir is not None:
        return f"scene files of {p.scene_dir}"
    lo, hi = p.objects or (0, 0)
    return f"random scenes, {lo}-{hi} objects, seed {p.seed}"


def summary(sweep: Sweep, stats: Statistics | None = None, examples: int = 3) -> str:
    """The sweep's text summary (what ``ttm mission sweep`` prints)."""
    s = stats or statistics(sweep.records)
    n = s.overall.n
    lo, hi = s.overall.interval
    rate = n / sweep.wall_time_s if sweep.wall_time_s else 0.0
    lines = [f"sweep: {n} missions ({_source(sweep)}) on {sweep.parameters.engine} in {sweep.wall_time_s:.1f} s "
             f"({rate:.2f} missions/s)",
             f"success: {s.overall.successes}/{n} = {_pct(s.overall.rate)} (95% Wilson interval {_pct(lo)}-{_pct(hi)})"]
    if s.reasons:
        lines.append("failures by first reason:")
        for reason, rs in s.reasons:
            shown = ", ".join(f"#{r.index}" for r in rs[:examples]) + (", ..." if len(rs) > examples else "")
            lines.append(f"  {len(rs):5d}  {reason:<28} {shown}")
    lines.append("success by object count:")
    for k, r in s.by_objects.items():
        a, b = r.interval
        lines.append(f"  {k:3d} objects: {r.successes:5d}/{r.n:<5d} {_pct(r.rate):>6}  ({_pct(a)}-{_pct(b)})")
    lines += ["by deferrals:", "  deferrals  missions  success  sim time (mean)  attempts (mean)"]
    for row in s.by_deferrals:
        lines.append(f"  {row.deferrals:9d}  {row.rate.n:8d}  {_pct(row.rate.rate):>7}  "
                     f"{row.sim_time_s:13.2f} s  {row.attempts:15.2f}")
    w = np.asarray(s.wall_times)
    if len(w):
        q = np.quantile(w, [0, 0.5, 0.9, 0.99, 1])
        lines.append(f"wall time per mission: min {q[0]:.2f} s, median {q[1]:.2f} s, p90 {q[2]:.2f} s, "
                     f"p99 {q[3]:.2f} s, max {q[4]:.2f} s (mean {w.mean():.2f} s)")
    if sweep.parameters.engine.startswith("ray"):
        lines.append(f"ray: {sweep.retried} task(s) retried after a worker died")
    if s.errors:
        lines.append(f"{s.errors} mission(s) raised or were lost (message 'error: ...'): see --json or --report")
    return "\n".join(lines)


def plot(sweep: Sweep, stats: Statistics | None = None) -> bytes:
    """PNG bytes: success rate (95% Wilson interval) against object count, failed missions by first reason,
    and the wall-time distribution."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = stats or statistics(sweep.records)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    counts = list(s.by_objects)
    rates = [100 * r.rate for r in s.by_objects.values()]
    low = [100 * (r.rate - r.interval[0]) for r in s.by_objects.values()]
    high = [100 * (r.interval[1] - r.rate) for r in s.by_objects.values()]
    ax.errorbar(counts, rates, yerr=[low, high], fmt="o-", capsize=3, color="tab:blue")
    for k, r in s.by_objects.items():
        ax.annotate(f"n={r.n}", (k, 100 * r.rate), textcoords="offset points", xytext=(0, 6), ha="center", fontsize=7)
    ax.set_xticks(counts)
    ax.set(title=f"success by object count ({_pct(s.overall.rate)} of {s.overall.n})", xlabel="objects",
           ylabel="% of missions succeeded (95% Wilson)", ylim=(-2, 105))
    ax.grid(alpha=0.3)
    ax = axes[1]
    reasons = s.reasons[::-1]
    ax.barh([r for r, _ in reasons], [len(rs) for _, rs in reasons], color="tab:red")
    ax.set(title="failed missions by first reason", xlabel="missions")
    if not reasons:
        ax.set(xticks=[], yticks=[])
        ax.text(0.5, 0.5, "no failures", ha="center", va="center", transform=ax.transAxes)
    ax = axes[2]
    ax.hist(s.wall_times, bins=30, color="tab:gray")
    ax.set(title="wall time per mission", xlabel="s", ylabel="missions")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()


def mission_page(path: str, index: int) -> str:
    """Where the debugging page of mission ``index`` goes: beside the sweep's report ``path``."""
    folder, name = os.path.split(path)
    return os.path.join(folder, f"{os.path.splitext(name)[0]}.mission-{index}.html")


def report(sweep: Sweep, stats: Statistics | None = None, path: str = "sweep.html") -> str:
    """A self-contained HTML page: the summary, the figure (when matplotlib is installed) and every failed
    mission with its re-run command, and the command that re-runs it writing its mission report page (the
    tree, the timeline and the camera frames of ``ttm mission cleanup --report``) beside ``path``, where the
    page's link points. The pages are not written by the sweep: a nightly sweep of thousands of missions
    would render frames for every failure; a re-run is exact, so one command gives the page on demand."""
    s = stats or statistics(sweep.records)
    esc = html.escape
    try:
        figure = f'<img alt="sweep figure" src="data:image/png;base64,{base64.b64encode(plot(sweep, s)).decode()}">'
    except ImportError:
        figure = "<p>(no figure: matplotlib is not installed)</p>"
    rows = []
    for reason, rs in s.reasons:
        for r in rs:
            page = mission_page(path, r.index)
            debug = f"{r.rerun()} --report {shlex.quote(page)}"
            rows.append(
                f'<tr id="mission-{r.index}"><td><a href="#mission-{r.index}">#{r.index}</a></td>'
                f"<td>{r.objects}</td><td>{esc(reason)}</td><td>{esc(str(r.mission.get('message', '')))}</td>"
                f"<td><code>{esc(r.rerun())}</code></td>"
                f'<td><a href="{esc(os.path.basename(page))}">mission page</a>, written by <code>{esc(debug)}</code></td></tr>')
    table = ("<table><tr><th>mission</th><th>objects</th><th>first reason</th><th>message</th>"
             "<th>re-run</th><th>debug</th></tr>\n" + "\n".join(rows) + "</table>") if rows else "<p>No mission failed.</p>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ttm mission sweep</title>
<style>body{{font-family:sans-serif;margin:2em}} pre{{background:#f4f4f4;padding:1em}}
table{{border-collapse:collapse}} td,th{{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}}
code{{white-space:nowrap}} img{{max-width:100%}}</style></head>
<body><h1>Mission sweep</h1>
<pre>{esc(summary(sweep, s))}</pre>
{figure}
<h2>Failed missions ({s.overall.n - s.overall.successes})</h2>
{table}
</body></html>
"""
