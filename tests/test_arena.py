"""Specification of seqq.arena: bounded arena, cell list, segment-checked moves, placement."""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq.arena import CONTACT_MARGIN, Arena, PlacementError, max_random_packing


def arena_with(points, *, width=10.0, height=10.0, min_distance=0.6, cell_size=1.0) -> Arena:
    arena = Arena(width, height, len(points), min_distance=min_distance, cell_size=cell_size)
    for i, (x, y) in enumerate(points):
        arena.set_position(i, x, y)
    return arena


def pair_distances(arena: Arena) -> list[float]:
    return [
        math.hypot(arena.x[i] - arena.x[j], arena.y[i] - arena.y[j])
        for i in range(arena.n)
        for j in range(i + 1, arena.n)
    ]


def brute_neighbours(arena: Arena, i: int, reach: float) -> list[int]:
    r2 = reach * reach
    return sorted(
        j
        for j in range(arena.n)
        if j != i and (arena.x[j] - arena.x[i]) ** 2 + (arena.y[j] - arena.y[i]) ** 2 <= r2
    )


# --- cell list -----------------------------------------------------------------------------


def test_grid_size_rounds_up():
    arena = Arena(10.0, 7.5, 0, min_distance=0.6, cell_size=2.0)
    assert (arena.nx, arena.ny) == (5, 4)  # 10 / 2 = 5, ceil(7.5 / 2) = 4
    assert len(arena.cells) == 20


def test_set_position_moves_a_robot_between_cells():
    arena = arena_with([(0.5, 0.5), (9.99, 9.99)])
    assert arena.cell_of == [0 * 10 + 0, 9 * 10 + 9]
    arena.set_position(0, 3.2, 7.9)
    assert arena.cell_of[0] == 3 * 10 + 7
    assert arena.cells[0] == []
    assert arena.cells[37] == [0]
    arena.set_position(1, 10.0, 10.0)  # on the far walls: the last cell
    assert arena.cell_of[1] == 99


def test_clear_empties_the_cells():
    arena = arena_with([(1.0, 1.0), (2.0, 2.0)])
    arena.clear()
    assert all(cell == [] for cell in arena.cells)
    assert arena.cell_of == [-1, -1]
    assert arena.neighbours(0, 5.0) == []


def test_neighbours_by_hand():
    arena = arena_with([(5.0, 5.0), (6.0, 5.0), (5.0, 6.01), (4.3, 4.3), (9.0, 9.0)])
    # distances from robot 0: 1.0 (on the radius: included), 1.01, 0.99, 5.66
    assert sorted(arena.neighbours(0, 1.0)) == [1, 3]
    assert sorted(arena.neighbours(0, 1.01)) == [1, 2, 3]
    assert sorted(arena.neighbours(0, 20.0)) == [1, 2, 3, 4]


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 40),
    width=st.floats(0.5, 12.0),
    height=st.floats(0.5, 12.0),
    cell_size=st.floats(0.3, 3.0),
    reach=st.floats(0.01, 20.0),
)
def test_neighbours_equal_brute_force(seed, n, width, height, cell_size, reach):
    rng = np.random.default_rng(seed)
    arena = Arena(width, height, n, min_distance=0.0, cell_size=cell_size)
    points = rng.random((n, 2)) * [width, height]
    # a quarter of the robots exactly in the corners, on the far walls' cells
    points[: n // 4] = np.round(points[: n // 4] / [width, height]) * [width, height]
    for i, (x, y) in enumerate(points.tolist()):
        arena.set_position(i, x, y)
    for i in range(n):
        assert sorted(arena.neighbours(i, reach)) == brute_neighbours(arena, i, reach)
        assert set(arena.candidates(arena.x[i], arena.y[i], reach)) >= set(
            brute_neighbours(arena, i, reach)
        )


def test_neighbours_with_reach_zero_on_the_far_wall():
    # two coincident robots (min_distance 0) on the right wall: each is within 0 of the other
    arena = arena_with([(10.0, 5.0), (10.0, 5.0), (5.0, 10.0), (5.0, 10.0)], min_distance=0.0)
    assert arena.neighbours(0, 0.0) == brute_neighbours(arena, 0, 0.0) == [1]
    assert arena.neighbours(2, 0.0) == brute_neighbours(arena, 2, 0.0) == [3]


def test_is_free_is_strict():
    arena = arena_with([(5.0, 5.0)])
    assert arena.is_free(5.0, 5.5, 0.5)  # exactly 0.5 away: free
    assert not arena.is_free(5.0, 5.49, 0.5)
    assert arena.is_free(5.0, 5.0, 0.5, exclude=0)


# --- moves (algorithm.md gap 9) ------------------------------------------------------------------


def test_straight_move_is_cut_at_the_contact_point():
    # mover at (0, 0) along +x, other robot at (2, 0.3), min_distance 0.6:
    # (2 - t)^2 + 0.3^2 = 0.6^2  ->  t = 2 - sqrt(0.36 - 0.09) = 2 - sqrt(0.27) = 1.48038...
    arena = arena_with([(0.0, 0.0), (2.0, 0.3)])
    contact = 2.0 - math.sqrt(0.36 - 0.09)
    travelled = arena.move(0, 0.0, 2.0)
    assert travelled == pytest.approx(contact - CONTACT_MARGIN, abs=1e-12)
    assert arena.x[0] == pytest.approx(1.4803847577293368, abs=1e-8)
    assert arena.y[0] == 0.0
    assert math.hypot(arena.x[0] - 2.0, arena.y[0] - 0.3) >= 0.6


def test_a_move_that_stops_short_of_the_contact_point_is_not_cut():
    arena = arena_with([(0.0, 0.0), (2.0, 0.3)])
    assert arena.move(0, 0.0, 1.0) == 1.0
    assert (arena.x[0], arena.y[0]) == (1.0, 0.0)


def test_a_robot_beside_the_path_does_not_cut_it():
    # the line y = 0 passes 0.6 from (2, 0.6): touches, never closer
    arena = arena_with([(0.0, 0.0), (2.0, 0.6)])
    assert arena.move(0, 0.0, 4.0) == 4.0


def test_a_diagonal_move_between_two_robots_is_stopped():
    # robots at (1, 0) and (0, 1); the mover at (0, 0) heads for (1, 1) (45 degrees, length
    # sqrt 2). Its end point is 1 from both, but the midpoint (0.5, 0.5) is only 0.707 away:
    # with min_distance 0.8 the segment is cut where the distance to (1, 0) reaches 0.8:
    # (t/sqrt2 - 1)^2 + (t/sqrt2)^2 = 0.64  ->  t^2 - sqrt2 t + 0.36 = 0
    # t = (sqrt2 - sqrt(2 - 1.44)) / 2 = (1.41421 - 0.74833) / 2 = 0.33294
    arena = arena_with([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], min_distance=0.8)
    end = (1.0, 1.0)
    assert arena.is_free(*end, 0.8, exclude=0)  # the end point alone would pass
    travelled = arena.move(0, math.pi / 4, math.sqrt(2.0))
    expected = (math.sqrt(2.0) - math.sqrt(2.0 - 1.44)) / 2.0
    assert travelled == pytest.approx(expected, abs=1e-8)
    assert min(pair_distances(arena)) >= 0.8 - 1e-9


def test_moves_are_cut_at_the_walls():
    arena = arena_with([(9.5, 5.0), (1.0, 0.4)])
    assert arena.move(0, 0.0, 1.0) == pytest.approx(0.5, abs=1e-8)
    assert 9.99 < arena.x[0] <= 10.0
    # 45 degrees down-left from (1, 0.4): the floor is 0.4 / sin(45) = 0.5657 away
    assert arena.move(1, 5 * math.pi / 4, 1.0) == pytest.approx(0.4 * math.sqrt(2), abs=1e-8)
    assert 0.0 <= arena.y[1] < 1e-8


def test_a_robot_on_the_wall_cannot_move_out():
    arena = arena_with([(10.0, 5.0), (0.0, 0.0)])
    assert arena.move(0, 0.0, 1.0) == 0.0
    assert arena.move(1, math.pi, 1.0) == 0.0
    assert arena.move(1, 5 * math.pi / 4, 1.0) == 0.0
    assert (arena.x, arena.y) == ([10.0, 0.0], [5.0, 0.0])


def test_a_robot_touching_another_can_move_away_but_not_closer():
    # exactly 0.5 apart with min_distance 0.5
    arena = arena_with([(5.0, 5.0), (5.5, 5.0)], min_distance=0.5)
    assert arena.move(0, 0.0, 1.0) == 0.0  # straight into the other
    assert arena.move(0, math.pi / 2 - 0.5, 1.0) == 0.0  # still closing in
    assert arena.move(0, math.pi / 2 + 0.1, 1.0) == 1.0  # a little away: free
    arena.set_position(0, 5.0, 5.0)
    assert arena.move(0, math.pi, 1.0) == 1.0  # straight away
    assert (arena.x[0], arena.y[0]) == (4.0, 5.0)


def test_a_robot_that_was_cut_short_stays_blocked():
    arena = arena_with([(0.0, 0.0), (2.0, 0.3)])
    arena.move(0, 0.0, 2.0)
    assert arena.move(0, 0.0, 1.0) == pytest.approx(0.0, abs=1e-8)


def test_mirror_follows_moves_and_placements():
    arena = arena_with([(1.0, 1.0), (3.0, 3.0)])
    arena.mirror = np.zeros((2, 2))
    arena.place_randomly(np.random.default_rng(1))
    np.testing.assert_array_equal(arena.mirror, np.column_stack([arena.x, arena.y]))
    arena.move(0, 1.0, 0.7)
    arena.set_position(1, 2.5, 2.5)
    np.testing.assert_array_equal(arena.mirror, np.column_stack([arena.x, arena.y]))


@pytest.mark.parametrize(
    ("x", "y", "angle"),
    [(5.0, 10.0, math.pi), (10.0, 5.0, math.pi / 2), (0.0, 5.0, 3 * math.pi / 2)],
    ids=["top-wall-west", "right-wall-north", "left-wall-south"],
)
def test_a_robot_on_a_wall_can_move_along_it(x, y, angle):
    arena = arena_with([(x, y)])
    assert arena.move(0, angle, 1.0) == pytest.approx(1.0)


moves = st.lists(
    st.tuples(st.integers(0, 10**6), st.floats(0.0, 2 * math.pi), st.floats(0.0, 1.5)),
    min_size=1,
    max_size=60,
)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 30),
    width=st.floats(2.0, 10.0),
    height=st.floats(2.0, 10.0),
    min_distance=st.sampled_from([0.0, 0.3, 0.6, 1.0]),
    cell_size=st.sampled_from([0.5, 1.0, 2.5]),
    script=moves,
)
def test_random_moves_keep_the_minimum_distance_and_the_bounds(
    seed, n, width, height, min_distance, cell_size, script
):
    n = min(n, max_random_packing(width, height, min_distance) // 3)
    arena = Arena(width, height, n, min_distance=min_distance, cell_size=cell_size)
    arena.place_randomly(np.random.default_rng(seed))
    for robot, angle, length in script:
        i = robot % n
        before = (arena.x[i], arena.y[i])
        travelled = arena.move(i, angle, length)
        assert 0.0 <= travelled <= length
        assert math.hypot(arena.x[i] - before[0], arena.y[i] - before[1]) == pytest.approx(
            travelled, abs=1e-9
        )
        assert all(0.0 <= x <= width for x in arena.x)
        assert all(0.0 <= y <= height for y in arena.y)
        if n > 1:
            assert min(pair_distances(arena)) >= min_distance - 1e-9
            expected = min(pair_distances(arena))
            if expected <= max(min_distance, cell_size):
                assert arena.min_pair_distance() == pytest.approx(expected)


# --- placement -----------------------------------------------------------------------------


def test_placement_keeps_the_minimum_distance_in_bounds():
    arena = Arena(10.0, 10.0, 24, min_distance=0.6, cell_size=1.0)
    arena.place_randomly(np.random.default_rng(7))
    assert min(pair_distances(arena)) >= 0.6
    assert arena.min_pair_distance() == pytest.approx(min(pair_distances(arena)))
    assert all(0.0 <= v < 10.0 for v in arena.x + arena.y)
    for i in range(24):
        assert i in arena.cells[arena.cell_of[i]]


def test_placement_is_reproducible_with_the_same_seed():
    a = Arena(10.0, 10.0, 24, min_distance=0.6, cell_size=1.0)
    b = Arena(10.0, 10.0, 24, min_distance=0.6, cell_size=1.0)
    a.place_randomly(np.random.default_rng(42))
    b.place_randomly(np.random.default_rng(42))
    assert (a.x, a.y) == (b.x, b.y)
    c = Arena(10.0, 10.0, 24, min_distance=0.6, cell_size=1.0)
    c.place_randomly(np.random.default_rng(43))
    assert (a.x, a.y) != (c.x, c.y)


def test_placement_again_replaces_every_robot():
    arena = Arena(10.0, 10.0, 24, min_distance=0.6, cell_size=1.0)
    rng = np.random.default_rng(0)
    arena.place_randomly(rng)
    first = list(arena.x)
    arena.place_randomly(rng)
    assert arena.x != first
    assert sum(len(c) for c in arena.cells) == 24
    assert min(pair_distances(arena)) >= 0.6


def test_max_random_packing_by_hand():
    # 0.547 * (10 + 0.6)^2 / (pi * 0.3^2) = 0.547 * 112.36 / 0.28274 = 217.4
    assert max_random_packing(10.0, 10.0, 0.6) == 217
    assert max_random_packing(10.0, 10.0, 0.0) >= 2**62


def test_hopeless_crowding_fails_at_once_with_the_numbers():
    arena = Arena(10.0, 10.0, 218, min_distance=0.6, cell_size=1.0)
    message = (
        "cannot place 218 robots at min_distance 0.6 in a 10 x 10 arena: random placement "
        "fits at most about 217"
    )
    start = time.perf_counter()
    with pytest.raises(PlacementError, match=re.escape(message)):
        arena.place_randomly(np.random.default_rng(0))
    assert time.perf_counter() - start < 1.0
    assert issubclass(PlacementError, ValueError)


def test_running_out_of_attempts_names_the_robot_and_the_numbers():
    # a 1 x 1 arena's diagonal is 1.414 < 1.42: the second robot can never fit
    arena = Arena(1.0, 1.0, 2, min_distance=1.42, cell_size=1.0)
    assert max_random_packing(1.0, 1.0, 1.42) == 2  # not hopeless by the density bound
    message = "could not place robot 2 of 2 at min_distance 1.42 in a 1 x 1 arena after 50"
    with pytest.raises(PlacementError, match=re.escape(message)):
        arena.place_randomly(np.random.default_rng(0), max_attempts=50)
