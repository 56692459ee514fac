"""The two fixed colour cameras: offscreen rendering and their pinhole model.

Pixel convention (used everywhere in ``robot``): continuous image coordinates
``(u, v)`` with ``u`` to the right and ``v`` *down*, origin at the top-left
*corner* of the image, so the pixel in column ``j`` and row ``i`` covers
``[j, j+1) x [i, i+1)`` and has its centre at ``(j + 0.5, i + 0.5)``.

MuJoCo's camera looks along its local ``-z`` with ``x`` right and ``y`` up;
``data.cam_xmat`` holds those axes as columns.  With square pixels and the
vertical field of view ``fovy``, the focal length in pixels is
``f = (H / 2) / tan(fovy / 2)`` and a point ``p`` projects to

    (x, y, z) = R^T (p - c),   u = W/2 + f x / (-z),   v = H/2 - f y / (-z).
"""

from __future__ import annotations

import atexit
import math
import weakref
from typing import Sequence

import mujoco
import numpy as np

from . import gl


def camera_frame(model: mujoco.MjModel, data: mujoco.MjData, cam_id: int) -> tuple[np.ndarray, np.ndarray]:
    """World position and 3x3 rotation (columns = camera x, y, z axes)."""
    return data.cam_xpos[cam_id].copy(), data.cam_xmat[cam_id].reshape(3, 3).copy()


def focal_length_px(model: mujoco.MjModel, cam_id: int, height: int) -> float:
    """``f = (H/2) / tan(fovy/2)``; MuJoCo's ``cam_fovy`` is in degrees."""
    return 0.5 * height / math.tan(math.radians(model.cam_fovy[cam_id]) / 2.0)


def _to_pixels(rays_cam: np.ndarray, f: float, width: int, height: int) -> np.ndarray:
    depth = -rays_cam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = width / 2.0 + f * rays_cam[..., 0] / depth
        v = height / 2.0 - f * rays_cam[..., 1] / depth
    uv = np.stack([u, v], axis=-1)
    uv[depth <= 0] = np.nan  # behind the camera: no image
    return uv


def project_points(model: mujoco.MjModel, data: mujoco.MjData, cam_id: int, points: np.ndarray,
                   width: int, height: int) -> np.ndarray:
    """Pinhole projection of world points ``(..., 3)`` to ``(..., 2)`` pixels (u right, v down)."""
    pos, rot = camera_frame(model, data, cam_id)
    cam = (np.asarray(points, dtype=float) - pos) @ rot
    return _to_pixels(cam, focal_length_px(model, cam_id, height), width, height)


def project_sphere_centroid(model: mujoco.MjModel, data: mujoco.MjData, cam_id: int, centre: np.ndarray,
                            radius: float, width: int, height: int) -> np.ndarray:
    """Centroid of a sphere's perspective silhouette, in pixels.

    The silhouette is the image of the cone of rays tangent to the sphere, a
    cone about the direction ``d`` to the centre with half-angle
    ``beta = asin(radius / distance)``.  Its section with the image plane is
    an ellipse whose major axis lies in the plane of ``d`` and the optical
    axis, with end points the images of ``cos(beta) d +- sin(beta) e``
    (``e``: unit vector of that plane orthogonal to ``d``).  A filled
    ellipse's centroid is its centre, the midpoint of those end points.  This
    is displaced outwards from the projection of the centre by about
    ``f tan(alpha) (radius/distance)^2`` (alpha: off-axis angle).
    """
    pos, rot = camera_frame(model, data, cam_id)
    c = (np.asarray(centre, dtype=float) - pos) @ rot
    dist = float(np.linalg.norm(c))
    if dist <= radius:
        return np.array([np.nan, np.nan])
    d = c / dist
    axis = np.array([0.0, 0.0, -1.0])
    e = axis - d * (d @ axis)
    norm_e = np.linalg.norm(e)
    f = focal_length_px(model, cam_id, height)
    if norm_e < 1e-12:  # on the optical axis the silhouette is a circle about the centre
        return _to_pixels(c, f, width, height)
    e /= norm_e
    beta = math.asin(radius / dist)
    ends = np.stack([math.cos(beta) * d + math.sin(beta) * e, math.cos(beta) * d - math.sin(beta) * e])
    return _to_pixels(ends, f, width, height).mean(axis=0)


_live_renderers: "weakref.WeakSet[StereoCameras]" = weakref.WeakSet()


@atexit.register
def _close_all() -> None:
    # OSMesa's context cannot be freed during interpreter shutdown (its ctypes
    # handlers are gone by then), so close every renderer while they still work.
    for cams in list(_live_renderers):
        cams.close()


class StereoCameras:
    """Renders the scene's fixed cameras into RGB frames of ``height x width``.

    Frames are ``uint8`` arrays of shape ``(H, W, 3)``, row 0 at the top.
    """

    def __init__(self, model: mujoco.MjModel, names: Sequence[str], width: int, height: int):
        gl.require()
        self.model = model
        self.width, self.height = int(width), int(height)
        self.names = tuple(names)
        self.ids = []
        for name in self.names:
            cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
            if cam_id < 0:
                from cortexsim.errors import ConfigError
                raise ConfigError("cameras.names", f"camera {name!r} is not in the scene")
            self.ids.append(cam_id)
        self._renderer = mujoco.Renderer(model, self.height, self.width)
        _live_renderers.add(self)

    def render(self, data: mujoco.MjData) -> list[np.ndarray]:
        """One RGB frame per camera for the current state (``mj_forward`` must have run)."""
        frames = []
        for cam_id in self.ids:
            self._renderer.update_scene(data, camera=cam_id)
            frames.append(self._renderer.render().copy())
        return frames

    def project(self, data: mujoco.MjData, point: np.ndarray) -> np.ndarray:
        """``(u1, v1, u2, v2)`` pinhole projection of a world point."""
        return np.concatenate([project_points(self.model, data, i, point, self.width, self.height)
                               for i in self.ids])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def sphere_visible_fraction(model: mujoco.MjModel, data: mujoco.MjData, cam_id: int, geom_id: int,
                            samples: int = 24) -> float:
    """Fraction of rays into a sphere geom's silhouette that hit it first (1 = unoccluded).

    Rays from the camera centre on two rings (0.5 and 0.97 of the cone's
    half-angle) and along the axis are cast with ``mj_ray``; ground truth for
    tests, not something the vision system knows.
    """
    pos = data.cam_xpos[cam_id]
    centre = data.geom_xpos[geom_id]
    radius = float(model.geom_size[geom_id, 0])
    to_c = centre - pos
    dist = float(np.linalg.norm(to_c))
    d = to_c / dist
    a = np.cross(d, [0.0, 0.0, 1.0])
    if np.linalg.norm(a) < 1e-9:
        a = np.cross(d, [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(d, a)
    beta = math.asin(min(radius / dist, 1.0))
    dirs = [d]
    for ring in (0.5, 0.97):
        for k in range(samples // 2):
            phi = 2 * math.pi * k / (samples // 2)
            off = math.tan(ring * beta)
            v = d + off * (math.cos(phi) * a + math.sin(phi) * b)
            dirs.append(v / np.linalg.norm(v))
    hit = np.zeros(1, dtype=np.int32)
    hits = 0
    for v in dirs:
        mujoco.mj_ray(model, data, pos, v, None, 1, -1, hit)
        hits += int(hit[0] == geom_id)
    return hits / len(dirs)
