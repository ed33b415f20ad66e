"""What the scene generator (:mod:`tasks.cleanup.generator`) asks of a drawn scene once its world is built and
settled: whether an arm can clear every object away, and which neighbours first (:func:`clearing`), and which objects the head camera
does not see and what hides each (:func:`occlusion`)."""

from __future__ import annotations

import typing

from robot_sim.scene import Scene


def clearing(scene: Scene) -> dict[str, set[str]] | None:
    """Whether, for every object, an arm can lift it and drop it into the (empty) box from its start posture,
    as arm choice asks it in the mission (:func:`tasks.cleanup.doable.pick_and_drop`, on the settled world,
    with the objects stacked on it taken away first and its pose known even where the head camera does not
    see it yet): None when not; else, for every object, the neighbours that keep the hand off its grasp
    (:func:`robot_sim.skills.held_off_by`: ``blocked: X beside``), which have to be cleared away before it.
    The generator's placement tests (:meth:`tasks.cleanup.generator._Layout._reachable`) are quick
    pre-filters that keep the search fast; this is the answer."""
    import mujoco

    from robot_sim import skills
    from robot_sim.arm import SIDES
    from robot_sim.perception import HeadCamera
    from robot_sim.reasons import beside
    from robot_sim.robot import Robot
    from tasks.cleanup.arena import cleanup_world
    from tasks.cleanup.doable import pick_and_drop

    world = cleanup_world(scene)
    robot = Robot(world, camera=HeadCamera(world.model, min_visible_fraction=0.0))
    model, data = world.model, world.data
    settled = data.qpos.copy()
    above: dict[str, list[str]] = {n: [] for n in scene.names}
    for o in scene.objects:
        support = o.on
        while support is not None:
            above[support].append(o.name)
            support = scene.object(support).on

    def away(names: typing.Iterable[str]) -> None:
        data.qpos[:] = settled
        for other in names:
            data.qpos[model.jnt_qposadr[model.body_jntadr[world.body(other)]] + 2] -= 5.0  # below the floor
        mujoco.mj_forward(model, data)

    first: dict[str, set[str]] = {}
    try:
        for name in scene.names:
            away(above[name])
            obs = robot.look(name)
            if not any(pick_and_drop(robot, side, obs) is not None for side in SIDES):
                return None
            first[name] = set()
            while True:  # every neighbour in the way, the highest first
                why = skills.held_off_by(robot, obs, skills.plan_lift(robot, obs))
                other = next((o for o in scene.names if why == beside(o)), None)
                if other is None or other in first[name]:
                    break
                first[name].add(other)
                away([*above[name], *first[name]])
        return first
    finally:
        data.qpos[:] = settled
        mujoco.mj_forward(model, data)


#: An object hides another when taking it away uncovers at least this share of the other's image.
UNCOVERS = 0.05


def occlusion(scene: Scene) -> tuple[tuple[str, ...], dict[str, set[str]]] | None:
    """The objects the head camera does not see once the scene has settled, and for each the objects that
    hide part of it (each taken out of view in turn, on a copy of the world's state); None when one stays
    hidden with every other object out of view (the box hides it: the robot would never find it)."""
    import mujoco

    from robot_sim.perception import HeadCamera
    from tasks.cleanup.arena import cleanup_world

    world = cleanup_world(scene)
    camera = HeadCamera(world.model)
    model, data = world.model, world.data
    occluded = tuple(n for n in scene.names if not camera.observe(data, n).visible)

    def without(others: typing.Iterable[str]) -> mujoco.MjData:
        away = mujoco.MjData(model)
        away.qpos[:] = data.qpos
        for other in others:
            away.qpos[model.jnt_qposadr[model.body_jntadr[world.body(other)]] + 2] -= 5.0  # below the floor
        mujoco.mj_kinematics(model, away)
        mujoco.mj_camlight(model, away)
        return away

    hidden_by: dict[str, set[str]] = {}
    for name in occluded:
        others = [o for o in scene.names if o != name]
        if not camera.observe(without(others), name).visible:
            return None
        seen = camera.visible_fraction(data, name)
        hidden_by[name] = {o for o in others if camera.visible_fraction(without([o]), name) >= seen + UNCOVERS}
    return occluded, hidden_by
