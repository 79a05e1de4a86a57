"""The symbolic cell state a schedule is planned on, and the steps planned so far.

The cell is tracked symbolically while planning: every robot's configuration, what it holds
(the parts' poses in its TCP frame, fixed at the grasp), where the resting parts are, where the
robots are parked or wait. `snapshot` copies all of it so that a few planned moves can be undone
(an operation's inputs brought in another order, see `events`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from assembly_cell.cell.kinematics import world_T_tcp
from assembly_cell.cell.steps import Move
from assembly_cell.planners.scheduling.errors import ExcludeKey
from assembly_cell.planners.scheduling.results import MoveStat
from assembly_cell.scenarios.poses import Pose
from assembly_cell.scenarios.task import Task


@dataclass(frozen=True)
class HoldingTeam:
    """Robots still holding an operation's output until a hand-off at its site takes it."""

    prefix: str
    robots: tuple[int, ...]
    exclude_of: Mapping[int, ExcludeKey]


@dataclass
class CellState:
    """Everything planning changes (mutable: moves update it in place; `snapshot` copies).

    Attributes:
        q: robots x 8 configurations (base x, y in m, yaw and arm joints in rad).
        grip: robot -> the part it grips.
        held: robot -> part -> tcp_T_part, the parts it holds rigidly.
        resting: part -> world_T_part of the parts lying or standing free.
        steps: the steps planned so far, in order.
        stats: how each planned move was found.
        carried: step index of a move -> what its robot carried (part -> tcp_T_part).
        moves: moves planned so far (count; seeds RRT-Connect).
        spot_of: robot -> the parking spot it stands at.
        stranded: robot -> (name, exclude key) of the park move it could not make.
        waits: names of the park moves replaced by waiting.
        released_pose: robot -> world pose of the part it last let go of.
        holding_team: the team that keeps holding until a hand-off, if any.
    """

    q: np.ndarray
    grip: dict[int, str] = field(default_factory=dict)
    held: dict[int, dict[str, Pose]] = field(default_factory=dict)
    resting: dict[str, Pose] = field(default_factory=dict)
    steps: list = field(default_factory=list)
    stats: list[MoveStat] = field(default_factory=list)
    carried: dict[int, dict[str, Pose]] = field(default_factory=dict)
    moves: int = 0
    spot_of: dict[int, int] = field(default_factory=dict)
    stranded: dict[int, tuple[str, ExcludeKey | None]] = field(default_factory=dict)
    waits: list[str] = field(default_factory=list)
    released_pose: dict[int, Pose] = field(default_factory=dict)
    holding_team: HoldingTeam | None = None

    @classmethod
    def initial(cls, task: Task, parking: np.ndarray) -> CellState:
        """Every robot at its parking spot, every part at its initial pose."""
        return cls(
            q=np.array(parking, dtype=float),
            resting={p.name: p.world_T_initial for p in task.parts},
            spot_of={r: r for r in range(len(parking))},
        )

    def snapshot(self) -> CellState:
        """An independent copy: nothing done to either afterwards changes the other (poses,
        steps and stats are immutable, so the containers are copied, not their items)."""
        return CellState(
            q=self.q.copy(),
            grip=dict(self.grip),
            held={r: dict(h) for r, h in self.held.items()},
            resting=dict(self.resting),
            steps=list(self.steps),
            stats=list(self.stats),
            carried={k: dict(v) for k, v in self.carried.items()},
            moves=self.moves,
            spot_of=dict(self.spot_of),
            stranded=dict(self.stranded),
            waits=list(self.waits),
            released_pose=dict(self.released_pose),
            holding_team=self.holding_team,
        )

    def restore(self, snap: CellState) -> None:
        """Go back to `snap` (which stays untouched, so it can be restored again)."""
        copy = snap.snapshot()
        for name in self.__dataclass_fields__:
            setattr(self, name, getattr(copy, name))

    def part_poses(self, exclude_robot: int | None = None) -> dict[str, Pose]:
        """World poses of all parts (those `exclude_robot` holds left out)."""
        out = dict(self.resting)
        for r, parts in self.held.items():
            if r == exclude_robot:
                continue
            world_T_tcp_r = world_T_tcp(self.q[r])
            for name, tcp_T_part in parts.items():
                out[name] = world_T_tcp_r @ tcp_T_part
        return out

    def others(self, robot: int) -> list[np.ndarray]:
        """The configurations of the robots other than `robot`."""
        return [self.q[j] for j in range(len(self.q)) if j != robot]

    def take(self, robot: int, part: str, parts: Mapping[str, Pose]) -> None:
        """Robot grasps `part`; it now holds every part of `parts` (world poses)."""
        tcp_T_world = world_T_tcp(self.q[robot]).inverse()
        self.held[robot] = {n: tcp_T_world @ p for n, p in parts.items()}
        self.grip[robot] = part
        for n in parts:
            self.resting.pop(n, None)
        for r in list(self.held):
            if r != robot:
                for n in parts:
                    self.held[r].pop(n, None)
                if not self.held[r]:
                    del self.held[r]

    def share(self, robot: int, part: str, parts: Mapping[str, Pose]) -> None:
        """Robot grasps `part` of an assembly others hold too: it holds every part of `parts`
        (world poses) with them (several holders, docs/holders.md)."""
        tcp_T_world = world_T_tcp(self.q[robot]).inverse()
        self.held[robot] = {n: tcp_T_world @ p for n, p in parts.items()}
        self.grip[robot] = part
        for n in parts:
            self.resting.pop(n, None)

    def let_go(self, robot: int) -> str:
        """Robot opens its gripper; the part it gripped."""
        self.held.pop(robot, None)
        return self.grip.pop(robot)

    def add_move(self, move: Move, stat: MoveStat, end: np.ndarray) -> None:
        """Append a planned move; its robot is at `end` (8-vector) afterwards."""
        self.carried[len(self.steps)] = dict(self.held.get(move.robot, {}))
        self.steps.append(move)
        self.stats.append(stat)
        self.q[move.robot] = end
        self.moves += 1
