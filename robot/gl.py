"""Choosing a headless OpenGL backend for MuJoCo's offscreen renderer.

MuJoCo's Python bindings read ``MUJOCO_GL`` once, when ``mujoco`` is first
imported, so the backend must be chosen before that.  :func:`configure`
(called by ``import cortexsim.robot``) therefore probes the candidates -- ``egl`` then
``osmesa`` (Mesa's software rasteriser; both come from Debian's Mesa packages)
-- each in a *subprocess*, because a broken GL driver can crash or hang the
process that tries it, and sets ``MUJOCO_GL`` to the first that renders.  A
``MUJOCO_GL`` set by the user is probed but never overridden.  Physics never
needs GL; only :class:`cortexsim.robot.cameras.StereoCameras` calls :func:`require`,
which raises :class:`~cortexsim.errors.RenderingError` naming the packages.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from dataclasses import dataclass

from cortexsim.errors import RenderingError

CANDIDATES: tuple[str, ...] = ("egl", "osmesa")

#: Debian packages that provide EGL and OSMesa (software rendering included).
DEBIAN_PACKAGES: tuple[str, ...] = ("libosmesa6", "libegl1", "libegl-mesa0", "libgl1-mesa-dri",
                                    "libgl1", "libglx-mesa0")

_PROBE = """
import mujoco
m = mujoco.MjModel.from_xml_string(
    '<mujoco><worldbody><light pos="0 0 1"/><geom type="sphere" size="0.1" rgba="1 0 0 1"/></worldbody></mujoco>')
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
r = mujoco.Renderer(m, 16, 16)
r.update_scene(d)
img = r.render()
r.close()
assert img.shape == (16, 16, 3) and img.max() > 0, "rendered an empty image"
print("ok")
"""


@dataclass
class GLStatus:
    backend: str | None
    ok: bool
    reason: str


_status: GLStatus | None = None


def probe(backend: str, timeout: float = 30.0) -> tuple[bool, str]:
    """Render a 16x16 image with ``MUJOCO_GL=backend`` in a subprocess."""
    env = dict(os.environ, MUJOCO_GL=backend)
    if backend == "osmesa":
        env.setdefault("PYOPENGL_PLATFORM", "osmesa")
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"MUJOCO_GL={backend}: probe timed out after {timeout:g} s"
    if proc.returncode == 0 and "ok" in proc.stdout:
        return True, f"MUJOCO_GL={backend} works"
    last = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
    return False, f"MUJOCO_GL={backend}: {last}"


def configure() -> GLStatus:
    """Pick and export a working ``MUJOCO_GL`` (once per process)."""
    global _status
    if _status is not None:
        return _status
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    late = "mujoco" in sys.modules and not requested
    candidates = (requested,) if requested else CANDIDATES
    failures = []
    for backend in candidates:
        ok, message = probe(backend)
        if ok and late:
            ok, message = _switch_imported_mujoco(backend)
        if ok:
            if not requested:
                os.environ["MUJOCO_GL"] = backend
                if backend == "osmesa":
                    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            _status = GLStatus(backend, True, message)
            return _status
        failures.append(message)
    _status = GLStatus(None, False, "; ".join(failures))
    return _status


def _switch_imported_mujoco(backend: str) -> tuple[bool, str]:
    """mujoco was imported first (and chose GLFW): point its renderer at ``backend``.

    ``mujoco.Renderer`` looks up ``gl_context.GLContext`` when it is created,
    so replacing that attribute before the first renderer is enough.  This
    touches a private module of the bindings; if it fails the user is told to
    set ``MUJOCO_GL`` before importing mujoco.
    """
    try:
        module = importlib.import_module(f"mujoco.{backend}")
        gl_context = importlib.import_module("mujoco.rendering.classic.gl_context")
        gl_context.GLContext = module.GLContext
    except Exception as exc:  # any failure means: cannot switch in this process
        return False, (f"mujoco was imported before robot with MUJOCO_GL unset and switching it to "
                       f"{backend} failed ({exc}); set MUJOCO_GL={backend} before starting Python")
    return True, f"MUJOCO_GL={backend} works (switched after mujoco was imported)"


def install_hint() -> str:
    return ("offscreen rendering needs OpenGL via EGL or OSMesa: on Debian/Ubuntu "
            f"`apt-get install {' '.join(DEBIAN_PACKAGES)}`, then MUJOCO_GL=egl (or osmesa)")


def require() -> str:
    """Return the working backend or raise :class:`RenderingError` saying what to install."""
    status = configure()
    if not status.ok:
        raise RenderingError(f"no working OpenGL for rendering ({status.reason}); {install_hint()}")
    return status.backend or os.environ.get("MUJOCO_GL", "")


def available() -> tuple[bool, str]:
    """``(ok, reason)`` for tests: skip rendering tests with ``reason`` when not ok."""
    status = configure()
    return status.ok, (status.reason if status.ok else f"{status.reason}; {install_hint()}")
