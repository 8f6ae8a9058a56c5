"""Specification of seqq.surround: when a prey counts as surrounded (algorithm.md gap 8)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq.arena import Arena
from seqq.surround import SURROUND_RULES, blocked_mask, inside_hull

FULL = 0b1111_1111


def ring(cx: float, cy: float, count: int, distance: float, offset: float = 0.0):
    """``count`` points evenly spaced on a circle round ``(cx, cy)``."""
    return [
        (
            cx + distance * math.cos(offset + k * 2 * math.pi / count),
            cy + distance * math.sin(offset + k * 2 * math.pi / count),
        )
        for k in range(count)
    ]


def arena_with(points, *, width=10.0, height=10.0) -> Arena:
    arena = Arena(width, height, len(points), min_distance=0.6, cell_size=1.0)
    for i, (x, y) in enumerate(points):
        arena.set_position(i, x, y)
    return arena


def mask_of(points, heading=0.0, body_radius=0.3, radius=1.0) -> int:
    """The mask of robot 0 (the prey) in an arena holding ``points``."""
    return blocked_mask(arena_with(points), 0, heading, radius, body_radius, 8)


def test_rules_are_disc_and_hull():
    assert SURROUND_RULES == ("disc", "hull")


# --- hull rule -----------------------------------------------------------------------------


def test_three_points_around_the_prey_surround_it():
    assert inside_hull(0.0, 0.0, [1.0, -1.0, -1.0], [0.0, 1.0, -1.0])


def test_points_all_on_one_side_do_not():
    assert not inside_hull(0.0, 0.0, [1.0, 1.0, 1.0, 2.0], [0.0, 1.0, -1.0, 0.5])


def test_a_prey_on_the_hulls_edge_is_not_strictly_inside():
    # bearings 0, 90, 180 degrees: the largest gap is exactly 180
    assert not inside_hull(0.0, 0.0, [1.0, 0.0, -1.0], [0.0, 1.0, 0.0])


@pytest.mark.parametrize(
    ("xs", "ys"),
    [([], []), ([1.0], [0.0]), ([1.0, -1.0], [0.0, 0.0]), ([1.0, -1.0, 5.0], [1.0, -1.0, 5.0])],
)
def test_fewer_than_three_points_or_collinear_points_do_not(xs, ys):
    assert not inside_hull(5.0, 5.0, xs, ys)
    assert not inside_hull(0.0, 0.0, xs, ys)


def test_a_point_exactly_at_the_prey_is_ignored():
    # with it there would be three points, without it two
    assert not inside_hull(2.0, 3.0, [2.0, 3.0, 1.0], [3.0, 3.0, 3.0])
    assert not inside_hull(2.0, 3.0, [2.0, 3.0, 2.0], [3.0, 3.0, 4.0])
    assert inside_hull(2.0, 3.0, [2.0, 3.0, 1.0, 1.0], [3.0, 3.0, 4.0, 2.0])


def test_a_square_round_the_prey_surrounds_it():
    xs, ys = zip(*ring(5.0, 5.0, 4, 0.6, 0.3), strict=True)
    assert inside_hull(5.0, 5.0, list(xs), list(ys))


@settings(max_examples=80, deadline=None)
@given(
    points=st.lists(st.tuples(st.integers(-5, 5), st.integers(-5, 5)), max_size=8),
    extra=st.lists(st.tuples(st.integers(-5, 5), st.integers(-5, 5)), max_size=4),
    shift=st.tuples(st.integers(-20, 20), st.integers(-20, 20)),
)
def test_hull_rule_is_monotone_and_translation_invariant(points, extra, shift):
    xs = [float(p[0]) for p in points]
    ys = [float(p[1]) for p in points]
    inside = inside_hull(0.0, 0.0, xs, ys)
    more = inside_hull(
        0.0, 0.0, xs + [float(p[0]) for p in extra], ys + [float(p[1]) for p in extra]
    )
    assert more or not inside  # adding predators never frees the prey
    sx, sy = shift
    moved = inside_hull(float(sx), float(sy), [x + sx for x in xs], [y + sy for y in ys])
    assert moved == inside


# --- disc rule: the prey's blocked sectors -------------------------------------------------


def test_a_prey_in_open_space_alone_is_free():
    assert mask_of([(5.0, 5.0)]) == 0


def test_one_robot_at_min_distance_touches_three_sectors():
    # bearing 67.5 degrees (middle of sector 1); the disc spans 67.5 +- 30 = [37.5, 97.5],
    # so it overlaps sectors 0, 1 and 2
    prey = (5.0, 5.0)
    other = (5.0 + 0.6 * math.cos(math.radians(67.5)), 5.0 + 0.6 * math.sin(math.radians(67.5)))
    assert mask_of([prey, other]) == 0b0000_0111
    # as a point it marks only its own sector
    assert mask_of([prey, other], body_radius=0.0) == 0b0000_0010


def test_sectors_turn_with_the_heading():
    # bearing 10 degrees, disc [-20, 40]: sectors 7 and 0 with heading 0;
    # with heading 90 degrees the disc is at 280 relative, [250, 310]: sectors 5 and 6
    prey = (5.0, 5.0)
    other = (5.0 + 0.6 * math.cos(math.radians(10)), 5.0 + 0.6 * math.sin(math.radians(10)))
    assert mask_of([prey, other]) == 0b1000_0001
    assert mask_of([prey, other], heading=math.pi / 2) == 0b0110_0000


def test_a_disc_beyond_the_sensing_radius_that_reaches_into_it_counts():
    # at 1.2 the disc of radius 0.3 reaches to 0.9 < 1: its own sector (0) is marked
    assert mask_of([(5.0, 5.0), (6.2, 5.1)]) & 0b1 == 0b1
    # at 1.35 it stays outside
    assert mask_of([(5.0, 5.0), (6.35, 5.0)]) == 0


def test_six_robots_sixty_degrees_apart_block_every_sector():
    # each disc at 0.6 with radius 0.3 spans +-30 degrees: six of them close the circle
    for offset in (0.0, 0.1, 0.4):
        assert mask_of([(5.0, 5.0), *ring(5.0, 5.0, 6, 0.6, offset)]) == FULL


@pytest.mark.parametrize("count", [4, 5])
def test_four_or_five_robots_also_block_every_sector(count):
    # a sector is blocked when a disc overlaps it: a disc centred within 30 degrees of a
    # 45-degree sector overlaps it, so centres 90 (or 72) degrees apart leave no sector
    # without one, although gaps remain between the discs (algorithm.md gap 8: 16 predators can
    # surround 4 preys)
    for offset in (0.0, 0.1, 0.4):
        assert mask_of([(5.0, 5.0), *ring(5.0, 5.0, count, 0.6, offset)]) == FULL


def test_three_robots_leave_a_sector_free():
    # centres at 5.7, 125.7, 245.7 degrees, discs +-30: sector 1 [45, 90] is 39.3 degrees
    # from the first centre and 35.7 from the second, so it stays free
    assert mask_of([(5.0, 5.0), *ring(5.0, 5.0, 3, 0.6, 0.1)]) == FULL & ~0b10


def test_point_robots_need_one_per_sector():
    assert mask_of([(5.0, 5.0), *ring(5.0, 5.0, 6, 0.6)], body_radius=0.0) != FULL
    ring8 = ring(5.0, 5.0, 8, 0.6, math.pi / 8)  # one in the middle of each sector
    assert mask_of([(5.0, 5.0), *ring8], body_radius=0.0) == FULL


def test_walls_block_the_sectors_they_cross():
    # prey on the bottom wall at (5, 0): sectors 4..7 (bearings 180..360) face the wall;
    # the rays at 0 and 180 degrees run along it and do not block sectors 0 and 3
    assert mask_of([(5.0, 0.0)]) == 0b1111_0000
    # prey in the corner (0, 0): only sectors 0 and 1 (bearings 0..90) are inside
    assert mask_of([(0.0, 0.0)]) == 0b1111_1100


def test_a_prey_at_the_wall_is_closed_in_by_two_discs():
    # discs at 45 and 135 degrees cover [15, 75] and [105, 165]: sectors 0, 1 and 2, 3
    prey = (5.0, 0.0)
    left, right = ring(5.0, 0.0, 4, 0.6, math.pi / 4)[:2]
    assert mask_of([prey, left]) == 0b1111_0011
    assert mask_of([prey, left, right]) == FULL


def test_a_prey_in_a_corner_is_closed_in_by_one_disc():
    # the corner leaves sectors 0 and 1 free; a disc at 45 degrees, 0.6 away, overlaps both
    prey = (0.0, 0.0)
    other = (0.6 * math.cos(math.pi / 4), 0.6 * math.sin(math.pi / 4))
    assert mask_of([prey, other]) == FULL
    # a point robot at bearing 33.7 degrees marks sector 0 only and leaves sector 1 free
    assert mask_of([prey, (0.3, 0.2)], body_radius=0.0) == 0b1111_1101


def test_mask_is_of_robot_j_only():
    # the same configuration seen from the other robot: the prey is the disc now
    arena = arena_with([(5.0, 5.0), (5.6, 5.0)])
    assert blocked_mask(arena, 1, 0.0, 1.0, 0.3, 8) == 0b0001_1000  # bearing 180: [150, 210]
    assert blocked_mask(arena, 0, 0.0, 1.0, 0.3, 8) == 0b1000_0001  # bearing 0: [-30, 30]
