"""The states of a physics run, recorded to look at afterwards (a notebook's slider, a replay).

A `StateRecorder` is a frame callback of cell.physics.execute_schedule (given to run_physics
through ViewOptions.recorder): at every frame it copies the simulated time and `qpos`. The
joint positions are the whole visible state (robots, fingers and free parts; welds change the
dynamics, not what a frame shows), so `show_state` puts a recorded state back into the world
with mj_forward and any renderer or viewer then draws it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from assembly_cell.cell.world import World
from assembly_cell.scenarios.errors import InputError

RECORD_HZ = 5.0
"""States recorded per simulated second (Hz) by default when nothing else sets the frames."""


@dataclass(frozen=True, eq=False)
class RecordedStates:
    """`times` (s of simulated time, increasing) and `qpos` (one row of the model's nq joint
    positions per time) of a run."""

    times: np.ndarray
    qpos: np.ndarray

    def __post_init__(self):
        if self.qpos.ndim != 2 or len(self.times) != len(self.qpos):
            raise InputError("recorded states need one qpos row per time")

    def __len__(self) -> int:
        return len(self.times)

    def index_at(self, t: float) -> int:
        """The last state recorded at or before `t` s (the first one before it starts)."""
        return max(0, int(np.searchsorted(self.times, t, side="right")) - 1)


class StateRecorder:
    """A frame callback recording (time, qpos); `hz` is its rate (Hz of simulated time) when
    it alone sets the frames (with a video or a viewer it records at their frames)."""

    def __init__(self, hz: float = RECORD_HZ):
        if not (isinstance(hz, int | float) and math.isfinite(hz) and hz > 0):
            raise InputError(f"the recording rate must be a positive number, got {hz!r}")
        self.hz = float(hz)
        self._times: list[float] = []
        self._qpos: list[np.ndarray] = []

    def __call__(self, world: World) -> None:
        self._times.append(float(world.data.time))
        self._qpos.append(world.data.qpos.copy())

    def states(self) -> RecordedStates:
        """What was recorded so far."""
        nq = 0 if not self._qpos else len(self._qpos[0])
        qpos = np.array(self._qpos) if self._qpos else np.zeros((0, nq))
        return RecordedStates(np.array(self._times, dtype=float), qpos)


def show_state(world: World, states: RecordedStates, k: int) -> None:
    """Put state `k` into the world (its data's qpos and time, positions recomputed): what a
    renderer or viewer draws next. It overwrites the world's current state."""
    if not 0 <= k < len(states):
        raise InputError(f"state {k} is not one of the {len(states)} recorded")
    if states.qpos.shape[1] != world.model.nq:
        raise InputError(
            f"states of {states.qpos.shape[1]} joint positions, the world has {world.model.nq}"
        )
    world.data.qpos[:] = states.qpos[k]
    world.data.qvel[:] = 0.0
    world.data.time = float(states.times[k])
    mujoco.mj_forward(world.model, world.data)
