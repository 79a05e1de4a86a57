"""Looking at recorded states in a notebook: a slider, a strip of frames, MuJoCo's viewer.

`state_slider` is an ipywidgets slider over the states of a cell.state_record.RecordedStates
with the frame of the chosen state beneath it; without ipywidgets it falls back to
`state_strip`, a matplotlib figure of a few frames spread over the run. `replay_in_viewer`
plays the states in MuJoCo's passive viewer where a display exists. Every view sets the
world to the state it draws (cell.state_record.show_state).
"""

from __future__ import annotations

import io
import os
import time

import mujoco
import numpy as np

from assembly_cell.cell.follow_camera import assembly_camera, free_camera
from assembly_cell.cell.render import Renderer
from assembly_cell.cell.state_record import RecordedStates, show_state
from assembly_cell.cell.world import World

VIEW_SIZE = (480, 360)
"""A notebook frame's (width, height) in pixels."""


def has_display() -> bool:
    """Whether a window can open (DISPLAY or WAYLAND_DISPLAY set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def closeup_camera(
    lookat, distance: float = 1.8, azimuth: float = 135.0, elevation: float = -30.0
) -> mujoco.MjvCamera:
    """A free camera aimed at `lookat` (m) from `distance` (m), `azimuth` and `elevation`
    (degrees)."""
    camera = free_camera(np.asarray(lookat, float), distance)
    camera.azimuth, camera.elevation = azimuth, elevation
    return camera


def state_frame(renderer: Renderer, world: World, states: RecordedStates, k: int, camera=None):
    """The RGB frame of state `k` (the camera framing every part when `camera` is None)."""
    show_state(world, states, k)
    if camera is None:
        width, height = renderer.size
        camera = assembly_camera(world, width / height)
    return renderer.frame(camera)


def _png(frame: np.ndarray) -> bytes:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(frame).save(buffer, format="PNG")
    return buffer.getvalue()


def state_slider(world: World, states: RecordedStates, camera=None, size=VIEW_SIZE):
    """An ipywidgets VBox (an IntSlider over the states, the simulated time, the frame), or
    `state_strip`'s figure when ipywidgets is not installed (closed to pyplot, so that a
    notebook shows it once, where it is displayed)."""
    try:
        import ipywidgets
    except ImportError:
        import matplotlib.pyplot as plt

        fig = state_strip(world, states, camera=camera, size=size)
        plt.close(fig)
        return fig
    renderer = Renderer(world, *size, shadows=False)
    slider = ipywidgets.IntSlider(
        value=len(states) - 1, min=0, max=len(states) - 1, description="state"
    )
    label = ipywidgets.Label()
    image = ipywidgets.Image(format="png", width=size[0], height=size[1])

    def draw(change=None) -> None:
        k = slider.value
        image.value = _png(state_frame(renderer, world, states, k, camera))
        label.value = f"t = {states.times[k]:.2f} s of {states.times[-1]:.2f} s"

    slider.observe(draw, names="value")
    draw()
    return ipywidgets.VBox([slider, label, image])


def state_strip(world: World, states: RecordedStates, count: int = 4, camera=None, size=VIEW_SIZE):
    """A matplotlib figure of `count` frames evenly spread from the first state to the last,
    each titled with its simulated time."""
    import matplotlib.pyplot as plt

    picks = np.unique(np.linspace(0, len(states) - 1, count).round().astype(int))
    fig, axes = plt.subplots(1, len(picks), figsize=(3.2 * len(picks), 2.6), squeeze=False)
    with Renderer(world, *size, shadows=False) as renderer:
        for ax, k in zip(axes[0], picks, strict=True):
            ax.imshow(state_frame(renderer, world, states, int(k), camera))
            ax.set_title(f"t = {states.times[k]:.1f} s")
            ax.axis("off")
    fig.tight_layout()
    return fig


def frame_figure(frame: np.ndarray, width_in: float = 8.0):
    """A matplotlib figure of one RGB frame, without axes, `width_in` inches wide."""
    import matplotlib.pyplot as plt

    height, width = frame.shape[:2]
    fig, ax = plt.subplots(figsize=(width_in, width_in * height / width))
    ax.imshow(frame)
    ax.axis("off")
    fig.tight_layout()
    return fig


def replay_in_viewer(world: World, states: RecordedStates, speedup: float = 1.0) -> bool:
    """Play the states in MuJoCo's passive viewer at `speedup` x real time until the last
    state or the window closes; False (nothing opened) without a display."""
    if not has_display():
        return False
    import mujoco.viewer

    with mujoco.viewer.launch_passive(world.model, world.data) as viewer:
        start = time.perf_counter()
        for k in range(len(states)):
            if not viewer.is_running():
                break
            ahead = (states.times[k] - states.times[0]) / speedup - (time.perf_counter() - start)
            if ahead > 0:
                time.sleep(ahead)
            show_state(world, states, k)
            viewer.sync()
    return True
