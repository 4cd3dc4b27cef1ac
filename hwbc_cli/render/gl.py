"""Which OpenGL backend MuJoCo's offscreen renderer uses, and the one-line answer when there is none.

MuJoCo reads MUJOCO_GL once, when `mujoco` is first imported: unset it means GLFW, which needs a
display, so a headless machine (CI, a server) renders nothing. `select_backend` makes EGL the
default before that import (software Mesa's EGL works without a display or a GPU); a value the
user set (osmesa, glfw, egl) is honoured. This module imports nothing of MuJoCo at load time: the
CLI calls it before anything imports mujoco.
"""

from __future__ import annotations

import os
import sys

from hwbc_cli.errors import HwbcError

DEFAULT_BACKEND = "egl"
INSTALL_HINT = (
    "install Mesa's EGL (Debian/Ubuntu: apt install libegl1 libgl1-mesa-dri), or OSMesa "
    "(apt install libosmesa6) and set MUJOCO_GL=osmesa, the fallback"
)


class RenderError(HwbcError):
    """Rendering is not possible here (no OpenGL backend) or a render setting is wrong."""


def select_backend() -> str:
    """MUJOCO_GL as mujoco will read it: the user's value, else EGL. Call before importing mujoco."""
    return os.environ.setdefault("MUJOCO_GL", DEFAULT_BACKEND)


def backend() -> str:
    return os.environ.get("MUJOCO_GL", "").strip().lower()


def no_backend(exc: BaseException) -> RenderError:
    """The one-line error for a failed GL start: what failed, and what to install."""
    what = next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
    return RenderError(
        f"no OpenGL backend for offscreen rendering (MUJOCO_GL={backend() or 'unset'}: "
        f"{type(exc).__name__}: {what}): {INSTALL_HINT}"
    )


def check_import() -> None:
    """Import mujoco; it refuses a MUJOCO_GL it does not know (a RuntimeError at import)."""
    try:
        import mujoco  # noqa: F401
    except (RuntimeError, ImportError, OSError) as exc:
        raise no_backend(exc) from None


def has_display() -> bool:
    """Whether an interactive window can open: a desktop session (X11 or Wayland) on Linux."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def use_egl_if_headless() -> None:
    """mujoco imported before select_backend ran (a test session, a notebook) with MUJOCO_GL unset
    chose GLFW's context, which cannot start without a display: take EGL's instead. mujoco.Renderer
    reads the context class when it is created, and PyOpenGL's platform is still unchosen then
    (GLFW's module does not import PyOpenGL), so the switch is complete."""
    if backend() or has_display():
        return
    from mujoco.rendering.classic import gl_context

    if getattr(gl_context, "_MUJOCO_GL", None) != "":
        return
    try:
        from mujoco.egl import GLContext
    except (ImportError, OSError, RuntimeError, AttributeError):
        return  # the error surfaces when the renderer starts
    gl_context.GLContext = GLContext
