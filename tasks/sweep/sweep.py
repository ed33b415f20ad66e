"""A mission sweep: the plan (which missions), running them through an executor, and the ``ttm-sweep/1`` file.

Every mission is fixed by the sweep's seed and its index: mission ``i`` of seed ``s`` draws its scene seed
and object count from ``numpy.random.default_rng([s, i])``, so it is the same mission whichever process,
worker or cluster node runs it, and ``ttm mission cleanup --random-scene SEED --objects N`` re-runs it alone.
Over a folder of scene files (``--scene-dir``) each file is run once as it is or, when a number of
missions is asked for, the files in turn, each jittered (up to 1 cm) with the mission's seed, as
``ttm mission cleanup --scene FILE --seed SEED`` does.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import shlex
import time
import traceback
import typing
from dataclasses import dataclass

import numpy as np

from robot_sim.scene import Scene, SceneError, load_scene
from ttm.demonstration import Demonstration, load_demonstrations
from ttm.errors import InputError
from ttm.files import Invalid, array, at, fields, name, number, read_json, shown, write_atomic
from ttm.parallel import Executor

FORMAT = "ttm-sweep/1"
#: Object counts of random scenes when ``--objects`` is not given (the generator's own range).
OBJECTS = (2, 10)
#: Missions of random scenes when ``--scenes`` is not given.
SCENES = 100


@dataclass(frozen=True)
class Parameters:
    """What the sweep was asked to do (the command line, normalised).

    Attributes:
        scenes: missions; over scene files without ``--scenes``, the number of files.
        objects: (min, max) object count of random scenes, None over scene files.
        seed: fixes every mission (see the module docstring).
        scene_dir: the folder of scene files, None for random scenes.
        demos: the demonstrations every mission learns from, None for each scene's own.
        concurrent: missions run with both arms at once (``ttm mission cleanup --concurrent``).
        engine: what ran the missions (``"1 process"``, ``"2 workers"``, ``"ray local"``, ``"ray auto"``).
    """

    scenes: int
    objects: tuple[int, int] | None = OBJECTS
    seed: int = 0
    scene_dir: str | None = None
    demos: str | None = None
    concurrent: bool = False
    engine: str = "1 process"


@dataclass(frozen=True)
class MissionSpec:
    """One mission of the sweep: a random scene (``scene_file`` None) or a scene file jittered by ``seed``
    (None: as it is)."""

    index: int
    seed: int | None
    objects: int | None = None
    scene_file: str | None = None


@dataclass(frozen=True)
class Inputs:
    """What every worker needs, sent once: the scene files' scenes and demonstrations, by file.

    Attributes:
        scenes: the scene of each scene file.
        demonstrations: per scene file, or under ``""`` the ``--demos`` that replace every scene's own.
        demos, concurrent: see :class:`Parameters`.
    """

    scenes: dict[str, Scene]
    demonstrations: dict[str, tuple[Demonstration, ...]]
    demos: str | None = None
    concurrent: bool = False


@dataclass(frozen=True)
class Record:
    """One mission's outcome.

    Attributes:
        index: the mission's index in the sweep.
        seed: the random scene's seed, or the jitter seed of a scene file (None: not jittered).
        objects: objects in the scene.
        scene_file: the scene file, None for a random scene.
        scene: the scene's summary (``RandomScene.summary()``, or the file's names and stacks).
        mission: the mission's ``--json`` document (``MissionResult.to_dict()``); a mission that raised has
            ``success`` false and the message ``error: ...``.
        wall_time_s: wall-clock seconds for the scene and the mission.
        demos: the ``--demos`` the mission learned from (None: the scene's own).
        concurrent: the mission ran both arms at once.
    """

    index: int
    seed: int | None
    objects: int
    scene_file: str | None
    scene: dict[str, typing.Any]
    mission: dict[str, typing.Any]
    wall_time_s: float
    demos: str | None = None
    concurrent: bool = False

    @property
    def success(self) -> bool:
        return bool(self.mission.get("success"))

    @property
    def error(self) -> bool:
        """The mission raised or was lost (not a failure of the robot: of the software)."""
        return str(self.mission.get("message", "")).startswith("error:")

    def outcome(self) -> dict[str, typing.Any]:
        """The record without its wall-clock times: what is the same whatever ran the mission."""
        doc = self.to_dict()
        del doc["wall_time_s"]
        doc["mission"] = {k: v for k, v in doc["mission"].items() if k != "wall_time_s"}
        return doc

    def rerun(self) -> str:
        """The command that runs this mission again, alone."""
        if self.scene_file is None:
            words = ["ttm", "mission", "cleanup", "--random-scene", str(self.seed), "--objects", str(self.objects)]
        else:
            words = ["ttm", "mission", "cleanup", "--scene", self.scene_file]
            if self.seed is not None:
                words += ["--seed", str(self.seed)]
            beside = pathlib.Path(self.scene_file).parent / "demonstrations"
            if self.demos is None and beside.is_dir():
                words += ["--demos", str(beside)]
        if self.demos is not None:
            words += ["--demos", self.demos]
        if self.concurrent:
            words.append("--concurrent")
        return shlex.join(words)

    def to_dict(self) -> dict[str, typing.Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class Sweep:
    """A finished sweep: :meth:`to_dict` is the ``ttm-sweep/1`` document.

    Attributes:
        parameters: what was asked.
        records: one per mission, in index order.
        retried: tasks the engine ran again after a worker died.
        wall_time_s: wall-clock seconds of the whole sweep.
    """

    parameters: Parameters
    records: tuple[Record, ...]
    retried: int = 0
    wall_time_s: float = 0.0

    def to_dict(self) -> dict[str, typing.Any]:
        params = dataclasses.asdict(self.parameters)
        params["objects"] = list(self.parameters.objects) if self.parameters.objects else None
        return {"format": FORMAT, "parameters": params, "retried_tasks": self.retried,
                "wall_time_s": round(self.wall_time_s, 3), "records": [r.to_dict() for r in self.records]}

    def save(self, path: str | pathlib.Path) -> None:
        """Write the ``ttm-sweep/1`` file atomically."""
        write_atomic(path, json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def from_dict(cls, doc: typing.Any, source: str = "<sweep>") -> "Sweep":
        """Read a ``ttm-sweep/1`` document.

        Raises:
            InputError: naming ``source`` and the first bad item.
        """
        with at(source):
            if not isinstance(doc, dict) or doc.get("format") != FORMAT:
                raise Invalid(f"not a {FORMAT} file (no \"format\": \"{FORMAT}\")")
            fields(doc, ("format", "parameters", "retried_tasks", "wall_time_s", "records"))
            retried = number(doc["retried_tasks"], "retried_tasks", 0, integer=True)
            wall = number(doc["wall_time_s"], "wall_time_s", 0)
            array(doc["records"], "records")
        with at(f"{source}: parameters"):
            p = fields(doc["parameters"], [f.name for f in dataclasses.fields(Parameters)])
            objects = p["objects"] if p["objects"] is None else tuple(
                number(x, "objects", 1, integer=True) for x in array(p["objects"], "objects", 2))
            params = Parameters(number(p["scenes"], "scenes", 0, integer=True), objects,
                                number(p["seed"], "seed", 0, integer=True), _text(p["scene_dir"], "scene_dir"),
                                _text(p["demos"], "demos"), _flag(p["concurrent"], "concurrent"),
                                name(p["engine"], "engine", spaces=True))
        records = []
        for i, r in enumerate(doc["records"]):
            with at(f"{source}: record {i}"):
                r = fields(r, [f.name for f in dataclasses.fields(Record)])
                for key in ("scene", "mission"):
                    if not isinstance(r[key], dict):
                        raise Invalid(f"{key} must be an object, got {shown(r[key])}")
                _flag(r["mission"].get("success"), "mission success")
                records.append(Record(
                    number(r["index"], "index", 0, integer=True),
                    None if r["seed"] is None else number(r["seed"], "seed", 0, integer=True),
                    number(r["objects"], "objects", 0, integer=True), _text(r["scene_file"], "scene_file"),
                    r["scene"], r["mission"], number(r["wall_time_s"], "wall_time_s", 0),
                    _text(r["demos"], "demos"), _flag(r["concurrent"], "concurrent")))
        return cls(params, tuple(records), retried, wall)

    @classmethod
    def load(cls, path: str | pathlib.Path) -> "Sweep":
        """Read a ``ttm-sweep/1`` file.

        Raises:
            InputError: naming the file and the first bad item.
        """
        return cls.from_dict(read_json(path, "the sweep"), str(path))


def _text(value: typing.Any, key: str) -> str | None:
    """A path or name, or None for null."""
    return None if value is None else name(value, key, spaces=True)


def _flag(value: typing.Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise Invalid(f"{key} must be true or false, got {shown(value)}")
    return value


# --------------------------------------------------------------------------------------------------
# Planning
# --------------------------------------------------------------------------------------------------


def mission_seed(seed: int, index: int, objects: tuple[int, int]) -> tuple[int, int]:
    """The scene seed and object count of mission ``index`` of a sweep with ``seed``."""
    rng = np.random.default_rng([seed, index])
    return int(rng.integers(2**31)), int(rng.integers(objects[0], objects[1] + 1))


def scene_files(folder: str | pathlib.Path) -> list[pathlib.Path]:
    """Every ``.json`` file in ``folder`` and its sub-folders, ``demonstrations`` folders aside, by path.

    Raises:
        InputError: when ``folder`` is not a folder or holds no scene file.
    """
    root = pathlib.Path(folder)
    if not root.is_dir():
        raise InputError(f"--scene-dir {folder}: not a folder")
    files = sorted(p for p in root.rglob("*.json") if "demonstrations" not in p.relative_to(root).parts[:-1])
    if not files:
        raise InputError(f"--scene-dir {folder}: no scene files (*.json) in it")
    return files


def _check_available(parameters: Parameters) -> None:
    """Fail before any mission runs when the clean-up mission lacks what the sweep asks of it.

    Raises:
        InputError: for object counts the random scene generator does not make.
    """
    from tasks.cleanup.generator import MAX_OBJECTS

    if parameters.objects and not 1 <= parameters.objects[0] <= parameters.objects[1] <= MAX_OBJECTS:
        raise InputError(f"--objects {parameters.objects[0]}-{parameters.objects[1]}: random scenes have 1 to {MAX_OBJECTS} objects")


@dataclass(frozen=True)
class Plan:
    """A sweep ready to run: its parameters, its missions and what the workers need."""

    parameters: Parameters
    missions: tuple[MissionSpec, ...]
    inputs: Inputs


def plan_sweep(parameters: Parameters, scenes_given: bool = True) -> Plan:
    """Load what the missions need and list them.

    Args:
        parameters: the sweep; ``scenes`` missions (over scene files, see ``scenes_given``).
        scenes_given: over scene files, whether ``parameters.scenes`` was asked for; if not, each file
            runs once, unjittered.

    Raises:
        InputError: for a bad scene file, demonstration file or folder, naming it, and for a scene file
            whose demonstrations handle objects it lacks or give it nothing to do.
    """
    demos: dict[str, tuple[Demonstration, ...]] = {}
    if parameters.demos is not None:
        demos[""] = tuple(load_demonstrations(parameters.demos))
        if not demos[""]:
            raise InputError(f"--demos {parameters.demos}: no demonstrations found")
    _check_available(parameters)
    if parameters.scene_dir is None:
        parameters = dataclasses.replace(parameters, objects=parameters.objects or OBJECTS)
        missions = tuple(MissionSpec(i, *mission_seed(parameters.seed, i, parameters.objects))
                         for i in range(parameters.scenes))
        return Plan(parameters, missions, Inputs({}, demos, parameters.demos, parameters.concurrent))
    from tasks.cleanup import DEMONSTRATIONS
    from tasks.cleanup.doable import doable
    from tasks.cleanup.mission import learn

    scenes: dict[str, Scene] = {}
    for f in scene_files(parameters.scene_dir):
        try:
            scenes[str(f)] = load_scene(f)
        except SceneError as e:
            raise InputError(str(e)) from None
        if parameters.demos is None:
            beside = f.parent / "demonstrations"
            demos[str(f)] = tuple(load_demonstrations(beside if beside.is_dir() else DEMONSTRATIONS))
        try:  # what the mission would refuse (exit 2) is refused now, not once per mission
            doable(learn(demos.get("", demos.get(str(f)))), scenes[str(f)].names)
        except InputError as e:
            raise InputError(f"{f}: {e}") from None
    files = list(scenes)
    if scenes_given:
        missions = tuple(MissionSpec(i, mission_seed(parameters.seed, i, (0, 0))[0], None, files[i % len(files)])
                         for i in range(parameters.scenes))
    else:
        missions = tuple(MissionSpec(i, None, None, f) for i, f in enumerate(files))
    return Plan(dataclasses.replace(parameters, scenes=len(missions), objects=None), missions,
                Inputs(scenes, demos, parameters.demos, parameters.concurrent))


# --------------------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------------------


def scene_summary(scene: Scene) -> dict[str, typing.Any]:
    """A scene file's summary: its objects and which lies on which."""
    return {"objects": len(scene.objects), "names": list(scene.names),
            "stacks": [[o.name, o.on] for o in scene.objects if o.on]}


def _error(message: str, wall: float) -> dict[str, typing.Any]:
    """The mission document of a mission that did not run to its end."""
    return {"success": False, "message": message, "attempts": [], "completed": [], "objects_in_box": [],
            "constraint_violations": [], "sim_time_s": 0.0, "wall_time_s": round(wall, 3), "history": []}


def run_one(inputs: Inputs, spec: MissionSpec) -> Record:
    """Run one mission. An exception becomes the record's ``error: ...`` message: one mission that raises
    never costs the sweep the others."""
    from tasks.cleanup.mission import jitter, run_mission

    t0 = time.perf_counter()
    summary: dict[str, typing.Any] = {}
    objects = spec.objects or 0
    try:
        if spec.scene_file is None:
            from tasks.cleanup import random_scene

            rs = random_scene(spec.seed, objects=spec.objects)
            scene, own, summary = rs.scene, rs.demonstrations, rs.summary()
        else:
            scene = jitter(inputs.scenes[spec.scene_file], spec.seed)
            own, summary = inputs.demonstrations.get(spec.scene_file, ()), scene_summary(scene)
        objects = len(scene.objects)
        demos = inputs.demonstrations.get("", own)
        mission = run_mission(scene, demos, concurrent=inputs.concurrent).to_dict()
    except Exception as e:  # noqa: BLE001 - reported in the record, with where it came from
        where = traceback.extract_tb(e.__traceback__)[-1]
        mission = _error(f"error: {type(e).__name__}: {e} ({pathlib.Path(where.filename).name}:{where.lineno})",
                         time.perf_counter() - t0)
    return Record(spec.index, spec.seed, objects, spec.scene_file, summary, mission,
                  round(time.perf_counter() - t0, 3), inputs.demos, inputs.concurrent)


def run_sweep(plan: Plan, executor: Executor,
              progress: typing.Callable[[Record], None] | None = None) -> Sweep:
    """Run every mission of ``plan`` through ``executor``; records come back in index order.

    Args:
        plan: from :func:`plan_sweep`.
        executor: a :class:`ttm.parallel.LocalExecutor`, a ``RayExecutor``, ...
        progress: called with each record as it arrives (completion order).
    """
    t0 = time.perf_counter()
    records: list[Record | None] = [None] * len(plan.missions)
    for out in executor.map(run_one, plan.inputs, plan.missions):
        spec = plan.missions[out.index]
        records[out.index] = record = out.value if not out.error else Record(
            spec.index, spec.seed, spec.objects or 0, spec.scene_file, {}, _error(f"error: lost: {out.error}", 0.0),
            0.0, plan.inputs.demos, plan.inputs.concurrent)
        if progress:
            progress(record)
    # Rounded as the file stores it, so that a sweep and its file print the same summary (missions/s).
    return Sweep(plan.parameters, tuple(records), executor.retried, round(time.perf_counter() - t0, 3))
