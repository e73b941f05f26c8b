"""Offscreen OpenGL for MuJoCo without a display: which backend works here, and a renderer on a context it chooses.

MuJoCo's Python package fixes its GL backend (``mujoco.GLContext``) from ``MUJOCO_GL`` when mujoco is first
imported, GLFW when it is unset, which needs a display; ``mujoco.Renderer`` always makes its context with that
backend, and a backend that failed cannot be swapped for another in the same process. A Gymnasium env is made
after mujoco is imported, so setting ``MUJOCO_GL`` then changes nothing. Hence:

- `find_gl` tries each offscreen backend (EGL, then OSMesa) in a short subprocess and names the first that makes
  a context;
- `select_gl` sets ``MUJOCO_GL`` to it before mujoco is imported (``ghgg video``), unless the user set it;
- `Renderer` draws on a context it makes itself (`make_context`): from the backend ``MUJOCO_GL`` names now,
  or, with none named and no display, from the one `find_gl` finds. ``mujoco.egl.GLContext`` and
  ``mujoco.osmesa.GLContext`` work whatever backend mujoco picked at import, so the env renders headless without
  the user setting anything.

Nothing here imports mujoco until a context is made: importing this module leaves the choice of `select_gl` open.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import subprocess
import sys
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np

__all__ = ["GL_BACKENDS", "GL_PACKAGES", "GLUnavailable", "Renderer", "choose_backend", "find_gl",
           "has_display", "make_context", "select_gl"]

GL_BACKENDS = ("egl", "osmesa")  # offscreen backends, in the order tried
GL_PACKAGES = ("EGL: Debian's libegl1 and libegl-mesa0; OSMesa: Debian's libosmesa6; both need PyOpenGL "
               "(pip install PyOpenGL, a mujoco dependency)")
_GL_PROBE = "import mujoco; c = mujoco.GLContext(16, 16); c.make_current(); c.free()"
_CONTEXT_MODULES = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa"}  # each defines GLContext(width, height)


class GLUnavailable(RuntimeError):
    """No OpenGL context can be made here; the one-line message says what was tried and what to install."""


@contextlib.contextmanager
def _quiet_fork() -> Iterator[None]:
    """Without JAX's warning on fork: the probe's child execs at once and uses no JAX."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="os.fork", category=RuntimeWarning)
        yield


def find_gl(candidates: tuple[str, ...] = GL_BACKENDS) -> str:
    """The first ``MUJOCO_GL`` value of `candidates` with which a fresh process makes an OpenGL context.

    Raises:
      GLUnavailable: none does; the message gives each failure and the packages that provide the backends.
    """
    failures = []
    for name in candidates:
        try:
            with _quiet_fork():
                probe = subprocess.run([sys.executable, "-c", _GL_PROBE], env={**os.environ, "MUJOCO_GL": name},
                                       capture_output=True, text=True, timeout=120)
        except subprocess.TimeoutExpired:
            failures.append(f"MUJOCO_GL={name} timed out")
            continue
        if probe.returncode == 0:
            return name
        last = (probe.stderr.strip().splitlines() or ["no message"])[-1]
        failures.append(f"MUJOCO_GL={name} failed ({last[:160]})")
    raise GLUnavailable(f"no offscreen OpenGL context: {'; '.join(failures)}. Install one: {GL_PACKAGES}")


def select_gl(candidates: tuple[str, ...] = GL_BACKENDS) -> str:
    """Set ``MUJOCO_GL`` to the first candidate that makes an OpenGL context here (`find_gl`), and return it.

    A ``MUJOCO_GL`` already set is kept as it is (the user chose it), and so is whatever mujoco chose if it was
    imported before this call (the choice cannot be changed then; `Renderer` makes its own context anyway).
    """
    if os.environ.get("MUJOCO_GL") or "mujoco" in sys.modules:
        return os.environ.get("MUJOCO_GL", "glfw")
    name = find_gl(candidates)
    os.environ["MUJOCO_GL"] = name
    return name


def has_display() -> bool:
    """Whether mujoco's default backend (GLFW on Linux) can open a window: elsewhere always, on Linux with X or
    Wayland."""
    return not sys.platform.startswith("linux") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def choose_backend() -> str:
    """The backend `Renderer` uses: ``MUJOCO_GL`` as set now, else mujoco's default where there is a display,
    else the first offscreen backend that works (`find_gl`, which raises GLUnavailable when none does)."""
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        return chosen
    return "glfw" if has_display() else find_gl()


def make_context(width: int, height: int, backend: str) -> Any:
    """A current OpenGL context of `backend` (``"egl"``, ``"osmesa"``, or anything else: mujoco's own choice)."""
    module = importlib.import_module(_CONTEXT_MODULES.get(backend, "mujoco"))
    context = module.GLContext(width, height)
    context.make_current()
    return context


class Renderer:
    """RGB frames of a model, as ``mujoco.Renderer`` draws them, on a context of the backend `choose_backend`
    picks instead of the one mujoco fixed at import.

    Args:
        model: the MjModel; its offscreen buffer (``vis.global_.offwidth`` / ``offheight``) must hold the frame.
        height, width: frame size in pixels.
        backend: ``"egl"``, ``"osmesa"`` or ``"glfw"``; default `choose_backend`.

    Raises:
        GLUnavailable: no context can be made; the message names the backend and the fix.
        ValueError: the frame is larger than the model's offscreen buffer.
    """

    def __init__(self, model: Any, height: int, width: int, *, backend: str | None = None) -> None:
        import mujoco  # noqa: PLC0415  (not at module import: select_gl must be able to run first)

        self._mujoco, self._model, self._height, self._width = mujoco, model, height, width
        self._context: Any = None
        self._mjr: Any = None
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(f"frame {width} x {height} px: larger than the model's offscreen buffer "
                             f"({model.vis.global_.offwidth} x {model.vis.global_.offheight}); raise "
                             "model.vis.global_.offwidth / offheight")
        self.backend = choose_backend() if backend is None else backend
        try:
            with warnings.catch_warnings():  # GLFW warns before failing without a display; the error says it all
                warnings.simplefilter("ignore")
                self._context = make_context(width, height, self.backend)
                self._mjr = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        except Exception as error:  # noqa: BLE001  (GLFW, EGL and OSMesa each raise their own type)
            self.close()
            raise GLUnavailable(f"rendering needs an OpenGL context and none could be made with the {self.backend} "
                                f"backend ({type(error).__name__}: {str(error).strip()[:200]}); set MUJOCO_GL=egl or "
                                f"osmesa, or unset it to let ghgg find one. {GL_PACKAGES}") from error
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._mjr)
        self._scene = mujoco.MjvScene(model=model, maxgeom=10000)
        self._option = mujoco.MjvOption()
        self._rect = mujoco.MjrRect(0, 0, width, height)

    def update_scene(self, data: Any, camera: Any) -> None:
        """Take the geometry of `data` as seen from `camera` (an ``MjvCamera``)."""
        mujoco = self._mujoco
        mujoco.mjv_updateScene(self._model, data, self._option, None, camera, mujoco.mjtCatBit.mjCAT_ALL.value,
                               self._scene)

    def render(self) -> np.ndarray:
        """The frame, (height, width, 3) uint8, top row first."""
        mujoco = self._mujoco
        self._context.make_current()
        mujoco.mjr_render(self._rect, self._scene, self._mjr)
        pixels = np.empty((self._height, self._width, 3), np.uint8)
        mujoco.mjr_readPixels(pixels, None, self._rect, self._mjr)
        return np.flipud(pixels).copy()  # OpenGL's rows start at the bottom

    def close(self) -> None:
        """Free the MuJoCo render context, then the OpenGL context (idempotent)."""
        if self._mjr is not None:
            self._context.make_current()
            self._mjr.free()
            self._mjr = None
        if self._context is not None:
            self._context.free()
            self._context = None

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # at interpreter exit the GL libraries may already be gone
            self.close()
