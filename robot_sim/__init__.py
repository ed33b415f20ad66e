"""A MuJoCo bimanual robot: model, control, grasping and head-camera perception (mujoco and numpy only).

Modules: :mod:`robot_sim.scene` (scene descriptions, JSON), :mod:`robot_sim.arena` (task-neutral world
building: the table arena attached to the robot, a task's fixtures, free objects), :mod:`robot_sim.world`
(the compiled world and its ground truth), :mod:`robot_sim.arm` (model indices of an arm), :mod:`robot_sim.ik` (damped least
squares on ``mj_jacSite``), :mod:`robot_sim.control` (Cartesian moves, gripper), :mod:`robot_sim.perception`
(head-camera visibility with ``mj_multiRay``), :mod:`robot_sim.robot` (what skills may use),
:mod:`robot_sim.skills` (``Locate``, ``Lift`` as non-blocking state machines), :mod:`robot_sim.place` (``Place``: put
a held object down at a pose the task chooses), :mod:`robot_sim.carry` (via-points over obstacles) and
:mod:`robot_sim.camera_frames` (offscreen camera frames). The robot itself is ``assets/robot.xml``, the table arena ``assets/arena.xml``;
a task builds its own fixtures and places (the clean-up task's box and its drop: ``tasks.cleanup.arena``, ``tasks.cleanup.drop``).

Usage::

    from robot_sim.scene import load_scene
    from robot_sim.world import World
    from robot_sim.robot import Robot
    from robot_sim import skills

    robot = Robot(World(load_scene("scene.json")))  # the table and the objects; a task adds its fixtures
    lift = skills.Lift(robot, "soy_milk")
    while lift.step() is skills.Status.RUNNING:   # decide, set targets
        robot.tick()                              # IK, servos, physics of one control tick
    print(lift.status, lift.reason)
"""
