"""ScheduleParams: every field documented with its unit, defaults as the benchmarks ran them."""

import math
from dataclasses import fields

from assembly_cell.planners.motion.planning import Resolution
from assembly_cell.planners.scheduling.params import ScheduleParams


def test_every_field_is_documented_in_the_attribute_table():
    doc = ScheduleParams.__doc__
    for f in fields(ScheduleParams):
        assert f"\n        {f.name}: " in doc, f.name
    assert "SI units" in doc


def test_defaults_are_unchanged():
    p = ScheduleParams()
    assert (p.rrt_checks, p.rrt_time_s, p.base_rrt_checks, p.base_rrt_time_s) == (
        20000,
        10.0,
        6000,
        5.0,
    )
    assert (p.approach_m, p.insert_m, p.settle_s, p.coarse_min_m) == (0.08, 0.06, 0.3, 1.0)
    assert p.resolution == Resolution(0.02, math.radians(3.0))
    assert p.fine_resolution == Resolution(0.01, math.radians(1.0))
    assert p.coarse_resolution == Resolution(0.05, math.radians(6.0))
    assert (p.park_spots, p.back_out_directions, p.reorders) == (3, 16, 4)
    assert p.back_out_m == (0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6)
    assert (p.speed_scale, p.joint_velocity, p.base_speed, p.base_yaw_rate) == (1.0, 0.8, 0.8, 1.0)
    assert (p.fine_speed, p.ease_s) == (0.5, 0.6)
    assert (p.clearance_m, p.near_clearance_m, p.near_end_m, p.unstick_m) == (
        0.03,
        0.01,
        0.3,
        0.005,
    )
    assert p.lift_reach_m == (0.0, 0.02, 0.04, 0.07, 0.1)
    assert p.slide_out_m == 0.3
    assert p.raise_base_m == (0.0, -0.05, 0.05, -0.1, 0.1, -0.15, 0.15)
    assert (p.parallel, p.parallel_dt_s, p.parallel_delays) == (True, 0.02, (0.0, 0.25, 0.5, 0.75))
    assert p.motion_planner == "rrt-connect"
    assert len(fields(ScheduleParams)) == 32  # every one asserted above
