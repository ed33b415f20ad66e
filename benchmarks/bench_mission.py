"""The clean-up mission headless: wall time, real-time factor, control-loop cost against bare physics, jitter sweep.

Random scenes (:func:`tasks.cleanup.random_scene`): 200 seeds (1000-1199, not the 0-99 the robot was
tuned on) with 2-8 objects each (the count drawn from the seed), run on 2 processes, the success rate and
every failure by reason and seed; and the wall time of 10-object missions.

The control loop (behaviour-tree ticks, skill state machines, IK, perception, contact checks and the
physics they drive) is timed alone and divided by the wall time of bare ``mj_step`` over the same
simulated time: the mission's actuator commands replayed tick by tick on a fresh world, so that the
physics does the same work (the replay ends with the same objects in the box). The cost of stepping the
resting scene for as long is reported too. Times are the best of several runs (the machine is shared). The full run also renders the pictures of the README:
``docs/cleanup_strip.png`` (key moments) and ``docs/cleanup.gif`` (the whole run, three times real time).
"""

from __future__ import annotations

import pathlib
import time

import mujoco
import numpy as np

from benchmarks import Row
from robot_sim.scene import load_scene
from tasks.cleanup import DEMONSTRATIONS, SCENE, random_scene
from tasks.cleanup.arena import cleanup_world
from tasks.cleanup.mission import jitter, run_mission
from ttm.demonstration import load_demonstrations

DOCS = pathlib.Path(__file__).parents[1] / "docs"


def _replay(scene, commands: list[tuple[float, np.ndarray]]) -> tuple[float, list[str]]:
    """Wall seconds of bare mj_step replaying ``(time, ctrl)`` per tick on a fresh world; and what ends in the box."""
    world = cleanup_world(scene)
    model, data = world.model, world.data
    start = time.perf_counter()
    for t, ctrl in commands:
        n = round((t - data.time) / model.opt.timestep)
        if n > 0:
            data.ctrl[:] = ctrl
            mujoco.mj_step(model, data, n)
    return time.perf_counter() - start, world.objects_in_box()


def _resting(scene, seconds: float) -> float:
    """Wall seconds of bare mj_step calls over ``seconds`` simulated seconds of the scene at rest."""
    world = cleanup_world(scene)
    steps = round(seconds / world.model.opt.timestep)
    start = time.perf_counter()
    world.step(steps)
    return time.perf_counter() - start


def _pictures() -> list[str]:
    from tasks.report.pictures import film

    return [str(p.relative_to(DOCS.parent)) for p in film(DOCS)]


#: Random scenes of the sweep (seeds the robot was not tuned on: tuning used 0-99), their object counts,
#: and the processes they run on.
RANDOM_SEEDS = range(1000, 1200)
RANDOM_OBJECTS = (2, 8)
RANDOM_WORKERS = 2
#: 10-object missions timed (seeds outside the tuning range; 1002 has no layout of 10 objects).
TEN_OBJECT_SEEDS = (1000, 1001, 1003)


def _random_mission(_shared, seed: int) -> tuple[int, int, bool, str]:
    """(seed, objects, success, first real failure or the selector's message) of one random mission."""
    import random

    from robot_sim.reasons import is_wait

    n = random.Random(seed).randint(*RANDOM_OBJECTS)
    rs = random_scene(seed, objects=n)
    result = run_mission(rs.scene, rs.demonstrations)
    real = [a.reason for a in result.attempts if a.status == "failure" and not is_wait(a.reason)]
    return seed, n, result.success, "" if result.success else (real[0] if real else result.message)


def random_sweep(seeds: range, workers: int = RANDOM_WORKERS) -> tuple[int, list[tuple[int, int, str]]]:
    """Missions on random scenes: how many succeeded, and (seed, objects, first real failure or message) of
    each that did not, in seed order."""
    from ttm.parallel import LocalExecutor

    runs = sorted(o.value for o in LocalExecutor(workers=workers, batch=1).map(_random_mission, None, list(seeds)))
    return sum(ok for _, _, ok, _ in runs), [(seed, n, why) for seed, n, ok, why in runs if not ok]


def run(quick: bool) -> list[Row]:
    scene, demos = load_scene(SCENE), load_demonstrations(DEMONSTRATIONS)
    repeats = 1 if quick else 3
    runs = []
    for _ in range(repeats):
        commands: list[tuple[float, np.ndarray]] = []
        runs.append((run_mission(scene, demos, on_tick=lambda r: commands.append((r.time, r.data.ctrl.copy()))), commands))
    mission = min((r for r, _ in runs), key=lambda r: r.loop_wall_s)
    replays = [_replay(scene, c) for _, c in runs]
    bare = min(t for t, _ in replays)
    resting = min(_resting(scene, mission.sim_time_s) for _ in range(repeats))
    overhead = mission.loop_wall_s / bare
    seeds = range(5 if quick else 20)
    succeeded = sum(run_mission(jitter(scene, s), demos).success for s in seeds)
    rows = [
        Row("mission wall time (default demos)", f"{mission.wall_time_s:.2f} s", "< 10 s", mission.wall_time_s < 10),
        Row("simulated time", f"{mission.sim_time_s:.1f} s ({mission.ticks} ticks)", "", None),
        Row("real-time factor", f"{mission.sim_time_s / mission.wall_time_s:.1f}x", "", None),
        Row("control loop / bare mj_step (replay)", f"{overhead:.2f}x ({mission.loop_wall_s:.2f} / {bare:.2f} s)", "<= 3x", overhead <= 3),
        Row("control loop / resting scene", f"{mission.loop_wall_s / resting:.2f}x (bare {resting:.2f} s)", "", None),
        Row("replay ends like the mission", ", ".join(replays[0][1]), "all 3 in box", set(replays[0][1]) == set(scene.names)),
        Row(f"jittered missions (+-1 cm, {len(seeds)} seeds)", f"{succeeded}/{len(seeds)} succeeded", "all", succeeded == len(seeds)),
        Row("mission outcome", "success" if mission.success else f"FAILED: {mission.message}", "success", mission.success),
    ]
    seeds = RANDOM_SEEDS[:10] if quick else RANDOM_SEEDS
    ok, failures = random_sweep(seeds)
    rows.append(Row(f"random scenes, {RANDOM_OBJECTS[0]}-{RANDOM_OBJECTS[1]} objects (seeds {seeds[0]}-{seeds[-1]}, {RANDOM_WORKERS} processes)",
                    f"{ok}/{len(seeds)} ({100 * ok / len(seeds):.0f}%)", ">= 98%", ok >= 0.98 * len(seeds)))
    by_reason: dict[str, list[str]] = {}
    for seed, n, reason in failures:
        by_reason.setdefault(reason.split(";")[0][:60], []).append(f"{seed}({n})")
    for reason, where in sorted(by_reason.items(), key=lambda kv: -len(kv[1])):
        rows.append(Row(f"  failed: {reason}", f"{len(where)}: seeds {' '.join(where)}", "", None))
    for seed in TEN_OBJECT_SEEDS[:1] if quick else TEN_OBJECT_SEEDS:
        ten = random_scene(seed, objects=10)
        big = min((run_mission(ten.scene, ten.demonstrations) for _ in range(repeats)), key=lambda r: r.wall_time_s)
        rows.append(Row(f"10-object random mission (seed {seed}) wall time", f"{big.wall_time_s:.2f} s ({'success' if big.success else 'failed'}, "
                        f"{big.sim_time_s:.0f} s simulated)", "< 10 s", big.wall_time_s < 10 and big.success))
    if not quick:
        rows.append(Row("pictures", ", ".join(_pictures()), "", None))
    return rows
