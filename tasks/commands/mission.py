"""``ttm mission cleanup [--scene FILE | --random-scene SEED [--objects N]] [--demos PATH...] [--seed N]
[--record out.mp4|out.gif|DIR] [--tree-log run.jsonl] [--viewer] [--json] [--skip-missing]``: run the clean-up
mission on the simulated robot.

Learns the temporal task model from the demonstrations (default: the 9 synthetic and the human one, which
weighs 9), infers the constraints, builds the behaviour tree and runs it on the MuJoCo robot, headless.
Prints the tree whenever it changes and a summary (or, with ``--json``, one JSON document). Exit code 0
when the mission succeeded, 1 when it failed, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import time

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
    p.add_argument("--record", metavar="OUT", help="render the run headless: out.gif, out.mp4 or a folder of PNG frames")
    p.add_argument("--tree-log", metavar="run.jsonl", help="write the behaviour tree's tick log (JSON lines)")
    p.add_argument("--viewer", action="store_true", help="watch in MuJoCo's passive viewer (needs a display)")
    p.add_argument("--json", action="store_true", help="print one JSON document instead of trees and a summary")
    p.add_argument("--skip-missing", action="store_true",
                   help="leave out the subtasks of objects the scene lacks (default: refuse such demonstrations)")
    p.set_defaults(run=run)
    register_sweep(missions)


def _viewer(robot):
    """A tick callback that shows the run in MuJoCo's passive viewer at real time."""
    import mujoco.viewer

    viewer = mujoco.viewer.launch_passive(robot.model, robot.data)
    wall0, sim0 = time.perf_counter(), robot.time

    def sync(r) -> None:
        viewer.sync()
        ahead = (r.time - sim0) - (time.perf_counter() - wall0)
        if ahead > 0:
            time.sleep(ahead)

    return viewer, sync


def _close(viewer, timeout: float = 5.0) -> None:
    """Close the viewer and wait for its window to go: exiting while GLFW still tears it down
    crashes the process (MuJoCo issue #790; seen here under Xvfb, where a short grace after the viewer
    stops running avoids it)."""
    viewer.close()
    deadline = time.perf_counter() + timeout
    while viewer.is_running() and time.perf_counter() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)


def run(args: argparse.Namespace) -> int:
    if args.viewer and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise UsageError("--viewer needs a display and none is set (DISPLAY); use --record to render headless")
    if not args.viewer:
        os.environ.setdefault("MUJOCO_GL", "egl")  # read when mujoco is first imported, just below

    from bt_nodes import TreeBuildError
    from bt_nodes.display import text
    from robot_sim.robot import Robot
    from robot_sim.scene import SceneError, load_scene
    from robot_sim.world import World
    from tasks.cleanup import DEMONSTRATIONS, SCENE, random_scene
    from tasks.cleanup.doable import MissingObjects, NothingToDo
    from tasks.cleanup.mission import jitter, run_mission
    from tasks.cleanup.record import Recorder
    from ttm.demonstration import check_distinct, load_demonstrations
    from ttm.errors import InputError
    from ttm.files import check_output

    if args.tree_log:  # refused before the run, not after it
        check_output(args.tree_log, "--tree-log", [args.scene or SCENE, *(args.demos or [DEMONSTRATIONS])])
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
    recorder = Recorder(args.record) if args.record else None
    try:
        scene = jitter(generated.scene if generated else load_scene(args.scene or SCENE), args.seed)
        robot = Robot(World(scene))  # building the world checks the object names against the robot's
    except SceneError as e:
        raise InputError(str(e)) from None
    callbacks = [recorder] if recorder else []
    viewer = None
    if args.viewer:
        viewer, sync = _viewer(robot)
        callbacks.append(sync)

    def on_tick(r) -> None:
        for c in callbacks:
            c(r)

    def on_tree_change(root) -> None:
        print(f"--- t = {robot.time:.2f} s ---\n{text(root)}", flush=True)

    try:
        result = run_mission(scene, demos, robot=robot, tree_log=args.tree_log, on_tick=on_tick if callbacks else None,
                             on_tree_change=None if args.json else on_tree_change, skip_missing=args.skip_missing)
    except TreeBuildError as e:
        raise InputError(f"{', '.join(map(str, args.demos or [DEMONSTRATIONS]))}: {e}") from None
    except (MissingObjects, NothingToDo) as e:  # name both: either may be the wrong one
        raise InputError(f"{', '.join(map(str, args.demos or [DEMONSTRATIONS]))} in {args.scene or SCENE}: {e}") from None
    finally:
        if viewer is not None:
            _close(viewer)
    written = recorder.write() if recorder else None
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
            print(f"recorded {len(recorder.frames)} frames to {written}")
        if args.tree_log:
            print(f"tick log: {args.tree_log} ({result.ticks} ticks)")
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
