"""The planning pipeline on real MuJoCo domains: plans are valid by fresh queries, hand-offs
join their operations, plan files round-trip and foreign or broken plans are refused."""

import dataclasses
import json

import numpy as np
import pytest

from assembly_cell.cell.collision import CollisionChecker
from assembly_cell.cell.kinematics import HOME
from assembly_cell.cell.world import World
from assembly_cell.models import YOUBOT_XML
from assembly_cell.planners.grasp import planning
from assembly_cell.planners.grasp.anytime import anytime
from assembly_cell.planners.grasp.config import PlanningConfig
from assembly_cell.planners.grasp.csp import Label, Variable
from assembly_cell.planners.grasp.domains import (
    DEFAULT_PARAMS,
    Domain,
    DomainCache,
    DomainParams,
    label_torque,
    shuffled,
)
from assembly_cell.planners.grasp.handoff_gap import HANDOFF_GAP_M, HandoffGap
from assembly_cell.planners.grasp.plan_file import (
    HandoffStep,
    Holding,
    LinkState,
    Plan,
    load_plan,
    save_plan,
    task_digest,
)
from assembly_cell.planners.grasp.planning import (
    HandoffError,
    _regrasp_at,
    _Site,
    holdings,
    plan_handoff,
    plan_task,
)
from assembly_cell.planners.grasp.task_problem import build_problem
from assembly_cell.planners.grasp.verification import verify_plan
from assembly_cell.planners.motion.clearance import Clearance
from assembly_cell.scenarios.builtin import builtin_task
from assembly_cell.scenarios.errors import InputError, PlanFileError


@pytest.fixture(scope="module")
def cache(domain_cache):
    return domain_cache


@pytest.fixture(scope="module")
def stairs2():
    task = builtin_task("stairs-2")
    return task, CollisionChecker(World(task))


@pytest.mark.parametrize(
    "planner, local_search", [("naive", "min-conflicts"), ("anytime", "backtracking")]
)
def test_stairs2_plans_without_regrasps_and_verifies(stairs2, cache, planner, local_search):
    """stairs-2 has a zero-regrasp plan: naive finds it, and so does Algorithm 1 with the
    complete local search (Proposition 2); min-conflicts may stop short of it."""
    task, checker = stairs2
    result = plan_task(
        task,
        checker,
        PlanningConfig(
            planner=planner,
            seed=0,
            patience_s=None,
            time_limit_s=120.0,
            local_search=local_search,
        ),
        cache=cache,
    )
    plan = result.plan
    assert plan.regrasps == 0 and plan.handoffs == 0
    assert all(link.transfer for link in plan.links)
    assert verify_plan(plan, task, checker) == []
    gp = result.grasp_plan
    assert gp.imposed <= gp.transfers
    assert result.collision_checks > 0


@pytest.fixture(scope="module")
def regrasp_plan(stairs2, cache):
    """Patience 0 stops Algorithm 1 at its first plan, so Algorithm 2 has regrasps to plan."""
    task, checker = stairs2
    return plan_task(
        task, checker, PlanningConfig(planner="anytime", seed=3, patience_s=0.0), cache=cache
    )


def test_handoffs_join_the_operations_and_do_not_collide(stairs2, regrasp_plan):
    task, checker = stairs2
    plan = regrasp_plan.plan
    assert plan.regrasps > 0
    assert plan.handoffs >= plan.regrasps
    assert len(regrasp_plan.regrasp_plans) == plan.regrasps
    assert all(rp.elapsed_s > 0 for rp in regrasp_plan.regrasp_plans)
    for link in plan.links:
        if link.transfer:
            continue
        former = task.sequence[link.former]
        used = {plan.values[Variable(link.former, a)].label for a in former.inputs}
        assert link.handoffs[0].giver.label in used
        required = plan.values[Variable(link.latter, link.assembly)].label
        assert link.handoffs[-1].taker.label == required
        for step in link.handoffs:
            assert not checker.robots_collide(step.giver.config, step.taker.config)
    assert verify_plan(plan, task, checker) == []


def test_plan_file_round_trip(stairs2, regrasp_plan, tmp_path):
    task, _ = stairs2
    path = tmp_path / "plan.json"
    save_plan(regrasp_plan.plan, path)
    loaded = load_plan(path, task)
    assert loaded.values.keys() == regrasp_plan.plan.values.keys()
    for v, h in loaded.values.items():
        assert h.label == regrasp_plan.plan.values[v].label
        np.testing.assert_array_equal(h.config, regrasp_plan.plan.values[v].config)
    assert loaded.links == tuple(loaded.links) and len(loaded.links) == len(regrasp_plan.plan.links)
    assert loaded.to_json() == regrasp_plan.plan.to_json()
    assert loaded.torque_limit_n_m == DEFAULT_PARAMS.torque_limit == 1.0
    older = regrasp_plan.plan.to_json()
    del older["torque_limit_n_m"]  # files of earlier versions did not record it
    path.write_text(json.dumps(older))
    assert load_plan(path, task).torque_limit_n_m is None
    for d in older["variables"] + older["links"]:
        assert d.pop("holder") == 0  # nor holders (docs/holders.md): all read as holder 0
        assert d.pop("swap", False) is False
    path.write_text(json.dumps(older))
    assert load_plan(path, task).values.keys() == regrasp_plan.plan.values.keys()
    assert {(link.holder, link.swap) for link in load_plan(path, task).links} == {(0, False)}


def test_a_plan_for_another_task_is_refused(regrasp_plan, tmp_path):
    path = tmp_path / "plan.json"
    save_plan(regrasp_plan.plan, path)
    with pytest.raises(PlanFileError, match="not for 'stairs-3'"):
        load_plan(path, builtin_task("stairs-3"))


@pytest.mark.parametrize(
    "mutate",
    [
        lambda d: d.pop("variables"),
        lambda d: d["variables"].pop(),
        lambda d: d["variables"][0].update(config=[0.0, 1.0]),
        lambda d: d["variables"][0].update(config=[float("nan")] * 8),
        lambda d: d["variables"][0].update(grasp=10_000),
        lambda d: d["links"].pop(),
        lambda d: d.update(format="other"),
        lambda d: d.update(torque_limit_n_m=-1.0),
        lambda d: d.update(torque_limit_n_m="heavy"),
    ],
)
def test_a_broken_plan_file_is_refused_with_a_message(stairs2, regrasp_plan, tmp_path, mutate):
    task, _ = stairs2
    data = regrasp_plan.plan.to_json()
    mutate(data)
    path = tmp_path / "broken.json"
    path.write_text(json.dumps(data))
    with pytest.raises(PlanFileError):
        load_plan(path, task)
    path.write_text("{ not json")
    with pytest.raises(PlanFileError, match="cannot read"):
        load_plan(path, task)


def test_a_plan_with_colliding_configurations_fails_verification(stairs2, regrasp_plan):
    task, checker = stairs2
    plan = regrasp_plan.plan
    op = max(plan.values, key=lambda v: v.op).op
    a, b = [v for v in plan.values if v.op == op][:2]
    moved = dict(plan.values)
    moved[b] = Holding(moved[b].label, moved[a].config)
    problems = verify_plan(dataclasses.replace(plan, values=moved), task, checker)
    assert any("collide" in p for p in problems)
    assert any("mm from grasp" in p for p in problems)


STRENGTH_RELAXED = DomainParams(effort_fraction=100.0)
"""The domains without the arm-joint effort check: at the real efforts stairs-9's long partial
staircases do not plan with one holder (models/youbot/README.md); the tests using this are
about the hand-off search on that problem, not about the robot."""


def test_anytime_profile_never_increases_on_simple_chair(cache):
    task = builtin_task("simple-chair")
    checker = CollisionChecker(World(task))
    for seed in (0, 1):
        try:
            result = plan_task(
                task,
                checker,
                PlanningConfig(seed=seed, patience_s=1.0),
                cache=cache,
            )
        except Exception as exc:  # Algorithm 2 may fail; Algorithm 1's profile is what is tested
            pytest.fail(f"simple-chair seed {seed}: {exc}")
        profile = [r for _, r in result.grasp_plan.profile]
        assert profile == sorted(profile, reverse=True)
        assert result.plan.regrasps <= profile[0]
        times = [t for t, _ in result.grasp_plan.profile]
        assert times == sorted(times)


def test_naive_meets_its_deadline(cache):
    task = builtin_task("grid-2x2")
    checker = CollisionChecker(World(task))
    cache.domains(task, checker)
    with pytest.raises(Exception) as err:
        plan_task(task, checker, PlanningConfig(planner="naive", time_limit_s=0.5), cache=cache)
    assert "ran out of time" in str(err.value)


def test_grid_2x2_plans_at_the_real_strength(cache):
    """With the grids' 220 mm plates five YouBots fit around its last cell (op 19: grid_3 and
    the four plates of cell 1_1), which had no collision-free assignment with the stairs'
    150 mm plates (their bases collide): the exact planner proves 7 regrasps at the real wrist
    and arm efforts, one holder per input, and the plan with its hand-offs verifies."""
    task = builtin_task("grid-2x2")
    checker = CollisionChecker(World(task))
    result = plan_task(task, checker, PlanningConfig(planner="exact", seed=0), cache=cache)
    assert result.grasp_plan.optimal and result.grasp_plan.lower_bound == 7
    assert result.plan.regrasps == 7
    assert set(result.plan.holder_counts().values()) == {1}
    assert [len(op.inputs) for op in task.operations] == [4, 5, 5, 5]
    assert verify_plan(result.plan, task, checker) == []


def test_unknown_planner_is_bad_input(stairs2, cache):
    task, checker = stairs2
    with pytest.raises(InputError, match="unknown planner"):
        plan_task(task, checker, PlanningConfig(planner="greedy"), cache=cache)


def test_naive_finds_the_zero_regrasp_plan_of_simple_chair(cache):
    task = builtin_task("simple-chair")
    checker = CollisionChecker(World(task))
    result = plan_task(
        task,
        checker,
        PlanningConfig(planner="naive", seed=0, time_limit_s=120.0),
        cache=cache,
    )
    assert result.plan.regrasps == 0 and result.plan.handoffs == 0
    assert verify_plan(result.plan, task, checker) == []


@pytest.fixture(scope="module")
def stairs9(cache):
    """Issue 4's case: Algorithm 1's first plan on stairs-9 (seed 5) regrasps the partial
    staircase stairs8 (17 plates) between step8 and step9; Algorithm 2 for that link only.
    (Seed 5, not 0: with the real gripper's grasps, seed 0's team at step8 has a grasp that
    carries stairs8 within 1 N m (0.59), which is not the case under test; seed 5's least is
    1.50 N m.)"""
    task = builtin_task("stairs-9")
    checker = CollisionChecker(World(task))
    domains = shuffled(cache.domains(task, checker, STRENGTH_RELAXED), 5)
    problem = build_problem(task, domains, checker)
    first = anytime(problem, patience=0.0, seed=5)
    csp, assignment = problem.csp, first.require()
    values = holdings(csp, domains, assignment)
    lid = next(i for i, lk in enumerate(csp.links) if lk.target.assembly == "stairs8")
    assert lid not in first.transfers
    former = csp.links[lid].sources[0][0].op
    team = tuple(h for v, h in values.items() if v.op == former)
    rp, steps, frame = plan_handoff(
        task, checker, csp, assignment, lid, team, cache=cache, params=STRENGTH_RELAXED
    )
    link = LinkState(former, csp.links[lid].target.op, "stairs8", False, False, steps, frame)
    plan = Plan(task.name, task_digest(task), "anytime", 0, values, (link,))
    return task, checker, plan, rp, (csp, assignment, lid, team)


def test_a_long_partial_staircase_is_handed_off_where_it_was_built(stairs9):
    """No grasp that built stairs8 (0.48 kg, 1.7 m) can hold it alone: its weight torque
    about each is beyond 1 N m, so no giver can carry it to a hand-off frame. The hand-off
    happens at the operation site: the giver is the operation's robot at its own
    configuration, and the first taker clears the whole team."""
    task, checker, plan, rp, _ = stairs9
    (link,) = plan.links
    former = task.sequence[link.former]
    team = [h for v, h in plan.values.items() if v.op == link.former]
    limit = DEFAULT_PARAMS.torque_limit
    carry = [label_torque(task, "stairs8", h.label, former.world_T_goal) for h in team]
    assert len(team) == 3 and min(carry) > limit
    assert rp.solved and len(link.handoffs) == rp.intermediate_steps + 1
    assert link.world_T_handoff == former.world_T_goal
    chain = link.handoffs
    assert any(np.array_equal(chain[0].giver.config, h.config) for h in team)
    assert chain[0].giver.label in {h.label for h in team}
    assert chain[-1].taker.label == plan.values[Variable(link.latter, "stairs8")].label
    assert not any(checker.robots_collide(h.config, chain[0].taker.config) for h in team)
    for step in chain:
        assert not checker.robots_collide(step.giver.config, step.taker.config)
        assert label_torque(task, "stairs8", step.taker.label, link.world_T_handoff) <= limit
    for before, after in zip(chain, chain[1:], strict=False):
        assert before.taker.label == after.giver.label
        np.testing.assert_array_equal(before.taker.config, after.giver.config)
    assert verify_plan(plan, task, checker) == []


def test_verification_checks_the_first_taker_against_the_operations_team(stairs9):
    task, checker, plan, _, _ = stairs9
    (link,) = plan.links
    giver = link.handoffs[0].giver
    mate = next(
        h
        for v, h in plan.values.items()
        if v.op == link.former and not np.array_equal(h.config, giver.config)
    )
    first = dataclasses.replace(link.handoffs[0], taker=Holding(mate.label, mate.config))
    moved = dataclasses.replace(link, handoffs=(first, *link.handoffs[1:]))
    problems = verify_plan(dataclasses.replace(plan, links=(moved,)), task, checker)
    assert any("at the operation site: the taker collides" in p for p in problems)


class _Crowded:
    """The real checker for domains, but every two robots collide."""

    def __init__(self, checker):
        self.configuration_collisions = checker.configuration_collisions

    def robots_collide(self, qa, qb) -> bool:
        return True


def test_a_regrasp_without_a_chain_says_why_at_every_site(stairs9, tmp_path):
    task, checker, _, _, (csp, assignment, lid, team) = stairs9
    with pytest.raises(HandoffError) as err:
        plan_handoff(
            task,
            _Crowded(checker),
            csp,
            assignment,
            lid,
            team,
            cache=DomainCache(tmp_path),
            params=STRENGTH_RELAXED,
        )
    message = str(err.value)
    assert "regrasps 'stairs8' (0.48 kg)" in message
    assert "no grasp of 'step8' can carry it away alone" in message and "> 1 N m" in message
    assert "the former operation's site: 3 givers/" in message
    assert "--torque-limit N_M relaxes the stability check (now 1 N m)" in message


def at(x, y, yaw=0.0):
    return np.r_[x, y, yaw, HOME]


@pytest.fixture(scope="module")
def measure(stairs2):
    """An independent open-finger distance between two robots (up to 5 cm)."""
    task, _ = stairs2
    clearance = Clearance(task, YOUBOT_XML, 0.05)

    def distance(qa, qb) -> float:
        clearance.place(object(), [qb], {})
        return clearance.distance(qa)

    return distance


def test_the_hand_off_gap_is_an_open_finger_distance_memoised(stairs2, measure):
    """Two robots side by side at y = 0 and y = 0.395 (yaw 0, arms home) do not touch (their
    wheels 9 mm apart keep the 8 mm base clearance) but stand within the 10 mm gap; at y = 0.8
    they are beyond the gap, and at x = 3 so far apart that the bounding
    spheres answer without MuJoCo."""
    task, checker = stairs2
    gap = HandoffGap.for_checker(task, checker)
    giver, close, apart = at(0.0, 0.0), at(0.0, 0.395), at(0.0, 0.8)
    assert not checker.robots_collide(giver, close)
    assert 0.0 < measure(giver, close) < HANDOFF_GAP_M
    assert gap.distance(giver, close) == pytest.approx(measure(giver, close), abs=1e-9)
    assert gap.too_close(giver, close) and gap.too_close(close, giver)
    assert gap.queries == 1  # the reverse pair was memoised
    assert not gap.too_close(giver, apart) and gap.distance(giver, apart) == HANDOFF_GAP_M
    assert gap.queries == 2
    assert gap.distance(giver, at(3.0, 0.0)) == HANDOFF_GAP_M
    assert gap.queries == 2  # far apart: no MuJoCo query
    assert not HandoffGap(task, gap=0.0).too_close(giver, close)
    with pytest.raises(InputError, match="hand-off gap"):
        HandoffGap(task, gap=-0.01)


def _domain(*values):
    """A hand-off domain of (label, configuration) values (the configurations need not grasp:
    Algorithm 2 only asks giver-taker pairs)."""
    return Domain(np.array([q for _, q in values]), [lab for lab, _ in values])


def test_algorithm_2_keeps_the_gap_between_giver_and_taker(stairs2):
    """Hand-checked: the giver (grasp A) at the origin, the takers (grasp B) 9 mm to its side
    or 40 cm further out. Without the gap Algorithm 2 hands over to the first, close taker; with
    it to the far one. With only the close taker it needs an intermediate (grasp C, 80 cm the
    other way), which keeps the gap from both."""
    task, checker = stairs2
    a, b, c = Label("riser1", 0), Label("riser1", 1), Label("riser1", 2)
    giver, close, far, other = at(0.0, 0.0), at(0.0, 0.395), at(0.0, 0.8), at(0.0, -0.8)
    site = _Site(task.handoff, "test")
    gap, none = HandoffGap.for_checker(task, checker), HandoffGap(task, gap=0.0)
    domain = _domain((a, giver), (b, close), (b, far))
    rp, steps = _regrasp_at(site, domain, {a}, b, checker, none, 3)
    assert rp.solved and len(steps) == 1
    np.testing.assert_array_equal(steps[0].taker.config, close)
    rp, steps = _regrasp_at(site, domain, {a}, b, checker, gap, 3)
    assert rp.solved and len(steps) == 1
    np.testing.assert_array_equal(steps[0].taker.config, far)
    assert gap.distance(steps[0].giver.config, steps[0].taker.config) >= HANDOFF_GAP_M
    domain = _domain((a, giver), (b, close), (c, other))
    rp, steps = _regrasp_at(site, domain, {a}, b, checker, none, 3)
    assert rp.solved and rp.intermediate_steps == 0
    rp, steps = _regrasp_at(site, domain, {a}, b, checker, gap, 3)
    assert rp.solved and rp.intermediate_steps == 1
    assert [s.taker.label for s in steps] == [c, b]
    for step in steps:
        assert gap.distance(step.giver.config, step.taker.config) >= HANDOFF_GAP_M
    rp, _ = _regrasp_at(site, domain, {a}, b, checker, gap, 0)
    assert not rp.solved


def test_planned_hand_offs_keep_the_gap_by_an_independent_measure(stairs2, regrasp_plan, measure):
    task, _ = stairs2
    steps = [
        (link, s, step)
        for link in regrasp_plan.plan.links
        for s, step in enumerate(link.handoffs)
        if not (s == 0 and link.world_T_handoff == task.sequence[link.former].world_T_goal)
    ]
    assert steps
    for _, _, step in steps:
        assert measure(step.giver.config, step.taker.config) >= HANDOFF_GAP_M


def test_verification_rejects_a_giver_and_taker_closer_than_the_gap(stairs2, regrasp_plan):
    task, checker = stairs2
    plan = regrasp_plan.plan
    lid, link = next(
        (i, lk)
        for i, lk in enumerate(plan.links)
        if lk.handoffs and lk.world_T_handoff != task.sequence[lk.former].world_T_goal
    )

    def with_step(giver, taker):
        step = HandoffStep(
            Holding(link.handoffs[0].giver.label, giver),
            Holding(link.handoffs[-1].taker.label, taker),
        )
        links = list(plan.links)
        links[lid] = dataclasses.replace(link, handoffs=(step,))
        return verify_plan(dataclasses.replace(plan, links=tuple(links)), task, checker)

    problems = with_step(at(0.0, 0.0), at(0.0, 0.395))
    assert any("closer than the hand-off gap of 10 mm" in p for p in problems), problems
    assert not any("giver and taker collide" in p for p in problems)
    problems = with_step(at(0.0, 0.0), at(0.0, 0.8))
    assert not any("hand-off gap" in p for p in problems) and problems  # only out of reach
    problems = with_step(at(0.0, 0.0), at(0.0, 0.2))
    assert any("giver and taker collide" in p for p in problems)
    assert not any("hand-off gap" in p for p in problems)


def test_a_regrasp_algorithm_2_cannot_plan_drops_its_grasp_and_plans_again(
    stairs2, cache, monkeypatch
):
    """The first regrasp's chain and swap are made to fail once: the grasp its taker was to
    take leaves that variable's domain, the grasps are planned again, and the new plan holds
    another grasp there and verifies. Failing every time ends in HandoffError after
    HANDOFF_REPLANS replans."""
    task, checker = stairs2
    failed = []
    real_handoff, real_swap = planning.plan_handoff, planning.plan_swap

    def handoff_once(task_, checker_, csp, assignment, lid, *args, **kwargs):
        if not failed:
            k = csp.index[csp.links[lid].target]
            failed.append((csp.links[lid].target, csp.domains[k][assignment[k]]))
            raise HandoffError("made to fail")
        return real_handoff(task_, checker_, csp, assignment, lid, *args, **kwargs)

    def swap_after(*args, **kwargs):
        if len(failed) == 1:
            failed.append(None)
            raise HandoffError("made to fail too")
        return real_swap(*args, **kwargs)

    monkeypatch.setattr(planning, "plan_handoff", handoff_once)
    monkeypatch.setattr(planning, "plan_swap", swap_after)
    config = PlanningConfig(planner="anytime", seed=3, patience_s=0.0)
    result = plan_task(task, checker, config, cache=cache)
    target, label = failed[0]
    assert result.plan.values[target].label != label
    assert verify_plan(result.plan, task, checker) == []

    calls = []

    def never(*args, **kwargs):
        calls.append(1)
        raise HandoffError("never")

    monkeypatch.setattr(planning, "plan_handoff", never)
    monkeypatch.setattr(planning, "plan_swap", never)
    with pytest.raises(HandoffError, match="never; never"):
        plan_task(task, checker, config, cache=cache)
    assert len(calls) == 2 * (planning.HANDOFF_REPLANS + 1)


def test_the_callers_cache_counts_the_domains_plan_task_reads(stairs2, cache):
    """`plan` says whether domains were cached from its cache's hits: plan_task reads through
    the caller's cache, not a copy of it."""
    task, checker = stairs2
    plan_task(task, checker, PlanningConfig(planner="naive", seed=0), cache=cache)
    hits = cache.hits
    plan_task(task, checker, PlanningConfig(planner="naive", seed=0), cache=cache)
    assert cache.hits == hits + 1
