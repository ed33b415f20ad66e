"""Head-camera perception: an object is seen when enough of its image is unoccluded.

Points are sampled on the object's surface (the six faces of a box; the side and the caps of a cylinder); a
ray (``mj_multiRay``) from the camera to each point that faces it shows whether something else is in front of it. Each point stands for its share of the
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
#: The geom types of objects, by the scene's shape names.
_SHAPES = {int(mujoco.mjtGeom.mjGEOM_BOX): "box", int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder"}


@dataclass(frozen=True)
class Observation:
    """What the camera reports about one object.

    Attributes:
        name: the object.
        visible_fraction: share of its image that is unoccluded (0..1).
        visible: whether that reaches the threshold.
        position: its centre, only when visible.
        yaw: its rotation about z (rad), only when visible; 0 for an upright cylinder (it looks the same at
            every yaw).
        size: its full extents (x, y, z) along its axes as it rests, only when visible (an upright cylinder:
            diameter, diameter, height; a box on its side: the side it stands on is its height; an object that
            leans: its upright bounding box).
        shape: ``box`` or ``cylinder``, only when visible (a cylinder that lies or leans: ``box``).
        rotation: the upright frame of ``position``, ``yaw`` and ``size`` (3 x 3), only when visible
            (:func:`resting_frame`: the bounding box of an object lying on its side or leaning).
        tilt: how far (rad) it leans from resting on a face, only when visible (0 upright or on its side).
    """

    name: str
    visible_fraction: float
    visible: bool
    position: np.ndarray | None = None
    yaw: float | None = None
    size: np.ndarray | None = None
    shape: str | None = None
    rotation: np.ndarray | None = None
    tilt: float = 0.0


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


def _cylinder_samples(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit-cylinder (radius 1, z in -1..1) sample points, outward normals and which of them lie on the side.

    The side gets ``4n`` columns of ``n`` points; each cap ``n`` rings of ``4n`` points, spaced to equal areas.
    """
    around = (np.arange(4 * n) + 0.5) / (4 * n) * 2 * np.pi
    z = (np.arange(n) + 0.5) / n * 2 - 1
    a, h = (g.ravel() for g in np.meshgrid(around, z))
    side = np.stack([np.cos(a), np.sin(a), h], axis=1)
    side_n = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    r = np.sqrt((np.arange(n) + 0.5) / n)  # equal-area rings
    ra, rr = (g.ravel() for g in np.meshgrid(around, r))
    caps, caps_n = [], []
    for sign in (-1.0, 1.0):
        caps.append(np.stack([rr * np.cos(ra), rr * np.sin(ra), np.full_like(ra, sign)], axis=1))
        caps_n.append(np.tile([0.0, 0.0, sign], (ra.size, 1)))
    on_side = np.r_[np.ones(len(side), bool), np.zeros(2 * len(ra), bool)]
    return np.concatenate([side, *caps]), np.concatenate([side_n, *caps_n]), on_side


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
        self._cyl_points, self._cyl_normals, self._cyl_side = _cylinder_samples(samples_per_side)
        self._geomgroup = np.ones(6, dtype=np.uint8)
        self._geomgroup[ROBOT_GROUP] = 0
        self._half_fovy = math.radians(model.cam_fovy[self.camera]) / 2
        # offscreen frames are 4:3; points outside the frame are not seen
        self._aspect = model.vis.global_.offwidth / model.vis.global_.offheight
        self._frame: tuple = ()  # the world state the observations below were made in
        self._seen: dict[str, Observation] = {}

    def _geom(self, name: str) -> int:
        if not isinstance(name, str):
            raise KeyError(f"object names are strings, got {name!r}")
        body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body < 0 or self.model.body_geomnum[body] != 1 or self.model.geom_type[self.model.body_geomadr[body]] not in _SHAPES:
            raise KeyError(f"no object {name!r} in the world")
        return int(self.model.body_geomadr[body])

    def visible_fraction(self, data: mujoco.MjData, name: str) -> float:
        """The share of object ``name``'s image (projected area) that no other geom hides from the camera."""
        return self._visible_fraction(data, self._geom(name))

    def _surface(self, geom: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sample points and normals (in the geom's frame) and the surface area each stands for."""
        if self.model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            r, h = self.model.geom_size[geom][:2]
            n_side, n_cap = self._cyl_side.sum(), (~self._cyl_side).sum()
            area = np.where(self._cyl_side, 2 * np.pi * r * 2 * h / n_side, 2 * np.pi * r * r / n_cap)
            return self._cyl_points * [r, r, h], self._cyl_normals, area
        half = self.model.geom_size[geom]
        # each sample stands for an equal part of its face
        area = np.repeat([half[1] * half[2], half[1] * half[2], half[0] * half[2], half[0] * half[2], half[0] * half[1], half[0] * half[1]],
                         len(self._unit_points) // 6)
        return self._unit_points * half, self._unit_normals, area

    def _visible_fraction(self, data: mujoco.MjData, geom: int) -> float:
        local, local_normals, area = self._surface(geom)
        rot = data.geom_xmat[geom].reshape(3, 3)
        points = data.geom_xpos[geom] + local @ rot.T
        normals = local_normals @ rot.T
        cam = data.cam_xpos[self.camera]
        to_cam = cam - points
        dist = np.linalg.norm(to_cam, axis=1)
        cos = np.einsum("ij,ij->i", normals, to_cam) / dist
        # weight by area and foreshortening
        weight = np.where(cos > 0, area * cos / dist**2, 0.0)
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

        The camera sees a world state once: asked again about the same object before anything moved (the
        same simulated time and body poses), it gives the same observation without casting its rays again.

        Raises:
            KeyError: for a name that is no object of the world.
        """
        frame = (id(data), float(data.time), data.xpos.tobytes())
        if frame != self._frame:
            self._frame, self._seen = frame, {}
        elif name in self._seen:
            return self._seen[name]
        self._seen[name] = seen = self._observe(data, name)
        return seen

    def _observe(self, data: mujoco.MjData, name: str) -> Observation:
        geom = self._geom(name)
        fraction = self._visible_fraction(data, geom)
        if fraction < self.min_visible_fraction:
            return Observation(name, fraction, False)
        shape = _SHAPES[int(self.model.geom_type[geom])]
        rot, size, shape, tilt = resting_frame(data.geom_xmat[geom].reshape(3, 3), self.model.geom_size[geom], shape)
        return Observation(
            name,
            fraction,
            True,
            position=_frozen(data.geom_xpos[geom]),
            yaw=0.0 if shape == "cylinder" else math.atan2(rot[1, 0], rot[0, 0]),
            size=_frozen(size),
            shape=shape,
            rotation=_frozen(rot),
            tilt=tilt,
        )


def resting_frame(rot: np.ndarray, half: np.ndarray, shape: str) -> tuple[np.ndarray, np.ndarray, str, float]:
    """An object as a pose estimator that fits an upright bounding box reports it, from its geom's rotation
    ``rot`` and half sizes ``half``: (rotation, full extents along its axes, shape, tilt).

    The frame stands upright (its z axis vertical) and turns with the object: its x axis is the horizontal
    direction of the object's first axis across the one nearest the vertical (a cylinder's: across its
    axis when it stands, along it when it lies). The extents are those of the object's bounding box in
    that frame: a box standing on any face is seen exactly as the box it now is (the side it stands on is
    its height), and an object that leans is seen as the upright box round it. An upright cylinder stays a
    cylinder; one that leans or lies is seen as that box (shape ``box``). The tilt (rad) is how far the
    object's axis nearest the vertical leans from it: 0 for an object resting on a face.
    """
    if shape == "cylinder":
        axis = rot[:, 2]
        upright = abs(axis[2])
        tilt = math.acos(min(1.0, upright)) if upright >= math.sqrt(0.5) else math.asin(min(1.0, upright))
        if 1.0 - upright < 1e-4:  # within a degree of standing: as it stands
            return rot, 2 * np.array([half[0], half[0], half[1]]), shape, tilt
        along = axis if upright < math.sqrt(0.5) else rot[:, 0]
    else:
        k = int(np.argmax(np.abs(rot[2])))  # the axis nearest the vertical
        tilt = math.acos(min(1.0, abs(rot[2, k])))
        along = rot[:, (k + 1) % 3]
        if np.hypot(along[0], along[1]) < 1e-6:
            along = rot[:, (k + 2) % 3]
    yaw = math.atan2(along[1], along[0])
    c, s = math.cos(yaw), math.sin(yaw)
    frame = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    local = frame.T @ rot  # the object's axes in the upright frame
    if shape == "cylinder":  # along u: the axis' share of the half length, plus the radius across it
        a = local[:, 2]
        extents = np.abs(a) * half[1] + half[0] * np.sqrt(np.clip(1.0 - a**2, 0.0, 1.0))
        return frame, 2 * extents, "box", tilt
    return frame, 2 * (np.abs(local) @ half), shape, tilt


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only copy: observations are shared by everyone who asks in the same world state."""
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a
