"""Offscreen RGB-D rendering with the low-level ``mujoco.MjrContext`` API.

One ``mjv_updateScene`` per step (the second camera only moves the viewpoint with
``mjv_updateCamera``), one ``mjr_render`` per camera, and one ``mjr_readPixels`` that fills RGB
and depth together. Depth is converted from MuJoCo's reversed-Z ``[0, 1]`` buffer
(``mjDEPTH_ZEROFAR``: 1 at the near plane, 0 at the far plane) to metres along the optical axis.
Shadows, reflections, fog, haze and MSAA are off: software rendering (llvmpipe) pays for each.

The GL context is created lazily on the first render, so building an env in a parent process
(e.g. before ``AsyncVectorEnv`` forks) never touches EGL.

**Forking after rendering.** Mesa's EGL driver cannot be used in a child forked after the parent
initialised it: the child's first GL call waits forever on the parent's driver threads, which a
fork does not copy. So, right before any ``os.fork`` (multiprocessing's default ``fork`` start
method included), a hook releases the GL contexts of every renderer in this process and terminates
the EGL display that this module initialised; each renderer builds a fresh context on its next
render, in the parent and in the child alike. Where that cannot be done (a display that another
library initialised, another backend, a release that failed), the child's first render raises a
one-line :class:`~miga_envs.errors.MigaEnvError` naming the fix (``context="spawn"``) instead of
hanging.
"""

from __future__ import annotations

import os
import sys
import weakref

import mujoco
import numpy as np

from miga_envs.errors import MigaEnvError

#: every renderer whose GL context is alive in this process (released before a fork)
_LIVE: weakref.WeakSet[RGBDRenderer] = weakref.WeakSet()
#: whether this module's first context initialised ``mujoco.egl``'s display (so may terminate it)
_owns_egl_display = False
#: the MUJOCO_GL backends this process created contexts with (only egl's state is released at a fork)
_rendered_backends: set[str] = set()
#: in a forked child: why the GL state inherited from the parent cannot be used (None: it can)
_inherited_gl: str | None = None
#: renderers of a forked child whose inherited GL objects must never be freed (freeing them calls
#: into the parent's driver state and can hang): kept alive here for the life of the process
_abandoned: list[tuple] = []


def _gl_context(width: int, height: int):
    backend = os.environ.get("MUJOCO_GL", "egl").lower()
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    elif backend == "glfw":
        from mujoco.glfw import GLContext
    else:
        raise RuntimeError(f"unsupported MUJOCO_GL={backend!r}; use egl, osmesa or glfw")
    return GLContext(width, height)


def _egl_display_initialised() -> bool:
    egl = sys.modules.get("mujoco.egl")
    return egl is not None and egl.EGL_DISPLAY is not None


def _release_gl_before_fork() -> None:
    """``os.register_at_fork(before=...)``: leave no initialised EGL state for a child to inherit."""
    global _owns_egl_display
    released = True
    for renderer in list(_LIVE):
        try:
            renderer.close()
        except Exception:  # e.g. its context is current in another thread: the child will refuse
            released = False
    if released and _owns_egl_display and _egl_display_initialised():
        egl = sys.modules["mujoco.egl"]
        try:
            egl.egl_ext.eglTerminate(egl.EGL_DISPLAY)
            egl.EGL_DISPLAY = None  # mujoco.egl initialises a new display with the next context
            _owns_egl_display = False
        except Exception:
            pass


def _check_inherited_gl_in_child() -> None:
    """``os.register_at_fork(after_in_child=...)``: note GL state the parent could not release."""
    global _inherited_gl, _owns_egl_display
    _owns_egl_display = False
    for renderer in list(_LIVE):  # never free these here: that would call into the parent's driver
        _abandoned.append((renderer._ctx, renderer._con, renderer._scn))
        renderer._ctx = renderer._con = renderer._scn = None
        _LIVE.discard(renderer)
    if _egl_display_initialised():
        _inherited_gl = (
            "an EGL display was still initialised at the fork (another library's, or one whose "
            "contexts could not be released)"
        )
    elif _rendered_backends - {"egl"}:
        others = "/".join(sorted(_rendered_backends - {"egl"}))
        _inherited_gl = f"its MUJOCO_GL={others} state cannot be released at a fork"
    else:
        _inherited_gl = None


os.register_at_fork(before=_release_gl_before_fork, after_in_child=_check_inherited_gl_in_child)


class RGBDRenderer:
    """Renders named cameras of one model to uint8 RGB and float32 metric depth."""

    def __init__(
        self, model: mujoco.MjModel, width: int, height: int, cameras: dict[str, int], depth: bool = True
    ) -> None:
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(
                f"image {width}x{height} exceeds the offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        self.model = model
        self.width, self.height = int(width), int(height)
        self.cameras = dict(cameras)
        self.depth = depth
        self._ctx = None
        self._con = None
        self._scn = None
        self._opt = mujoco.MjvOption()
        self._cams: dict[str, mujoco.MjvCamera] = {}
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self._rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        self._zbuf = np.empty((self.height, self.width), dtype=np.float32)
        extent = model.stat.extent
        self.near = float(model.vis.map.znear * extent)
        self.far = float(model.vis.map.zfar * extent)

    def _init_gl(self) -> None:
        global _owns_egl_display
        if _inherited_gl is not None:
            raise MigaEnvError(
                f"cannot render in this process (pid {os.getpid()}): it was forked from a parent that "
                f"had rendered, and {_inherited_gl}, so rendering here would hang; start the worker "
                'processes with context="spawn" (AsyncVectorEnv(..., context="spawn") or '
                'gymnasium.make_vec(..., vector_kwargs={"context": "spawn"}))'
            )
        display_before = _egl_display_initialised()
        self._ctx = _gl_context(self.width, self.height)
        _rendered_backends.add(os.environ.get("MUJOCO_GL", "egl").lower())
        if not display_before and _egl_display_initialised():
            _owns_egl_display = True
        _LIVE.add(self)
        self._ctx.make_current()
        self._con = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_50.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._con)
        self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scn = mujoco.MjvScene(self.model, maxgeom=max(1000, 2 * self.model.ngeom))
        for flag in (
            mujoco.mjtRndFlag.mjRND_SHADOW,
            mujoco.mjtRndFlag.mjRND_REFLECTION,
            mujoco.mjtRndFlag.mjRND_FOG,
            mujoco.mjtRndFlag.mjRND_HAZE,
        ):
            self._scn.flags[flag] = 0
        for name, cid in self.cameras.items():
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = cid
            self._cams[name] = cam

    def depth_to_metres(self, zbuf: np.ndarray) -> np.ndarray:
        """Reversed-Z buffer value ``d`` -> distance along the optical axis:
        ``z = near * far / (near + d * (far - near))``."""
        n, f = self.near, self.far
        return (n * f / (n + zbuf.astype(np.float64) * (f - n))).astype(np.float32)

    def render(
        self, data: mujoco.MjData, cameras: tuple[str, ...] | None = None
    ) -> dict[str, tuple[np.ndarray, np.ndarray | None]]:
        """``{camera: (rgb uint8 HxWx3, depth float32 HxW metres or None)}``."""
        if self._con is None:
            self._init_gl()
        else:
            self._ctx.make_current()
        out = {}
        names = tuple(self.cameras) if cameras is None else cameras
        for i, name in enumerate(names):
            cam = self._cams[name]
            if i == 0:
                mujoco.mjv_updateScene(
                    self.model, data, self._opt, None, cam, mujoco.mjtCatBit.mjCAT_ALL.value, self._scn
                )
            else:
                mujoco.mjv_updateCamera(self.model, data, cam, self._scn)
            mujoco.mjr_render(self._rect, self._scn, self._con)
            mujoco.mjr_readPixels(self._rgb, self._zbuf if self.depth else None, self._rect, self._con)
            rgb = np.flipud(self._rgb).copy()
            depth = self.depth_to_metres(np.flipud(self._zbuf)) if self.depth else None
            out[name] = (rgb, depth)
        return out

    def close(self) -> None:
        """Free the GL context (a later render builds a new one)."""
        try:
            if self._con is not None:
                try:
                    self._ctx.make_current()
                    self._con.free()
                finally:
                    self._ctx.free()
            elif self._ctx is not None:  # _init_gl failed after creating the context
                self._ctx.free()
        finally:
            self._con = None
            self._ctx = None
            self._scn = None
            _LIVE.discard(self)

    def __del__(self) -> None:  # pragma: no cover - best effort
        # not contextlib.suppress: at interpreter exit module globals may already be None
        try:  # noqa: SIM105
            self.close()
        except Exception:
            pass
