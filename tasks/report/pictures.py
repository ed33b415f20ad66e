"""``python -m tasks.report.pictures [DOCS]``: the README's pictures of the default clean-up mission.

Writes ``DOCS/cleanup_strip.png`` (a panel at each of the selector's events, captioned by what happened),
``DOCS/cleanup.gif`` (the run at three times real speed, the head camera inset) and ``DOCS/report.png``
(a screenshot of the report page at the cereal bars' deferral, taken by headless Chromium; skipped with a
note where Chromium is missing). ``DOCS`` defaults to ``docs/``.
"""

from __future__ import annotations

import os
import pathlib
import sys
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")


def film(docs: pathlib.Path) -> list[pathlib.Path]:
    """The strip and the GIF of the default mission."""
    from robot_sim.scene import load_scene
    from tasks.cleanup import DEMONSTRATIONS, SCENE
    from tasks.cleanup.mission import run_mission
    from tasks.cleanup.record import Recorder, frame_strip, strip_moments
    from tasks.report.timeline import Timeline
    from ttm.demonstration import load_demonstrations

    timeline = Timeline()
    recorder = Recorder(docs / "cleanup.gif", fps=5, speed=3, width=320, height=240, timeline=timeline)
    run_mission(load_scene(SCENE), load_demonstrations(DEMONSTRATIONS), on_tick=recorder, on_record=timeline.add)
    gif = recorder.write()
    return [frame_strip(recorder, strip_moments(timeline), docs / "cleanup_strip.png"), gif]


def screenshot(docs: pathlib.Path) -> pathlib.Path:
    """The report page of the default mission, shown at the cereal bars' deferral."""
    from tasks.cli import main
    from tasks.report.browser import chromium
    from ttm.files import write_atomic

    with tempfile.TemporaryDirectory() as tmp:
        page = pathlib.Path(tmp) / "run.html"
        if main(["mission", "cleanup", "--report", str(page), "--quiet"]) != 0:
            raise RuntimeError("the default mission failed")
        driver = chromium(1400, 1250)
        try:
            driver.get(page.as_uri())
            png = driver.get_screenshot_as_png()
        finally:
            driver.quit()
    write_atomic(docs / "report.png", png)
    return docs / "report.png"


def main(argv: list[str] | None = None) -> int:
    from tasks.report.browser import missing

    docs = pathlib.Path((argv if argv is not None else sys.argv[1:])[0] if (argv or sys.argv[1:]) else "docs")
    written = film(docs)
    why = missing()
    if why:
        print(f"report screenshot skipped: {why}", file=sys.stderr)
    else:
        written.append(screenshot(docs))
    print("\n".join(map(str, written)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
