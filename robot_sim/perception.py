"""Head-camera perception: an object is seen when enough of its image is unoccluded.

Points are sampled on the faces of the object's box that face the camera; a ray (``mj_multiRay``) from the
camera to each point shows whether something else is in front of it. Each point stands for its share of the
object's projected area, so the visible fraction is the fraction of the object's image a pose estimator
would get. The robot's own geoms (group 1) are left out of the rays: an arm passing by does not hide anything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

#: Geom group of the robot's own geoms (see assets/robot.xml).
ROBOT_GROUP = 1
#: Least visible share of an object's image for the pose estimator to localize it.
MIN_VISIBLE_FRACTION = 0.3
#: Sample points per face and direction (a 6 x 6 grid per face).
SAMPLES_PER_SIDE = 6


@dataclass(frozen=True)
class Observation:
    """What the camera reports about one object.

    Attributes:
        name: the object.
        visible_fraction: share of its image that is unoccluded (0..1).
        visible: whether that reaches the threshold.
        position: its centre, only when visible.
        yaw: its rotation about z (rad), only when visible.
        size: its full extents (x, y, z), only when visible.
    """

    name: str
    visible_fraction: float
    visible: bool
    position: np.ndarray | None = None
    yaw: float | None = None
    size: np.ndarray | None = None


def _face_samples(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit-box sample points (6 faces x n x n, in -1..1) and their outward normals."""
    u = (np.arange(n) + 0.5) / n * 2 - 1
    a, b = (g.ravel() for g in np.meshgrid(u, u))
    ones = np.ones_like(a)
    points, normals = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = np.empty((a.size, 3))
            others = [i for i in range(3) if i != axis]
            p[:, axis], p[:, others[0]], p[:, others[1]] = sign * ones, a, b
            nrm = np.zeros((a.size, 3))
            nrm[:, axis] = sign
            points.append(p)
            normals.append(nrm)
    return np.concatenate(points), np.concatenate(normals)


class HeadCamera:
    """Visibility and pose estimates from a model camera.

    Args:
        model: the compiled world.
        camera: the camera's name.
        min_visible_fraction: least visible share of the image for an object to count as seen.
        samples_per_side: grid size per face.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str = "head",
        min_visible_fraction: float = MIN_VISIBLE_FRACTION,
        samples_per_side: int = SAMPLES_PER_SIDE,
    ):
        self.model = model
        self.camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self.camera < 0:
            raise KeyError(f"no camera {camera!r} in the model")
        self.min_visible_fraction = min_visible_fraction
        self._unit_points, self._unit_normals = _face_samples(samples_per_side)
        self._geomgroup = np.ones(6, dtype=np.uint8)
        self._geomgroup[ROBOT_GROUP] = 0
        self._half_fovy = math.radians(model.cam_fovy[self.camera]) / 2
        # offscreen frames are 4:3; points outside the frame are not seen
        self._aspect = model.vis.global_.offwidth / model.vis.global_.offheight

    def _geom(self, name: str) -> int:
        if not isinstance(name, str):
            raise KeyError(f"object names are strings, got {name!r}")
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0 or self.model.body_geomnum[body] != 1 or self.model.geom_type[self.model.body_geomadr[body]] != mujoco.mjtGeom.mjGEOM_BOX:
            raise KeyError(f"no box-shaped object {name!r} in the world")
        return int(self.model.body_geomadr[body])

    def visible_fraction(self, data: mujoco.MjData, name: str) -> float:
        """The share of object ``name``'s image (projected area) that no other geom hides from the camera."""
        return self._visible_fraction(data, self._geom(name))

    def _visible_fraction(self, data: mujoco.MjData, geom: int) -> float:
        half = self.model.geom_size[geom]
        rot = data.geom_xmat[geom].reshape(3, 3)
        points = data.geom_xpos[geom] + (self._unit_points * half) @ rot.T
        normals = self._unit_normals @ rot.T
        cam = data.cam_xpos[self.camera]
        to_cam = cam - points
        dist = np.linalg.norm(to_cam, axis=1)
        cos = np.einsum("ij,ij->i", normals, to_cam) / dist
        # each sample stands for an equal part of its face: weight by face area and foreshortening
        face_area = np.repeat([half[1] * half[2], half[1] * half[2], half[0] * half[2], half[0] * half[2], half[0] * half[1], half[0] * half[1]],
                              len(points) // 6)
        weight = np.where(cos > 0, face_area * cos / dist**2, 0.0)
        total = weight.sum()
        if total <= 0:
            return 0.0
        in_frame = self._in_frame(data, points)
        facing = (weight > 0) & in_frame
        rays = -(to_cam[facing] / dist[facing, None])
        geomid = np.full(len(rays), -1, dtype=np.int32)
        hit = np.zeros(len(rays))
        if len(rays):
            mujoco.mj_multiRay(self.model, data, cam.copy(), rays.ravel(), self._geomgroup, 1, -1, geomid, hit, None, len(rays), dist.max() + 1.0)
        seen = np.zeros(len(points), dtype=bool)
        seen[np.flatnonzero(facing)] = geomid == geom
        return float(weight[seen].sum() / total)

    def _in_frame(self, data: mujoco.MjData, points: np.ndarray) -> np.ndarray:
        """Which points project inside the camera image (MuJoCo cameras look along their -z)."""
        cam_rot = data.cam_xmat[self.camera].reshape(3, 3)
        local = (points - data.cam_xpos[self.camera]) @ cam_rot
        depth = -local[:, 2]
        tan_y = math.tan(self._half_fovy)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (depth > 0) & (np.abs(local[:, 1] / depth) <= tan_y) & (np.abs(local[:, 0] / depth) <= tan_y * self._aspect)

    def observe(self, data: mujoco.MjData, name: str) -> Observation:
        """Look for object ``name``: its pose and size only when enough of it is visible.

        Raises:
            KeyError: for a name that is no object of the world.
        """
        geom = self._geom(name)
        fraction = self._visible_fraction(data, geom)
        if fraction < self.min_visible_fraction:
            return Observation(name, fraction, False)
        rot = data.geom_xmat[geom].reshape(3, 3)
        return Observation(
            name,
            fraction,
            True,
            position=data.geom_xpos[geom].copy(),
            yaw=math.atan2(rot[1, 0], rot[0, 0]),
            size=2 * self.model.geom_size[geom].copy(),
        )
