"""Domains: every value grasps its part and is collision-free by an independent MuJoCo query;
built deterministically, shuffled by the seed, cached safely, explained when empty."""

import dataclasses

import mujoco
import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import HARDWARE_LOWER, HARDWARE_UPPER, HOME, world_T_tcp_batch
from assembly_cell.cell.world import World, set_part_pose, set_robot_configuration
from assembly_cell.planners.grasp.domains import (
    DEFAULT_PARAMS,
    DomainCache,
    DomainParams,
    DomainStats,
    build_domains,
    cache_key,
    clear_of_lying_parts,
    handoff_domain,
    handoff_part_poses,
    holding_configurations,
    least_torque_limit,
    operation_part_poses,
    shuffled,
    task_variables,
    value_torques,
)
from assembly_cell.planners.grasp.task_problem import build_problem
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InfeasibleError, InputError
from assembly_cell.scenarios.grasps import GRIPPER_TORQUE_LIMIT, task_grasps
from assembly_cell.scenarios.poses import Pose

TASKS = ("simple-chair", "chair", "stairs-3", "grid-2x2")


@pytest.fixture(scope="module")
def built(domain_cache):
    """Domains of the four tasks the issue names, built once into the run's cache."""
    out = {}
    for name in TASKS:
        task = builtin_task(name)
        checker = CollisionChecker(World(task))
        out[name] = (task, checker, domain_cache.domains(task, checker))
    return out


class IndependentQuery:
    """A one-robot world with the floor and every part, asked with plain mj_forward."""

    def __init__(self, task):
        self.world = World(task.parts, robots=1, goal=task.goal, cell_size=task.cell_size)
        m = self.world.model
        self.robot_geoms = set(self.world.robot(0).geom_ids.tolist())
        self.fingers = set(self.world.robot(0).finger_geom_ids.tolist())
        self.part_of = {
            int(g): p.name for p in self.world.parts for g in self.world.part(p.name).geom_ids
        }
        self.model = m
        self.far = {
            name: Pose((20.0 + k, 20.0, -5.0)) for k, name in enumerate(self.world.part_names)
        }

    def collisions(self, q, world_T_parts, grasped) -> list[tuple[str, str]]:
        w = self.world
        for name in w.part_names:
            set_part_pose(w, name, world_T_parts.get(name, self.far[name]))
        set_robot_configuration(w, 0, q)
        mujoco.mj_forward(w.model, w.data)
        hits = []
        for c in w.data.contact[: w.data.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 not in self.robot_geoms and g2 not in self.robot_geoms:
                continue
            other = g2 if g1 in self.robot_geoms else g1
            mine = g1 if other == g2 else g2
            if self.part_of.get(other) == grasped and mine in self.fingers:
                continue
            hits.append((self.model.geom(mine).name, self.model.geom(other).name))
        return hits


@pytest.mark.parametrize("name", TASKS)
def test_no_domain_is_empty(built, name):
    task, _, domains = built[name]
    assert set(domains) == set(task_variables(task))
    empty = [v for v, d in domains.items() if len(d) == 0]
    assert not empty, [domains[v].stats.explain(str(v)) for v in empty]


@pytest.mark.parametrize("name", TASKS)
def test_every_value_grasps_its_part_within_1mm(built, name):
    task, _, domains = built[name]
    for v, d in domains.items():
        op = task.sequence[v.op]
        tcp = world_T_tcp_batch(d.configs)
        for i, label in enumerate(d.labels):
            assert label.part in task.assembly_parts(v.assembly)
            grasp = task_grasps(task, label.part)[label.grasp]
            want = task.world_T_part(op, label.part) @ grasp.part_T_tcp
            got = Pose.from_matrix(tcp[i])
            dp, da = got.distance(want)
            assert dp < 1e-3 and da < 1e-3, (v, i, dp, da)
        arm = d.configs[:, 3:]
        assert np.all(arm >= HARDWARE_LOWER - 1e-9) and np.all(arm <= HARDWARE_UPPER + 1e-9)


@pytest.mark.parametrize("name", TASKS)
def test_every_value_is_collision_free_by_an_independent_query(built, name):
    task, _, domains = built[name]
    query = IndependentQuery(task)
    for v, d in domains.items():
        poses = operation_part_poses(task, v.op)
        for q, label in zip(d.configs, d.labels, strict=True):
            hits = query.collisions(q, poses, label.part)
            assert not hits, (v, label, hits)


def test_domains_are_deterministic_and_the_seed_only_reorders(tmp_path):
    task = builtin_task("stairs-1")
    checker = CollisionChecker(World(task))
    a = build_domains(task, checker, DomainParams(base_samples=4))
    b = build_domains(task, checker, DomainParams(base_samples=4))
    for v in a:
        assert a[v].labels == b[v].labels
        np.testing.assert_array_equal(a[v].configs, b[v].configs)
    s1, s2 = shuffled(a, 1), shuffled(a, 2)
    reordered = 0
    for v in a:
        rows = {tuple(r) for r in a[v].configs.round(12)}
        assert {tuple(r) for r in s1[v].configs.round(12)} == rows
        reordered += s1[v].labels != s2[v].labels
    assert reordered > 0


def test_cache_hit_rebuild_on_corruption_and_deletion(tmp_path):
    task = builtin_task("stairs-1")
    checker = CollisionChecker(World(task))
    cache = DomainCache(tmp_path)
    first = cache.domains(task, checker)
    assert (cache.builds, cache.hits) == (1, 0)
    again = cache.domains(task, checker)
    assert (cache.builds, cache.hits) == (1, 1)
    for v in first:
        np.testing.assert_array_equal(first[v].configs, again[v].configs)
        assert first[v].labels == again[v].labels
    (entry,) = list(tmp_path.glob("*.npz"))
    entry.write_bytes(b"not a numpy archive")
    rebuilt = cache.domains(task, checker)
    assert cache.builds == 2
    assert {v: len(d) for v, d in rebuilt.items()} == {v: len(d) for v, d in first.items()}
    entry.unlink()
    cache.domains(task, checker)
    assert cache.builds == 3
    other = DomainCache(tmp_path).domains(task, checker, DomainParams(base_samples=3))
    assert len(list(tmp_path.glob("*.npz"))) == 2 and other


def test_an_unreachable_operation_is_explained():
    task = builtin_task("stairs-1")
    op = task.operations[0]
    high = dataclasses.replace(op, world_T_goal=Pose(op.world_T_goal.pos + [0, 0, 1.5]))
    task = dataclasses.replace(task, operations=(high,))
    checker = CollisionChecker(World(task))
    domains = build_domains(task, checker, DomainParams(base_samples=3))
    with pytest.raises(InfeasibleError) as err:
        build_problem(task, domains, checker)
    message = str(err.value)
    assert op.name in message and "base samples" in message and "out of reach" in message


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "2", True, None])
def test_the_torque_limit_is_checked(bad):
    with pytest.raises(InputError, match="torque limit"):
        DomainParams(torque_limit=bad)


def test_the_torque_limit_is_a_domain_parameter_in_the_cache_key():
    assert DEFAULT_PARAMS.torque_limit == GRIPPER_TORQUE_LIMIT == 1.0
    assert not DEFAULT_PARAMS.stability_relaxed
    assert DomainParams(torque_limit=2).torque_limit == 2.0
    assert DomainParams(torque_limit=2).stability_relaxed
    assert not DomainParams(torque_limit=0.5).stability_relaxed
    task = builtin_task("stairs-1")
    keys = {cache_key(task, DomainParams(torque_limit=t)) for t in (1.0, 0.5, 2.0)}
    assert len(keys) == 3
    assert cache_key(task, DomainParams(torque_limit=1)) == cache_key(task, DEFAULT_PARAMS)


def test_the_robot_model_is_in_the_cache_key(tmp_path, monkeypatch):
    """A changed YouBot model (here the TCP site moved 1 mm) or scene gives a new key; a
    byte-identical copy does not."""
    from assembly_cell import models

    task = builtin_task("stairs-1")
    before = cache_key(task, DEFAULT_PARAMS)
    text = models.YOUBOT_XML.read_text()
    copy = tmp_path / "youbot.xml"
    copy.write_text(text)
    monkeypatch.setattr(models, "YOUBOT_XML", copy)
    assert cache_key(task, DEFAULT_PARAMS) == before
    assert '<site name="tcp" pos="0 0 0.0564"/>' in text
    copy.write_text(
        text.replace('<site name="tcp" pos="0 0 0.0564"/>', '<site name="tcp" pos="0 0 0.0574"/>')
    )
    moved = cache_key(task, DEFAULT_PARAMS)
    assert moved != before
    scene = tmp_path / "scene.xml"
    scene.write_text(models.YOUBOT_SCENE_XML.read_text() + "\n")
    monkeypatch.setattr(models, "YOUBOT_SCENE_XML", scene)
    assert cache_key(task, DEFAULT_PARAMS) not in (before, moved)


def test_a_lower_torque_limit_keeps_exactly_the_values_still_stable(tmp_path):
    """Each grasp samples from its own generator, so lowering the limit only removes the
    values of the grasps that become unstable; the least limit empties no domain, and just
    below it the variable that sets it is empty."""
    task = builtin_task("stairs-1")
    checker = CollisionChecker(World(task))
    cache = DomainCache(tmp_path)
    params = DomainParams(base_samples=4)
    high = cache.domains(task, checker, params)
    limit, worst = least_torque_limit(task, high)
    # A 28 g plate whose nearest grasp is about 55 mm from its centre of mass: 0.015 N m.
    assert 0.005 < limit < 0.05
    low = cache.domains(task, checker, dataclasses.replace(params, torque_limit=limit))
    assert (cache.builds, len(list(tmp_path.glob("*.npz")))) == (2, 2)
    removed = 0
    for v, d in high.items():
        keep = value_torques(task, v, d) <= limit
        assert low[v].labels == tuple(lab for lab, k in zip(d.labels, keep, strict=True) if k)
        np.testing.assert_array_equal(low[v].configs, d.configs[keep])
        assert len(low[v]) > 0
        removed += int((~keep).sum())
    assert removed > 0
    tighter = dataclasses.replace(params, torque_limit=limit * 0.999)
    below = build_domains(task, checker, tighter, holders={})
    assert len(below[worst]) == 0
    # Left to choose, that input gets a second holder (docs/holders.md).
    shared = build_domains(task, checker, tighter)
    assert shared[worst].stats.holders == 2 and len(shared[worst]) > 0
    assert shared[dataclasses.replace(worst, holder=1)] is shared[worst]


def test_a_too_heavy_assembly_is_named_with_the_option():
    task = builtin_task("stairs-1")
    checker = CollisionChecker(World(task))
    domains = build_domains(task, checker, DomainParams(base_samples=3, torque_limit=1e-4))
    assert all(len(d) == 0 and d.stats.too_heavy for d in domains.values())
    with pytest.raises(InfeasibleError) as err:
        build_problem(task, domains, checker)
    message = str(err.value)
    assert "grasp_landing" in message and "0.028 kg" in message and "too heavy" in message
    assert "0.0001 N m" in message and "--torque-limit" in message


def test_the_explanation_says_what_removed_the_values():
    heavy = DomainStats(
        grasps=10,
        unstable_grasps=9,
        base_samples=24,
        assembly_collision=24,
        mass_kg=1.008,
        least_unstable_torque=1.2345,
    )
    message = heavy.explain("x")
    assert "1.01 kg" in message and "9 of 10 grasps" in message and "1.23 N m" in message
    assert "24 assembly collision" in message and "--torque-limit" in message
    light = DomainStats(grasps=10, unstable_grasps=2, base_samples=192, unreachable=192)
    assert not light.too_heavy and "--torque-limit" not in light.explain("x")
    assert "192 out of reach" in light.explain("x")


@pytest.fixture(scope="module")
def stairs2():
    task = builtin_task("stairs-2")
    return task, CollisionChecker(World(task))


def test_a_robot_on_a_lying_part_is_not_clear_of_it(stairs2):
    """Hand-checked: stairs-2's parts lie flat at (+-2.4, 0), (0, 2.4), ...; a robot standing
    on tread1 touches it, one in the open or on riser1 (the assembly handed off, not lying)
    does not."""
    task, checker = stairs2
    tread = task.part("tread1").world_T_initial.pos
    riser = task.part("riser1").world_T_initial.pos
    configs = np.array([np.r_[xy, 0.0, HOME] for xy in (tread[:2], (3.5, 3.5), riser[:2])])
    assert clear_of_lying_parts(task, "riser1", configs, checker).tolist() == [False, True, True]
    assert clear_of_lying_parts(task, "tread1", configs, checker).tolist() == [True, True, False]
    assert clear_of_lying_parts(task, "stairs", configs, checker).tolist() == [True] * 3


def test_a_hand_off_domain_next_to_a_lying_part_keeps_no_value_touching_it(stairs2):
    """riser1 held 40 cm from tread1 (lying on the floor): exactly the values of the unfiltered
    domain that touch tread1 or another lying part by an independent query are dropped."""
    task, checker = stairs2
    params = DomainParams(base_samples=4)
    world_T_goal = Pose((-2.0, 0.0, 0.25)) @ task.goal["riser1"].inverse()
    domain = handoff_domain(task, "riser1", world_T_goal, checker, params)
    key = ("handoff", "riser1", world_T_goal.pos.tolist(), world_T_goal.quat.tolist())
    poses = handoff_part_poses(task, "riser1", world_T_goal)
    raw = holding_configurations(task, "riser1", poses, checker, params, key)
    lying = {p.name: p.world_T_initial for p in task.parts if p.name != "riser1"}
    query = IndependentQuery(task)
    touching = [bool(query.collisions(q, lying, None)) for q in raw.configs]
    assert 0 < sum(touching) < len(raw)
    kept = [i for i, t in enumerate(touching) if not t]
    np.testing.assert_array_equal(domain.configs, raw.configs[kept])
    assert domain.labels == tuple(raw.labels[i] for i in kept)
    assert domain.stats.lying_part_collision == sum(touching)
    assert domain.stats.kept == len(domain)
    assert "on a part lying on the floor" in dataclasses.replace(domain.stats, kept=0).explain("x")


def test_holding_beyond_the_stated_share_of_the_efforts_is_labelled_relaxed():
    from assembly_cell.planners.grasp.domains import STATIC_EFFORT_FRACTION, DomainParams

    assert STATIC_EFFORT_FRACTION == 0.95
    assert not DomainParams().stability_relaxed
    assert DomainParams(effort_fraction=0.9).stability_relaxed is False
    assert DomainParams(effort_fraction=1.0).stability_relaxed is True
    with pytest.raises(InputError, match="effort fraction"):
        DomainParams(effort_fraction=0.0)
