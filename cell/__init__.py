"""The simulated cell: world composition, collision queries, rendering (MuJoCo).

The OpenGL backend for headless rendering is chosen here, before anything in the package imports
MuJoCo or dm_control, because both read ``MUJOCO_GL`` once at import: OSMesa when its library is
loadable, EGL otherwise. A ``MUJOCO_GL`` set by the user is respected.
"""

import ctypes.util
import os


def _choose_gl_backend() -> None:
    if "MUJOCO_GL" in os.environ:
        return
    os.environ["MUJOCO_GL"] = "osmesa" if ctypes.util.find_library("OSMesa") else "egl"


_choose_gl_backend()
