"""Specification of seqq.guidance: how a predator that senses nothing uses K (algorithm.md
gap 6)."""

from __future__ import annotations

import math
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq.arena import Arena
from seqq.guidance import TargetPicker, approach_point, nearest_action, pick_target
from seqq.knowledge import KnowledgeBase, Target


def arena_with(points, *, width=10.0, height=10.0, min_distance=0.6) -> Arena:
    arena = Arena(width, height, len(points), min_distance=min_distance, cell_size=1.0)
    for i, (x, y) in enumerate(points):
        arena.set_position(i, x, y)
    return arena


def target(prey: int, x: float, y: float) -> Target:
    return Target(key=prey, x=x, y=y, moving=0, seen_at=0)


def point(t: Target, k: int, d: float = 0.6, n: int = 8) -> tuple[float, float]:
    """Approach point k of t: at distance d in world direction k 2 pi / n."""
    return t.x + d * math.cos(k * 2 * math.pi / n), t.y + d * math.sin(k * 2 * math.pi / n)


# --- pick_target ---------------------------------------------------------------------------


def test_pick_target_of_an_empty_k_is_none():
    assert pick_target({}, {}, 1.0, 1.0) is None


def test_pick_target_prefers_the_nearest_when_claims_are_equal():
    targets = {0: target(0, 9.0, 9.0), 1: target(1, 2.0, 1.0), 2: target(2, 5.0, 5.0)}
    assert pick_target(targets, {}, 1.0, 1.0).key == 1
    assert pick_target(targets, {0: 1, 1: 1, 2: 1}, 1.0, 1.0).key == 1
    assert pick_target(targets, {}, 8.0, 8.0).key == 0


def test_pick_target_prefers_the_least_claimed_over_the_nearest():
    targets = {0: target(0, 9.0, 9.0), 1: target(1, 2.0, 1.0), 2: target(2, 5.0, 5.0)}
    # the nearest (1) has 2 claims, the middle one (2) 1, the farthest (0) none
    assert pick_target(targets, {1: 2, 2: 1}, 1.0, 1.0).key == 0
    # claims {1: 1, 2: 1, 0: 3}: among the least claimed (1 and 2) the nearer
    assert pick_target(targets, {0: 3, 1: 1, 2: 1}, 1.0, 1.0).key == 1
    assert pick_target(targets, {0: 3, 1: 2, 2: 1}, 1.0, 1.0).key == 2


def test_pick_target_breaks_exact_ties_by_k_order():
    # two targets equally claimed and equally far: the first entry of K
    targets = {4: target(4, 0.0, 2.0), 3: target(3, 2.0, 0.0)}
    assert pick_target(targets, {}, 0.0, 0.0).key == 4


# --- approach_point ------------------------------------------------------------------------


def test_approach_point_is_the_nearest_free_point_and_is_recorded():
    # robot at (7, 5.5), target at (5, 5); points at 0.6 in directions k * 45 degrees.
    # distances: k=0 (5.6, 5): 1.487; k=1 (5.424, 5.424): 1.578; k=7 (5.424, 4.576): 1.826
    arena = arena_with([(7.0, 5.5)])
    t = target(3, 5.0, 5.0)
    taken: set[tuple[int, int]] = set()
    assert approach_point(arena, 0, t, taken, 8) == pytest.approx((5.6, 5.0))
    assert taken == {(3, 0)}
    # the next predator (here the same robot) gets the next nearest, k=1
    assert approach_point(arena, 0, t, taken, 8) == pytest.approx(point(t, 1))
    assert taken == {(3, 0), (3, 1)}


def test_taken_points_are_per_target():
    arena = arena_with([(7.0, 5.5)])
    taken = {(9, 0)}  # point 0 of another prey
    assert approach_point(arena, 0, target(3, 5.0, 5.0), taken, 8) == pytest.approx((5.6, 5.0))
    assert taken == {(9, 0), (3, 0)}


def test_approach_point_skips_points_held_by_a_robot():
    # robot 1 at (5.7, 4.9) is 0.141 from point 0 (< 0.3 = min_distance / 2), 0.53 from
    # point 1 and 0.425 from point 7: point 0 is occupied, point 1 is the nearest free one
    arena = arena_with([(7.0, 5.5), (5.7, 4.9)])
    t = target(0, 5.0, 5.0)
    taken: set[tuple[int, int]] = set()
    assert approach_point(arena, 0, t, taken, 8) == pytest.approx(point(t, 1))
    assert taken == {(0, 1)}


def test_a_robot_standing_on_a_point_does_not_block_itself():
    arena = arena_with([(5.6, 5.0)])
    taken: set[tuple[int, int]] = set()
    assert approach_point(arena, 0, target(0, 5.0, 5.0), taken, 8) == pytest.approx((5.6, 5.0))
    assert taken == {(0, 0)}


def test_approach_point_skips_points_outside_the_arena():
    # target 0.3 from the left wall; the robot on the wall at (0, 5.1). Point 4 (-0.3, 5)
    # would be nearest (0.316) but lies outside, as do 3 and 5; point 2 (0.3, 5.6) is
    # sqrt(0.09 + 0.25) = 0.583 away, point 6 (0.3, 4.4) sqrt(0.09 + 0.49) = 0.762
    arena = arena_with([(0.0, 5.1)])
    t = target(1, 0.3, 5.0)
    taken: set[tuple[int, int]] = set()
    assert approach_point(arena, 0, t, taken, 8) == pytest.approx((0.3, 5.6))
    assert taken == {(1, 2)}


def test_approach_point_falls_back_to_the_target_when_every_point_is_taken():
    arena = arena_with([(7.0, 5.5)])
    t = target(2, 5.0, 5.0)
    taken = {(2, k) for k in range(8)}
    assert approach_point(arena, 0, t, taken, 8) == (5.0, 5.0)
    assert taken == {(2, k) for k in range(8)}


def test_approach_point_falls_back_when_no_point_is_in_the_arena():
    arena = arena_with([(0.1, 0.1)], width=0.5, height=0.5)
    taken: set[tuple[int, int]] = set()
    assert approach_point(arena, 0, target(0, 0.25, 0.25), taken, 8) == (0.25, 0.25)
    assert taken == set()


def test_approach_points_with_another_count():
    # 4 points: east, north, west, south; robot north-west of the target picks north
    arena = arena_with([(4.8, 6.5)])
    taken: set[tuple[int, int]] = set()
    assert approach_point(arena, 0, target(0, 5.0, 5.0), taken, 4) == pytest.approx((5.0, 5.6))
    assert taken == {(0, 1)}


@settings(max_examples=60, deadline=None)
@given(
    rx=st.floats(0, 10),
    ry=st.floats(0, 10),
    tx=st.floats(0, 10),
    ty=st.floats(0, 10),
    n_points=st.integers(1, 12),
    others=st.lists(st.tuples(st.floats(0, 10), st.floats(0, 10)), max_size=6),
)
def test_approach_point_is_a_free_in_bounds_point_or_the_target(rx, ry, tx, ty, n_points, others):
    arena = arena_with([(rx, ry), *others])
    t = target(0, tx, ty)
    taken: set[tuple[int, int]] = set()
    for _ in range(n_points + 1):
        before = set(taken)
        ax, ay = approach_point(arena, 0, t, taken, n_points)
        if (ax, ay) == (tx, ty) and taken == before:
            continue
        (new,) = taken - before
        assert new[0] == 0
        assert (ax, ay) == pytest.approx(point(t, new[1], n=n_points))
        assert 0.0 <= ax <= 10.0 and 0.0 <= ay <= 10.0
        assert arena.is_free(ax, ay, 0.3, exclude=0)
        # no free untaken in-bounds point is nearer
        d2 = (ax - rx) ** 2 + (ay - ry) ** 2
        for k in range(n_points):
            if (0, k) in taken:
                continue
            px, py = point(t, k, n=n_points)
            if 0 <= px <= 10 and 0 <= py <= 10 and arena.is_free(px, py, 0.3, exclude=0):
                assert (px - rx) ** 2 + (py - ry) ** 2 >= d2 - 1e-12
    assert len(taken) <= n_points


# --- nearest_action ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("heading", "bearing", "action"),
    [
        # action k points at heading + (k + 1/2) * 45 degrees
        (0.0, 0.1, 0),  # 5.7 degrees: nearest 22.5 (action 0)
        (0.0, math.pi / 2 - 0.01, 1),  # 89.4: nearest 67.5
        (0.0, math.pi / 2 + 0.01, 2),  # 90.6: nearest 112.5
        (0.0, -0.1, 7),  # -5.7 = 354.3: nearest 337.5
        (0.0, 3.5, 4),  # 200.5: nearest 202.5
        # heading 60 degrees, bearing 180: rel 120 -> action 2 at 60 + 112.5 = 172.5
        (math.pi / 3, math.pi, 2),
        # heading 343.8 degrees, bearing 11.5: rel 27.7 -> action 0
        (6.0, 0.2, 0),
        (3.0, 3.4, 0),
        (3.0, 2.9, 7),
    ],
)
def test_nearest_action_by_hand(heading, bearing, action):
    assert nearest_action(heading, bearing, 8) == action


@settings(max_examples=100, deadline=None)
@given(
    heading=st.floats(-10, 10),
    bearing=st.floats(-10, 10),
    n=st.sampled_from([1, 2, 4, 8, 16]),
)
def test_nearest_action_is_within_half_a_sector_of_the_bearing(heading, bearing, n):
    a = nearest_action(heading, bearing, n)
    assert 0 <= a < n
    width = 2 * math.pi / n
    direction = heading + (a + 0.5) * width
    diff = abs((direction - bearing + math.pi) % (2 * math.pi) - math.pi)
    assert diff <= width / 2 + 1e-9


# --- TargetPicker: pick_target's choice without the scan -----------------------------------


def _picker(side: float, limit: int | None = None) -> tuple[KnowledgeBase, TargetPicker]:
    kb = KnowledgeBase()
    return kb, TargetPicker(kb, (side, side, 1.0), limit=limit)


@pytest.mark.parametrize(("seed", "limit"), [(s, None) for s in range(6)] + [(0, 1), (1, 3)])
def test_target_picker_matches_pick_target_through_a_step(seed, limit):
    """Random sightings, claims and forgetting; every pick equals the scan, ties included."""
    rng = random.Random(seed)
    side = 40.0
    kb, picker = _picker(side, limit)
    for _ in range(3):  # three steps: the index is rebuilt after each reset
        claims: dict[int, int] = {}
        picker.reset(claims)
        for _ in range(400):
            r = rng.random()
            prey = rng.randrange(120)
            if r < 0.35:
                # coarse coordinates make exact distance ties frequent
                x, y = rng.randrange(41) * 1.0, rng.randrange(41) * 1.0
                picker.observe(prey, x, y, 0)
            elif r < 0.45:
                picker.forget(prey)
            elif r < 0.65:
                picker.claim(prey)
            else:
                x, y = rng.uniform(0, side), rng.uniform(0, side)
                if rng.random() < 0.3:
                    x, y = float(rng.randrange(41)), float(rng.randrange(41))
                expected = pick_target(kb.targets, claims, x, y, limit)
                got = picker.pick(x, y)
                assert (got is None) == (expected is None)
                if got is not None:
                    assert got.key == expected.key
                    picker.claim(got.key)


def test_target_picker_follows_changes_made_behind_its_back():
    kb, picker = _picker(100.0)
    claims: dict[int, int] = {}
    picker.reset(claims)
    for k in range(50):
        picker.observe(k, float(k), float(k), 0)
    assert picker.pick(0.0, 0.0).key == 0
    kb.forget(0)  # not through the picker: K's size changed, so the index is rebuilt
    assert picker.pick(0.0, 0.0).key == 1


@pytest.mark.parametrize("seed", range(2))
def test_target_picker_matches_pick_target_as_claims_thin_a_large_group(seed):
    """A thousand targets claimed down to none, twice: the grid search picks as the scan does."""
    rng = random.Random(seed)
    side = 100.0
    kb, picker = _picker(side)
    claims: dict[int, int] = {}
    picker.reset(claims)
    for prey in range(1000):
        picker.observe(prey, rng.uniform(0, side), rng.uniform(0, side), 0)
    for k in range(2100):  # past two claim levels: every group thins from 1,000 to none
        if k % 97 == 0:  # a sighting now and then moves a target, or adds one
            prey = rng.randrange(1050)
            picker.observe(prey, rng.uniform(0, side), rng.uniform(0, side), 0)
        # predators near the corner where the last free targets lie far away
        x, y = rng.uniform(0, side / 10), rng.uniform(0, side / 10)
        expected = pick_target(kb.targets, claims, x, y)
        got = picker.pick(x, y)
        assert got.key == expected.key
        picker.claim(got.key)


def test_a_guide_limit_turns_a_full_target_into_search() -> None:
    """guide_limit: no pick once the least-claimed target has that many claims."""
    targets = {30: Target(30, 1.0, 1.0, 0, 0), 31: Target(31, 5.0, 5.0, 0, 0)}
    assert pick_target(targets, {30: 2, 31: 3}, 0.0, 0.0).key == 30
    assert pick_target(targets, {30: 2, 31: 3}, 0.0, 0.0, limit=3).key == 30
    assert pick_target(targets, {30: 3, 31: 3}, 0.0, 0.0, limit=3) is None
    assert pick_target(targets, {30: 3, 31: 3}, 0.0, 0.0, limit=4).key == 30


def test_guide_picks_claims_and_spreads_robots_over_the_targets():
    kb = KnowledgeBase()
    picker = TargetPicker(kb, limit=2)
    picker.record([(7, 1.0, 1.0), (9, 5.0, 5.0)], step=3)
    assert [(t.key, t.x, t.seen_at) for t in kb.targets.values()] == [(7, 1.0, 3), (9, 5.0, 3)]
    first = picker.guide(0.0, 0.0)
    assert first.key == 7 and picker.claims == {7: 1}
    # the next robot prefers the unclaimed target, although it is farther
    assert picker.guide(0.0, 0.0).key == 9 and picker.claims == {7: 1, 9: 1}
    assert picker.guide(0.0, 0.0).key == 7
    assert picker.guide(0.0, 0.0).key == 9
    # every target has its limit of 2 claims: the next robot searches
    assert picker.guide(0.0, 0.0) is None and picker.claims == {7: 2, 9: 2}
