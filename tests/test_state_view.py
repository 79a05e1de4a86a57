"""Notebook views of recorded states: the slider, its matplotlib fallback, the viewer's guard."""

import sys

import numpy as np
import pytest

from assembly_cell.cell.render import overview_camera
from assembly_cell.cell.state_record import StateRecorder
from assembly_cell.cell.state_view import (
    closeup_camera,
    frame_figure,
    has_display,
    replay_in_viewer,
    state_slider,
    state_strip,
)
from assembly_cell.cell.steps import Move, Schedule
from assembly_cell.cell.video import ViewOptions, run_physics
from assembly_cell.cell.world import World, robot_configuration
from assembly_cell.planners.motion.planning import time_parameterize
from assembly_cell.scenarios.builtin import builtin_task

SIZE = (160, 120)


@pytest.fixture(scope="module")
def recorded():
    """stairs-2 with robot 0 driving 0.3 m along x, recorded at 10 Hz."""
    world = World(builtin_task("stairs-2"))
    parking = np.array([robot_configuration(world, i) for i in range(len(world.robots))])
    goal = parking[0].copy()
    goal[0] += 0.3
    path = time_parameterize(np.array([parking[0], goal]), base_speed=0.8)
    recorder = StateRecorder(hz=10.0)
    run_physics(world, Schedule(parking, (Move(0, path),)), None, ViewOptions(recorder=recorder))
    return world, recorder.states()


def test_the_strip_shows_four_states_from_first_to_last(recorded):
    world, states = recorded
    fig = state_strip(world, states, count=4, size=SIZE)
    titles = [ax.get_title() for ax in fig.axes]
    last = len(states) - 1
    picks = [0, round(last / 3), round(2 * last / 3), last]
    assert titles == [f"t = {states.times[k]:.1f} s" for k in picks]
    assert [ax.images[0].get_array().shape for ax in fig.axes] == [(120, 160, 3)] * 4


def test_without_ipywidgets_the_slider_falls_back_to_the_strip(recorded, monkeypatch):
    world, states = recorded
    monkeypatch.setitem(sys.modules, "ipywidgets", None)  # import fails
    view = state_slider(world, states, size=SIZE)
    assert type(view).__name__ == "Figure" and len(view.axes) == 4


def test_the_slider_draws_the_state_it_is_moved_to(recorded):
    pytest.importorskip("ipywidgets")
    world, states = recorded
    box = state_slider(
        world, states, camera=overview_camera(builtin_task("stairs-2").cell_size), size=SIZE
    )
    slider, label, image = box.children
    assert (slider.min, slider.max, slider.value) == (0, len(states) - 1, len(states) - 1)
    assert bytes(image.value).startswith(b"\x89PNG")
    last_frame = bytes(image.value)
    slider.value = 0
    assert label.value == f"t = {states.times[0]:.2f} s of {states.times[-1]:.2f} s"
    assert bytes(image.value) != last_frame  # the robot stands 0.3 m back
    assert world.data.time == states.times[0]


def test_a_closeup_frame_and_no_viewer_without_a_display(recorded, monkeypatch):
    world, states = recorded
    camera = closeup_camera((1.0, 2.0, 0.3), distance=1.4, azimuth=90.0, elevation=-20.0)
    assert (list(camera.lookat), camera.distance, camera.azimuth) == ([1.0, 2.0, 0.3], 1.4, 90.0)
    fig = frame_figure(np.zeros((120, 160, 3), np.uint8), width_in=4.0)
    assert tuple(fig.get_size_inches()) == pytest.approx((4.0, 3.0))
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert not has_display()
    assert replay_in_viewer(world, states) is False
