"""Offscreen frames and videos of a World, headless.

The GL backend is chosen when a `Renderer` is created (cell/gl_backend.py): the user's MUJOCO_GL
first, else EGL where it works, else OSMesa. Renderers are closed explicitly (context
managers): left to the garbage collector at interpreter exit, the OSMesa backend prints errors.
Videos go through imageio: mp4 with imageio-ffmpeg (H.264), gif with Pillow. A video is written
to a temporary file next to the target and renamed when complete, so it exists whole or not at all.
"""

from __future__ import annotations

import os
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np

from assembly_cell.cell.gl_backend import mujoco_renderer
from assembly_cell.cell.world import World
from assembly_cell.scenarios.errors import InputError

VIDEO_SUFFIXES = (".mp4", ".gif")
X264_PRESET = "superfast"
"""libx264's speed preset: "superfast" encodes 99 frames of 640x480 in 0.6 s of CPU where the
default "medium" takes 2.2 s (and "veryfast" 1.0 s), for a file 1.7 times as large."""
OVERVIEW_ELEVATION_DEG = -55.0
OVERVIEW_AZIMUTH_DEG = 90.0
OVERVIEW_DISTANCE_PER_M = 1.4


def overview_camera(cell_size=(6.0, 6.0), lookat_z: float = 0.2) -> mujoco.MjvCamera:
    """A free camera looking down at the cell's centre from -y, far enough to see all of it."""
    sx, sy = (float(v) for v in np.asarray(cell_size, dtype=float).reshape(2))
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.0, 0.0, lookat_z)
    cam.distance = OVERVIEW_DISTANCE_PER_M * max(sx, sy, 1.0)
    cam.azimuth = OVERVIEW_AZIMUTH_DEG
    cam.elevation = OVERVIEW_ELEVATION_DEG
    return cam


def _camera(world: World, camera) -> mujoco.MjvCamera | int:
    if camera is None:
        return overview_camera(world.cell_size)
    if isinstance(camera, mujoco.MjvCamera):
        return camera
    names = [world.model.camera(k).name for k in range(world.model.ncam)]
    if isinstance(camera, str) and camera in names:
        return names.index(camera)
    is_int = isinstance(camera, int | np.integer) and not isinstance(camera, bool)
    if is_int and 0 <= camera < world.model.ncam:
        return int(camera)
    listed = ", ".join(names) or "none"
    raise InputError(f"camera {camera!r} unknown; cameras are: {listed} (or None for overview)")


class Renderer:
    """An offscreen renderer for one World; use as a context manager or call close().

    `shadows=False` skips the shadow pass, which with software GL is more than half of a
    frame's cost (the video's frames leave it out; stills keep it)."""

    def __init__(
        self,
        world: World,
        width: int = 640,
        height: int = 480,
        camera=None,
        shadows: bool = True,
    ):
        limit = (world.model.vis.global_.offwidth, world.model.vis.global_.offheight)
        if not (0 < width <= limit[0] and 0 < height <= limit[1]):
            raise InputError(
                f"frame size {width}x{height} must be within 1x1..{limit[0]}x{limit[1]}"
            )
        self._world = world
        self.size = (width, height)
        self.shadows = bool(shadows)
        self._default = _camera(world, camera)
        self._renderer = mujoco_renderer(world.model, width, height)

    def frame(self, camera=None) -> np.ndarray:
        """An RGB frame (height, width, 3) uint8 of the world's current state; `camera`
        overrides the renderer's own (the overview unless one was given)."""
        if self._renderer is None:
            raise InputError("this renderer is closed")
        view = self._default if camera is None else _camera(self._world, camera)
        self._renderer.update_scene(self._world.data, camera=view)
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def render_frame(world: World, camera=None, width: int = 640, height: int = 480) -> np.ndarray:
    """One RGB frame of the world; camera: None (overview), a scene camera name/id or MjvCamera."""
    with Renderer(world, width, height) as renderer:
        return renderer.frame(camera)


class VideoWriter:
    """Writes RGB frames to an .mp4 or .gif at `fps`; a context manager, complete on close."""

    def __init__(self, path, fps: float = 30.0):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in VIDEO_SUFFIXES:
            raise InputError(f"video {self.path} must end in {' or '.join(VIDEO_SUFFIXES)}")
        if not (isinstance(fps, int | float) and 0 < fps <= 240):
            raise InputError(f"fps must be a number in (0, 240], got {fps!r}")
        self.fps = float(fps)
        self.frames = 0
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{suffix}")
        if suffix == ".mp4":
            self._writer = imageio.get_writer(
                self._tmp,
                fps=self.fps,
                codec="libx264",
                macro_block_size=2,
                quality=7,
                output_params=["-preset", X264_PRESET],
            )
        else:
            self._writer = imageio.get_writer(
                self._tmp, mode="I", duration=1000.0 / self.fps, loop=0
            )

    def append(self, frame: np.ndarray) -> None:
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] not in (3, 4) or frame.dtype != np.uint8:
            raise InputError(
                f"a frame must be (height, width, 3) uint8, got {frame.shape} {frame.dtype}"
            )
        self._writer.append_data(frame)
        self.frames += 1

    def close(self) -> None:
        """Finish the file and move it into place (nothing is left behind without frames)."""
        if self._writer is None:
            return
        self._writer.close()
        self._writer = None
        if self.frames:
            os.replace(self._tmp, self.path)
        else:
            self._tmp.unlink(missing_ok=True)

    def abort(self) -> None:
        """Drop the partial file."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
