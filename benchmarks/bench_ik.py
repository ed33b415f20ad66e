"""The robot's IK (hand-written damped least squares, :mod:`robot_sim.ik`) against mink's QP-based
differential IK (``mink.solve_ik`` on ``daqp``, with configuration limits), on the same problems.

Three measures, each for both solvers:

* reach: random top-down grip-site targets over the table (the workspace the skills use), solved from the
  ready posture with the same tolerances (5 mm, 0.05 rad), iteration budget (150) and
  stopping rule (no 1 % progress in 20 iterations): the share reached,
  the mean position error of those reached, and the wall time per solve;
* control tick: the wall time of one IK step of the arm controller (one per arm per control tick);
* missions: random clean-up scenes (:func:`tasks.cleanup.random_scene`) run with each solver doing both
  the controller's steps and every reachability check (arm choice, skills, generator).

mink runs on a model of the one arm (the other arm and the fingers removed), so that its QP has the arm's 7
joints, as the DLS has. It is swapped in by replacing :func:`robot_sim.ik.solve` and
:func:`robot_sim.ik.step_towards` for the measurement only.
"""

from __future__ import annotations

import contextlib
import functools
import random
import time

import mujoco
import numpy as np

from benchmarks import Row
from robot_sim import ik
from robot_sim.arm import ArmIndex
from robot_sim.control import top_down
from robot_sim.reach import ReachModel

#: Seeds of the mission comparison (not the ones the robot was tuned on, 0-99).
MISSION_SEEDS = range(2000, 2020)


@functools.lru_cache(maxsize=8)
def _arm_model(side: str, base: tuple[float, float, float]) -> mujoco.MjModel:
    """The robot with only the ``side`` arm's 7 joints (the other arm, the fingers and actuators removed)."""
    from robot_sim.world import ROBOT_XML

    spec = mujoco.MjSpec.from_file(str(ROBOT_XML))
    spec.body("torso").pos = list(base)
    for element in [*spec.actuators, *spec.keys]:
        spec.delete(element)
    spec.delete(spec.body(("l" if side == "right" else "r") + "_shoulder"))
    for finger in ("finger_l", "finger_r"):
        spec.delete(spec.joint(side[0] + "_" + finger))
    return spec.compile()


class _Mink:
    """mink's differential IK for one arm: a frame task on the grip site, a small posture task (the ready
    posture, as the DLS's null-space pull), configuration limits, a step of at most ``ik.MAX_STEP`` per joint."""

    def __init__(self, model: mujoco.MjModel, arm: ArmIndex):
        import mink

        self.mink = mink
        base = tuple(float(v) for v in model.body("torso").pos)
        self.model = _arm_model(arm.side, base)
        self.site = self.model.site(arm.side[0] + "_grip").id
        self.configuration = mink.Configuration(self.model)
        self.frame = mink.FrameTask(arm.side[0] + "_grip", "site", position_cost=1.0, orientation_cost=1.0, lm_damping=ik.DAMPING)
        self.posture = mink.PostureTask(self.model, cost=ik.POSTURE_GAIN * 0.1)
        self.posture.set_target(arm.rest)
        self.limits = [mink.ConfigurationLimit(self.model), mink.VelocityLimit(self.model, {
            self.model.joint(j).name: ik.MAX_STEP for j in range(self.model.njnt)})]

    def step(self, q: np.ndarray, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One QP step from ``q``: the new angles and the 6-vector error before the step."""
        mink = self.mink
        self.configuration.update(q)
        err = ik.pose_error(self.configuration.data, self.site, pos, rot)
        self.frame.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rot), pos))
        velocity = mink.solve_ik(self.configuration, [self.frame, self.posture], 1.0, "daqp", damping=1e-6, limits=self.limits)
        return q + velocity, err


_solvers: dict[tuple[int, str], _Mink] = {}


def _mink(model: mujoco.MjModel, arm: ArmIndex) -> _Mink:
    key = (id(model), arm.side)
    if key not in _solvers:
        _solvers[key] = _Mink(model, arm)
    return _solvers[key]


def mink_step_towards(model, scratch, arm, q, pos, rot):
    """:func:`robot_sim.ik.step_towards` by mink."""
    return _mink(model, arm).step(q, pos, rot)


def mink_solve(model, scratch, arm, q0, pos, rot, iterations: int = 150) -> ik.IKResult:
    """:func:`robot_sim.ik.solve` by mink: the same stopping rule and budget."""
    solver = _mink(model, arm)
    q = np.asarray(q0, float).copy()
    history: list[float] = []
    for _ in range(iterations):
        q_next, err = solver.step(q, pos, rot)
        if np.linalg.norm(err[:3]) < 5e-4 and np.linalg.norm(err[3:]) < 5e-3:
            break
        history.append(float(np.linalg.norm(err)))
        if len(history) > ik.STALL_ITERATIONS and history[-1] > 0.99 * history[-1 - ik.STALL_ITERATIONS]:
            break
        q = np.clip(q_next, arm.lower, arm.upper)
    solver.configuration.update(q)
    err = ik.pose_error(solver.configuration.data, solver.site, pos, rot)
    return ik.IKResult(q=q, position_error=float(np.linalg.norm(err[:3])), rotation_error=float(np.linalg.norm(err[3:])))


@contextlib.contextmanager
def using_mink():
    """Within the block, every IK solve and controller step is mink's."""
    saved = ik.solve, ik.step_towards
    ik.solve, ik.step_towards = mink_solve, mink_step_towards
    try:
        yield
    finally:
        ik.solve, ik.step_towards = saved


@contextlib.contextmanager
def _timed_steps(record: list[float]):
    """Within the block, the wall time of every controller IK step is appended to ``record``."""
    step = ik.step_towards

    def timed(*args):
        start = time.perf_counter()
        out = step(*args)
        record.append(time.perf_counter() - start)
        return out

    ik.step_towards = timed
    try:
        yield
    finally:
        ik.step_towards = step


def _targets(n: int, seed: int = 7) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Random top-down targets over the table at heights from the table top to 35 cm above it."""
    rng = np.random.default_rng(seed)
    return [(("right", "left")[k % 2], np.array([rng.uniform(0.15, 0.85), rng.uniform(-0.6, 0.6), rng.uniform(0.76, 1.10)]),
             top_down(rng.uniform(-np.pi, np.pi))) for k in range(n)]


def _reach(targets) -> tuple[float, float, float]:
    """Share reached, mean position error (mm) of those reached, ms per solve."""
    model = ReachModel()
    reached, errors, start = 0, [], time.perf_counter()
    for side, pos, rot in targets:
        arm = model.arms[side]
        result = ik.solve(model.model, model.scratch, arm, arm.rest, pos, rot)
        if result.converged():
            reached += 1
            errors.append(result.position_error)
    elapsed = time.perf_counter() - start
    return reached / len(targets), 1000 * float(np.mean(errors)) if errors else float("nan"), 1000 * elapsed / len(targets)


def _missions(seeds) -> tuple[int, float, list[float]]:
    """Missions that succeeded, their total wall time, and the wall time of every controller IK step."""
    from tasks.cleanup import random_scene
    from tasks.cleanup.mission import run_mission

    ok, wall, steps = 0, 0.0, []
    with _timed_steps(steps):
        for seed in seeds:
            scene = random_scene(seed, objects=random.Random(seed).randint(2, 8))
            result = run_mission(scene.scene, scene.demonstrations)
            ok += result.success
            wall += result.wall_time_s
    return ok, wall, steps


def run(quick: bool) -> list[Row]:
    targets = _targets(60 if quick else 400)
    seeds = MISSION_SEEDS[: 3 if quick else len(MISSION_SEEDS)]
    figures = {}
    solvers = [("DLS", contextlib.nullcontext), ("mink", using_mink)]
    try:
        import mink  # noqa: F401  (optional: only this comparison needs it)
    except ImportError:
        solvers.pop()
    for name, context in solvers:
        with context():
            share, error, per_solve = _reach(targets)
            ok, wall, steps = _missions(seeds)
        figures[name] = (share, error, per_solve, ok, wall, 1e6 * float(np.median(steps)))
    rows = []
    for name, (share, error, per_solve, ok, wall, tick) in figures.items():
        rows += [
            Row(f"{name}: table targets reached ({len(targets)}, from the ready posture)", f"{100 * share:.1f}% (mean error {error:.2f} mm)", "", None),
            Row(f"{name}: wall time per solve", f"{per_solve:.2f} ms", "", None),
            Row(f"{name}: wall time per controller IK step (median)", f"{tick:.0f} us", "", None),
            Row(f"{name}: random missions ({len(seeds)} seeds from {seeds[0]})", f"{ok}/{len(seeds)} succeeded, {wall:.1f} s wall", "", None),
        ]
    if len(solvers) == 1:
        rows.append(Row("mink", "not measured: mink is not installed (pip install mink daqp)", "", None))
    return rows
