"""``ttm mission cleanup [--scene FILE | --random-scene SEED [--objects N]] [--demos PATH...] [--seed N]
[--record out.mp4|out.gif|DIR] [--camera both|overview|head] [--report run.html] [--tree-log run.jsonl]
[--viewer [--viewer-exit]] [--json | --quiet] [--skip-missing] [--concurrent]``: run the clean-up mission on the
simulated robot.

Learns the temporal task model from the demonstrations (default: the 9 synthetic and the human one, which
weighs 9), infers the constraints, prints the plan, builds the behaviour tree and runs it on the MuJoCo
robot, headless (``--concurrent``: two independent subtasks at once, one per arm, each move claiming the space
its arm sweeps so that the arms never meet). Prints the tree whenever it changes and a summary (``--quiet``: the summary only;
``--json``: one JSON document). Exit code 0 when the mission succeeded, 1 when it failed, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

from tasks.cleanup.record import CAMERAS, GL_FIX, start_error
from tasks.cli import UsageError

def register(sub: argparse._SubParsersAction) -> None:
    from tasks.sweep.command import register as register_sweep

    missions = sub.add_parser("mission", help="run a mission on the simulated bimanual robot, or a sweep of many",
                              description="run a mission on the simulated bimanual robot, or a sweep of many"
                              ).add_subparsers(dest="mission", required=True, metavar="MISSION")
    p = missions.add_parser("cleanup", help="the clean-up mission (the paper's Section V-C)",
                            description=__doc__.split(":", 1)[1].strip())
    p.add_argument("--scene", metavar="FILE", help="scene JSON (default: the paper's clean-up scene)")
    p.add_argument("--demos", nargs="+", metavar="PATH", help="demonstration files or folders (default: the clean-up demonstrations)")
    p.add_argument("--random-scene", type=int, metavar="SEED",
                   help="a random scene of this seed with its own demonstrations (tasks.cleanup.random_scene)")
    p.add_argument("--objects", type=int, metavar="N", help="objects of the --random-scene (1-10; default: 2-10 drawn from SEED)")
    p.add_argument("--seed", type=int, help="jitter the object poses by up to 1 cm with this seed")
    p.add_argument("--record", metavar="OUT", help="film the run headless: out.gif, out.mp4 or a folder of PNG frames "
                   "(a folder is filled beside it and swapped in at the end)")
    p.add_argument("--camera", choices=CAMERAS, default="both",
                   help="what --record films: the overview with the head camera inset (both, the default), or one camera")
    p.add_argument("--report", metavar="run.html", help="write a self-contained HTML page to debug the run in a browser: "
                   "attempts per arm, the tree at any tick, both cameras, the learned structure")
    p.add_argument("--tree-log", metavar="run.jsonl", help="write the behaviour tree's tick log (JSON lines; "
                   "replay it with 'ttm tree show' or 'ttm report')")
    p.add_argument("--viewer", action="store_true", help="watch in MuJoCo's passive viewer at real time (needs a display; "
                   "the window stays open after the end until you close it)")
    p.add_argument("--viewer-exit", action="store_true", help="with --viewer: close the window as soon as the mission ends")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print one JSON document instead of the plan, trees and summary")
    out.add_argument("--quiet", action="store_true", help="print only the summary")
    p.add_argument("--skip-missing", action="store_true",
                   help="leave out the subtasks of objects the scene lacks (default: refuse such demonstrations)")
    p.add_argument("--concurrent", action="store_true",
                   help="run two independent subtasks at once, one per arm (each arm's moves wait while the other arm is in their way)")
    p.set_defaults(run=run)
    register_sweep(missions)


class _Viewer:
    """MuJoCo's passive viewer on the overview camera, paced at real time, with the running subtask and the
    selector's last event as a text overlay (call it after every tick)."""

    def __init__(self, robot, timeline):
        import mujoco
        import mujoco.viewer

        self.timeline, self.mujoco = timeline, mujoco
        with warnings.catch_warnings(record=True) as said:  # GLFW's complaints, folded into the one line below
            warnings.simplefilter("always")
            try:
                import glfw

                if not glfw.init():  # checked here: inside launch_passive's thread a failure would hang or vanish
                    raise RuntimeError("could not initialize GLFW")
                self.handle = mujoco.viewer.launch_passive(robot.model, robot.data, show_left_ui=False, show_right_ui=False)
            except Exception as e:  # noqa: BLE001 -- GLFW reports a display it cannot open in several ways
                raise UsageError(f"--viewer: cannot open a window on DISPLAY={os.environ.get('DISPLAY', '')} "
                                 f"({start_error(e, said)}); run it under a virtual display: xvfb-run -a ttm mission "
                                 "cleanup --viewer, or film headless with --record") from None
        with self.handle.lock():
            self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            self.handle.cam.fixedcamid = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_CAMERA, "overview")
        self.wall0, self.sim0 = time.perf_counter(), robot.time

    def __call__(self, robot) -> None:
        if self.timeline.events:
            now, latest = self.timeline.caption(robot.time - self.sim0)
            self.handle.set_texts((self.mujoco.mjtFontScale.mjFONTSCALE_150, self.mujoco.mjtGridPos.mjGRID_TOPLEFT, now.strip(), latest))
        self.handle.sync()
        ahead = (robot.time - self.sim0) - (time.perf_counter() - self.wall0)
        if ahead > 0:
            time.sleep(ahead)

    def wait(self) -> None:
        """Keep the window open until the user closes it."""
        while self.handle.is_running():
            time.sleep(0.05)

    def close(self, timeout: float = 5.0) -> None:
        """Close the viewer and wait for its window to go: exiting while GLFW still tears it down
        crashes the process (MuJoCo issue #790; seen here under Xvfb, where a short grace after the viewer
        stops running avoids it)."""
        self.handle.close()
        deadline = time.perf_counter() + timeout
        while self.handle.is_running() and time.perf_counter() < deadline:
            time.sleep(0.01)
        time.sleep(0.2)


def plan(structure) -> str:
    """The plan the mission is about to run: subtasks in the order they are tried, their actions, the order between them."""
    lines = [f"plan: {len(structure.subtasks)} subtasks, tried in this order where the constraints allow"]
    for s in structure.subtasks:
        threads = " | ".join(" -> ".join(t) for t in s.threads)
        lines.append(f"  {s.id} {s.name} ({s.kind}): {threads}")
    order = [f"{a} before {b}" for a, b in structure.precedence_graph(names=True).edges]
    lines.append(f"order: {', '.join(order) if order else 'none: any order'}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.viewer_exit and not args.viewer:
        raise UsageError("--viewer-exit needs --viewer")
    if args.viewer and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise UsageError("--viewer needs a display and none is set (DISPLAY); run it under xvfb-run -a, "
                         "or use --record to film headless")
    if not args.viewer:
        os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is first imported, just below
    try:
        import mujoco  # noqa: F401 -- an unknown MUJOCO_GL fails right here
    except (RuntimeError, ImportError, OSError) as e:
        raise UsageError(f"cannot load MuJoCo with MUJOCO_GL={os.environ.get('MUJOCO_GL', '')} ({start_error(e)}); "
                         f"{GL_FIX}") from None

    from bt_nodes import TreeBuildError
    from bt_nodes.display import text
    from robot_sim.robot import Robot
    from robot_sim.scene import SceneError, load_scene
    from tasks.cleanup import DEMONSTRATIONS, SCENE, random_scene
    from tasks.cleanup.arena import cleanup_world
    from tasks.cleanup.doable import MissingObjects, NothingToDo
    from tasks.cleanup.mission import jitter, run_mission
    from tasks.cleanup.record import Recorder
    from tasks.report.page import Report, ReportFrames, structure_dict
    from tasks.report.timeline import Timeline
    from ttm.demonstration import check_distinct, load_demonstrations
    from ttm.errors import InputError
    from ttm.files import check_output, write_atomic

    inputs = [args.scene or SCENE, *(args.demos or [DEMONSTRATIONS])]
    film = args.record if args.record and args.record.lower().endswith((".gif", ".mp4")) else None
    for flag, path in (("--tree-log", args.tree_log), ("--report", args.report), ("--record", film)):
        if path:  # refused before the run, not after it
            check_output(path, flag, inputs)
    if args.report and not args.report.lower().endswith((".html", ".htm")):
        raise UsageError(f"--report {args.report}: give an .html file")
    if args.report and not os.path.isdir(os.path.dirname(os.path.abspath(args.report))):
        raise UsageError(f"--report {args.report}: the folder {os.path.dirname(args.report)} does not exist")
    if args.random_scene is not None and args.scene:
        raise UsageError("give either --scene or --random-scene")
    if args.objects is not None and args.random_scene is None:
        raise UsageError("--objects needs --random-scene SEED")
    generated = None
    if args.random_scene is not None:
        try:
            generated = random_scene(args.random_scene, args.objects)
        except ValueError as e:
            raise UsageError(str(e)) from None
    if args.demos:
        check_distinct(args.demos)  # a file given twice would count twice
    if args.demos or generated is None:
        demos = [d for path in (args.demos or [DEMONSTRATIONS]) for d in load_demonstrations(path)]
    else:
        demos = list(generated.demonstrations)
    if not demos:
        raise UsageError(f"--demos {' '.join(args.demos)}: no demonstrations found")
    timeline = Timeline()
    report = Report() if args.report else None
    recorder = Recorder(args.record, camera=args.camera, timeline=timeline) if args.record else None
    try:
        scene = jitter(generated.scene if generated else load_scene(args.scene or SCENE), args.seed)
        robot = Robot(cleanup_world(scene))  # building the world checks the object names against the robot's
    except SceneError as e:
        raise InputError(str(e)) from None
    frames = ReportFrames(flag=f"--report {args.report}") if report else None
    callbacks = [c for c in (recorder, frames) if c is not None]
    for c in callbacks:  # OpenGL starts now: a backend that cannot is one line before the run, not a traceback after it
        c.open(robot)
    viewer = _Viewer(robot, timeline) if args.viewer else None
    if viewer:
        callbacks.append(viewer)

    def on_tick(r) -> None:
        for c in callbacks:
            c(r)

    def on_record(record) -> None:
        timeline.add(record)
        if report:
            report.add(record)

    def on_tree_change(root) -> None:
        print(f"--- t = {robot.time:.2f} s ---\n{text(root)}", flush=True)

    verbose = not (args.json or args.quiet)
    try:
        result = run_mission(scene, demos, robot=robot, tree_log=args.tree_log, on_tick=on_tick if callbacks else None,
                             on_record=on_record if recorder or viewer or report else None, on_tree_change=on_tree_change if verbose else None,
                             on_plan=(lambda s: print(plan(s), flush=True)) if verbose else None,
                             skip_missing=args.skip_missing, concurrent=args.concurrent)
    except TreeBuildError as e:
        raise InputError(f"{', '.join(map(str, args.demos or [DEMONSTRATIONS]))}: {e}") from None
    except (MissingObjects, NothingToDo) as e:  # name both: either may be the wrong one
        raise InputError(f"{', '.join(map(str, args.demos or [DEMONSTRATIONS]))} in {args.scene or SCENE}: {e}") from None
    except BaseException:
        if recorder:
            recorder.abort()
        raise
    finally:
        if viewer is not None and (args.viewer_exit or sys.exc_info()[0] is not None):
            viewer.close()
        if frames:
            frames.close()
    written = recorder.write() if recorder else None
    if report:
        summary = {k: v for k, v in result.to_dict().items() if k != "attempts"} | {"ticks": result.ticks}
        write_atomic(args.report, report.html(summary, structure_dict(result.structure), frames.frames if frames else [],
                                              title=f"ttm mission cleanup: {'SUCCEEDED' if result.success else 'FAILED'}"))
    if args.json:
        doc = result.to_dict()
        if generated is not None:
            doc["random_scene"] = generated.summary()
        print(json.dumps(doc, indent=2))
    else:
        if generated is not None:
            print(f"random scene {generated.seed}: {json.dumps(generated.summary())}")
        print(_summary(result))
        if written:
            print(f"recorded {recorder.count} frames to {written}")
        if args.tree_log:
            print(f"tick log: {args.tree_log} ({result.ticks} ticks)")
        if args.report:
            print(f"report: {args.report} (open it in a browser)")
    if viewer is not None and not args.viewer_exit:
        print("the viewer stays open: close its window to exit", file=sys.stderr, flush=True)
        try:
            viewer.wait()
        finally:  # also on Ctrl-C or SIGTERM: a viewer left to atexit hangs the exit
            viewer.close()
    return 0 if result.success else 1


def _summary(result) -> str:
    lines = ["", f"mission {'SUCCEEDED' if result.success else 'FAILED'}: {result.message}", "attempts:"]
    for a in result.attempts:
        why = f" ({a.reason})" if a.reason else ""
        lines.append(f"  {a.sim_time:6.2f} s  {a.subtask:<14} {a.hand or '-':<6} {a.status}{why}")
    lines += [
        f"completed: {', '.join(result.completed) or 'nothing'}",
        f"in the box: {', '.join(result.objects_in_box) or 'nothing'}",
        f"constraint violations: {', '.join(result.constraint_violations) or 'none'}",
        f"simulated {result.sim_time_s:.2f} s in {result.wall_time_s:.2f} s wall ({result.sim_time_s / max(result.wall_time_s, 1e-9):.1f}x real time)",
    ]
    return "\n".join(lines)
