"""A ground-truth monitor for mission tests: what the arms touch, as simulated."""

import mujoco
import numpy as np

from robot_sim.arm import SIDES
from robot_sim.robot import Robot


class Monitor:
    """Called after every control tick: the contacts of each arm, how close the two arms come (their geoms'
    distance, whether or not the links collide in the physics), and the physics steps taken."""

    def __init__(self, robot: Robot):
        self.robot = robot
        m = robot.model
        self.arm_of = {b: s for s in SIDES for b in robot.world.arms[s].bodies}
        self.geoms = {s: [g for g in range(m.ngeom) if m.geom_bodyid[g] in robot.world.arms[s].bodies] for s in SIDES}
        self.objects = {robot.world.body(n): n for n in robot.world.scene.names}
        self.touches: list[tuple[float, str, str]] = []  # (time, arm, object)
        self.arm_contacts: list[float] = []
        self.closest = np.inf
        self.steps, self.per_tick = 0, []  # physics steps in all, and between two calls
        world_step = robot.world.step

        def counted(n: int = 1) -> None:
            self.steps += n
            world_step(n)

        robot.world.step = counted

    def __call__(self, robot: Robot) -> None:
        m, d = robot.model, robot.data
        self.per_tick.append(self.steps - sum(self.per_tick))
        for c in d.contact[: d.ncon]:
            b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
            a1, a2 = self.arm_of.get(b1), self.arm_of.get(b2)
            if a1 and a2 and a1 != a2:
                self.arm_contacts.append(robot.time)
            for arm, other in ((a1, b2), (a2, b1)):
                if arm and other in self.objects:
                    self.touches.append((robot.time, arm, self.objects[other]))
        self.closest = min(self.closest, min(mujoco.mj_geomDistance(m, d, g1, g2, 0.5, None)
                                             for g1 in self.geoms["right"] for g2 in self.geoms["left"]))
