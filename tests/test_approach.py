"""How a robot comes to a grasp (planners.scheduling.events.EventSequence.approach): only the
last leg from the pre-grasp pose, straight along the TCP z, may pass where the part is. Without
a pre-grasp pose, grid-2x2's hand-off takers were planned ignoring the plate they were to take
(RRT paths of 10 to 16 s), drove their palms 8 mm into it and pushed the giver's wrist round:
the grasps seated 19 and 41 mm off and the last cell's fasten failed."""

import numpy as np

from assembly_cell.planners.scheduling.events import EventSequence


class _Recorder:
    """Stands in for the nearby poses, the parking planner and the straight TCP move."""

    def __init__(self, pre):
        self.pre = pre
        self.calls = []

    def backed_off(self, state, robot, q):
        return self.pre

    def base_backed(self, state, robot, pre):
        return None

    def plan_move(self, state, robot, goal, name, **kwargs):
        self.calls.append(("plan", name, kwargs.get("ignore", ())))

    def straight(self, state, robot, goal, name, *, ignore=(), exclude=None, check=True):
        self.calls.append(("straight", name, ignore))


def _events(pre) -> tuple[EventSequence, _Recorder]:
    rec = _Recorder(pre)
    events = object.__new__(EventSequence)
    events.nearby = rec
    events.parking = rec
    events.straight_tcp_move = rec.straight
    return events, rec


def test_with_a_pre_grasp_only_the_last_straight_leg_ignores_the_part():
    events, rec = _events(np.zeros(8))
    events.approach(None, 1, np.ones(8), "plate", "taker robot 1", None)
    assert rec.calls == [
        ("plan", "taker robot 1: to pre-grasp", ()),
        ("straight", "taker robot 1: approach", ("plate",)),
    ]


def test_without_a_pre_grasp_the_way_to_the_grasp_counts_the_part():
    events, rec = _events(None)
    events.approach(None, 1, np.ones(8), "plate", "taker robot 1", None)
    assert rec.calls == [("straight", "taker robot 1: approach", ())]
