"""Watching a physics run: video frames, MuJoCo's passive viewer and the camera that frames
the work.

`run_physics` is cell.physics.execute_schedule with a `FrameSink` set up from `ViewOptions`
and closed after: frames are rendered at the video's fps of simulated time divided by the
speedup (fewer when the video would outlast `max_video_s`), and the viewer is synced, paced to
the speedup. Renderers are imported when the first frame is drawn, so a run without video
never touches the GL backend.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from assembly_cell.cell.physics import (
    ExecutionParams,
    ExecutionRecord,
    execute_schedule,
    expected_sim_s,
)
from assembly_cell.cell.steps import Schedule
from assembly_cell.cell.world import World
from assembly_cell.scenarios.errors import InputError
from assembly_cell.scenarios.progress import Phase

LOG = logging.getLogger("assembly_cell.cell")

VIDEO_FPS = 10.0
"""Frames per second of video (Hz) by default (the CLI's writer) and for a writer without its
own `fps`: few enough that rendering (software GL: 30-60 ms a frame) stays within the cost of
the run itself (docs/video.md)."""
MAX_VIDEO_S = 8.0
"""The longest video (s) by default (at most 80 frames at VIDEO_FPS): longer runs are
thinned to fit, i.e. played faster."""
VIDEO_SIZE = (640, 480)
"""The video's (width, height) in pixels by default."""
VIDEO_SHADOWS = False
"""Whether video frames draw shadows: with software GL the shadow pass costs more than the rest
of the frame (the still of the finished assembly has them)."""
VIEWER_FPS = 60.0
"""Viewer syncs per simulated second (Hz)."""


def _positive(value) -> bool:
    return (
        isinstance(value, int | float)
        and not isinstance(value, bool)
        and math.isfinite(value)
        and value > 0
    )


@dataclass(frozen=True)
class ViewOptions:
    """How a physics run is watched (the CLI's --video, --viewer, --speedup, --max-video-s).

    `video`: a cell.render.VideoWriter (or anything with `append(frame)` and `fps`, Hz) or
    None; `viewer`: True opens MuJoCo's passive viewer (needs a display), or an open viewer
    handle; `speedup`: video and viewer time per real time (x, > 0); `max_video_s`: the
    longest video (s of video, > 0; None: any length), frames are thinned to fit; `camera`:
    the video's camera (a MjvCamera, scene camera name or id; None: the camera that follows
    the work, cell.follow_camera); `size`: the video's (width, height) in pixels; `recorder`:
    a cell.state_record.StateRecorder (any callable(world) with `hz`), called at every video
    or viewer frame, or `hz` times a simulated second without either."""

    video: Any = None
    viewer: Any = False
    speedup: float = 1.0
    max_video_s: float | None = MAX_VIDEO_S
    camera: Any = None
    size: tuple[int, int] = VIDEO_SIZE
    recorder: Any = None

    def __post_init__(self):
        size = self.size
        if (
            not isinstance(size, tuple)
            or len(size) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in size)
        ):
            raise InputError(f"video size must be (width, height) in pixels, got {size!r}")
        if not _positive(self.speedup):
            raise InputError(f"speedup must be a positive number, got {self.speedup!r}")
        if self.max_video_s is not None and not _positive(self.max_video_s):
            raise InputError(f"max_video_s must be a positive number, got {self.max_video_s!r}")


NO_VIEW = ViewOptions()


def require_display(view: ViewOptions) -> None:
    """InputError when the run asks for a viewer and there is no display."""
    if (
        view.viewer is True
        and not os.environ.get("DISPLAY")
        and not os.environ.get("WAYLAND_DISPLAY")
    ):
        raise InputError("--viewer needs a display: DISPLAY is not set")


def frame_every(
    timestep: float,
    fps: float = VIDEO_FPS,
    speedup: float = 1.0,
    max_video_s: float | None = None,
    sim_s: float = 0.0,
) -> int:
    """Physics steps between frames (`timestep` in s): `fps` frames (Hz) per simulated second
    divided by `speedup`, fewer still when the video of `sim_s` simulated seconds would
    outlast `max_video_s` (s)."""
    for name, value in (("speedup", speedup), ("fps", fps)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise InputError(f"{name} must be a positive number, got {value!r}")
    every = max(1, round(speedup / (fps * timestep)))
    if max_video_s is not None:
        if not (isinstance(max_video_s, int | float) and max_video_s > 0):
            raise InputError(f"max_video_s must be a positive number, got {max_video_s!r}")
        every = max(every, math.ceil(sim_s / (max_video_s * fps * timestep)))
    return every


def open_viewer(world: World):
    """A passive MuJoCo viewer on the world (needs a display)."""
    require_display(ViewOptions(viewer=True))
    import mujoco.viewer

    return mujoco.viewer.launch_passive(world.model, world.data)


class FrameSink:
    """The physics frame callback: renders into `video` with one reused renderer and/or syncs
    a passive `viewer`, paced to `speedup` x real time; close() releases the renderer.

    `camera(world)`, when given, is each frame's camera (else the renderer's own) and
    `decorate(world, frame)` the frame written (the overlay); `recorder(world)`, when given,
    is called at every frame (cell.state_record)."""

    def __init__(
        self,
        video=None,
        viewer=None,
        speedup: float = 1.0,
        renderer_factory=None,
        camera=None,
        decorate=None,
        recorder=None,
    ):
        self.video, self.viewer, self.speedup = video, viewer, float(speedup)
        self.recorder = recorder
        self.renderer = None
        self.renderer_factory = renderer_factory
        self.camera, self.decorate = camera, decorate
        self.frames = 0
        self._clock = None
        self.phase: Phase | None = None

    def __call__(self, world: World) -> None:
        if self.recorder is not None:
            self.recorder(world)
        if self.video is not None:
            if self.renderer is None:
                from assembly_cell.cell.render import Renderer

                self.renderer = (self.renderer_factory or Renderer)(world)
            frame = self.renderer.frame(None if self.camera is None else self.camera(world))
            if self.decorate is not None:
                frame = self.decorate(world, frame)
            self.video.append(frame)
            if self.phase is not None:
                self.phase.advance()
        if self.viewer is not None and self.viewer.is_running():
            now = time.perf_counter()
            if self._clock is None:
                self._clock = (now, world.data.time)
            ahead = (world.data.time - self._clock[1]) / self.speedup - (now - self._clock[0])
            if ahead > 0:
                time.sleep(ahead)
            self.viewer.sync()
        self.frames += 1

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None


def still_path(video) -> Path | None:
    """Where the still of the finished assembly goes: the video's path with .png (None when
    the video has no path)."""
    path = getattr(video, "path", None)
    return None if path is None else Path(path).with_suffix(".png")


def write_still(world: World, path, size: tuple[int, int] = VIDEO_SIZE, renderer=None) -> Path:
    """A PNG of the world as it is, framed on all its parts, with shadows, written to a
    temporary file next to `path` and renamed (so it exists whole or not at all). `renderer`,
    when given (a cell.render.Renderer of that size), is reused instead of opening one."""
    from PIL import Image

    from assembly_cell.cell.follow_camera import assembly_camera
    from assembly_cell.cell.render import Renderer

    path = Path(path)
    camera = assembly_camera(world, size[0] / size[1])
    if renderer is None:
        with Renderer(world, *size) as own:
            frame = own.frame(camera)
    else:
        shadows, renderer.shadows = renderer.shadows, True
        try:
            frame = renderer.frame(camera)
        finally:
            renderer.shadows = shadows
    tmp = path.with_name(f".{path.stem}.partial.png")
    try:
        Image.fromarray(frame).save(tmp, format="PNG")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _follow(world: World, schedule: Schedule, params: ExecutionParams, view: ViewOptions, fps):
    """The follow camera and the overlay of a recorded run (cell.follow_camera, cell.overlay)."""
    from assembly_cell.cell.follow_camera import FollowCamera
    from assembly_cell.cell.overlay import caption, draw_overlay, font_for

    width, height = view.size
    follow = FollowCamera(world, schedule, params, width / height, 1.0 / fps)
    font = font_for(height)
    steps = schedule.steps

    def camera(w: World):
        return follow(w, follow.step_at(w.data.time))

    def decorate(w: World, frame):
        k = follow.step_at(w.data.time)
        step = None if k is None else steps[k]
        return draw_overlay(frame, caption(k, len(steps), step, w.data.time), font)

    return camera, decorate


def run_physics(
    world: World,
    schedule: Schedule,
    params: ExecutionParams | None = None,
    view: ViewOptions = NO_VIEW,
) -> ExecutionRecord:
    """execute_schedule with the video/viewer frame sink of `view` set up and closed around it
    (`params.frame_every` is set from the video's fps, the speedup and `max_video_s`).

    A video without a camera of its own follows the work and carries the step and time; a
    video with a path gets a still of the finished assembly beside it (same name, .png)."""
    params = params or ExecutionParams()
    handle = open_viewer(world) if view.viewer is True else view.viewer or None
    sink = None
    video, recorder = view.video, view.recorder
    if video is not None or handle is not None or recorder is not None:
        if video is not None:
            fps = getattr(video, "fps", VIDEO_FPS)
        elif handle is not None:
            fps = VIEWER_FPS
        else:
            fps = recorder.hz * view.speedup  # one state every 1 / hz simulated seconds
        every = frame_every(
            world.model.opt.timestep,
            fps,
            view.speedup,
            view.max_video_s if video is not None else None,
            expected_sim_s(schedule, params),
        )
        params = replace(params, frame_every=every)
        from assembly_cell.cell.render import Renderer

        camera, decorate, fixed = None, None, view.camera
        if video is not None and fixed is None:
            camera, decorate = _follow(world, schedule, params, view, fps)
        size = view.size
        sink = FrameSink(
            video,
            handle,
            view.speedup,
            renderer_factory=lambda w: Renderer(w, *size, camera=fixed, shadows=VIDEO_SHADOWS),
            camera=camera,
            decorate=decorate,
            recorder=recorder,
        )
        if video is not None:
            frames = expected_sim_s(schedule, params) / (world.model.opt.timestep * every)
            sink.phase = Phase(LOG, "frames", math.ceil(frames), "frames")
    try:
        record = execute_schedule(world, schedule, params, sink)
        still = still_path(video)
        if still is not None:
            write_still(world, still, view.size, sink.renderer)
    finally:
        if sink is not None:
            if sink.phase is not None:
                sink.phase.end()
            sink.close()
        if view.viewer is True and handle is not None:
            handle.close()
    return record
