"""Specification of seqq.sensing: the 8-sector state of Song et al. (2014), section 2."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seqq.sensing import (
    MAX_SECTORS,
    TWO_PI,
    _ray_cosine,
    _segment_distance,
    _trivial_disc_mask,
    bits_to_key,
    boundary_rays,
    count_bits,
    disc_mask,
    disc_mask_rays,
    key_to_bits,
    nth_free_sector,
    point_mask,
    sector_bits,
    sector_of,
    sector_of_angle,
    wall_mask,
    wall_mask_rays,
)

WIDTH_8 = TWO_PI / 8


def polar(origin: tuple[float, float], angle: float, distance: float) -> list[float]:
    """The point at ``distance`` from ``origin`` along world bearing ``angle``."""
    return [
        origin[0] + distance * math.cos(angle),
        origin[1] + distance * math.sin(angle),
    ]


def mask_of(bits: list[int]) -> int:
    return sum(bit << k for k, bit in enumerate(bits))


# --- Figure 1 ------------------------------------------------------------------------------


def test_figure_1_state_from_one_point_per_marked_sector():
    origin = (3.0, 4.0)
    heading = 1.0
    figure_1 = [0, 1, 0, 1, 1, 1, 1, 1]
    points = [
        polar(origin, heading + (k + 0.5) * WIDTH_8, 0.7) for k, bit in enumerate(figure_1) if bit
    ]
    bits = sector_bits(origin, heading, points, 1.0)
    assert bits.dtype == np.int64
    assert bits.tolist() == figure_1
    # sector 2 -> 2, sectors 4..8 -> 8 + 16 + 32 + 64 + 128
    assert bits_to_key(bits) == 250
    assert key_to_bits(250).tolist() == figure_1


def test_key_zero_is_nothing_sensed():
    assert sector_bits((0, 0), 0.0, np.empty((0, 2)), 1.0).tolist() == [0] * 8
    assert sector_bits((0, 0), 0.0, [], 1.0).tolist() == [0] * 8
    assert bits_to_key([0] * 8) == 0
    assert key_to_bits(0).tolist() == [0] * 8


# --- points: hand-computed ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("offset", "sector"),
    [
        # heading 1 rad: rel = (atan2 - 1) mod 2pi, sector = floor(rel / (pi/4))
        ((1.0, 0.0), 6),  # rel = 2pi - 1 = 5.283 -> 6.73
        ((0.0, 1.0), 0),  # rel = pi/2 - 1 = 0.571 -> 0.73
        ((-1.0, 0.0), 2),  # rel = pi - 1 = 2.142 -> 2.73
        ((0.0, -1.0), 4),  # rel = 3pi/2 - 1 = 3.712 -> 4.73
        ((0.5, 0.5), 7),  # rel = pi/4 - 1 = -0.215 + 2pi -> 7.73
    ],
)
def test_sector_of_with_heading_one_radian(offset, sector):
    assert sector_of(offset[0], offset[1], 1.0, 8) == sector
    origin = (2.0, -3.0)
    point = (origin[0] + offset[0], origin[1] + offset[1])
    expected = [0] * 8
    expected[sector] = 1
    assert sector_bits(origin, 1.0, [point], 1.0).tolist() == expected


@pytest.mark.parametrize(
    ("offset", "heading", "sector"),
    [
        ((1.0, 1.0), 0.0, 1),  # atan2 = pi/4 exactly: the ray between sectors 0 and 1
        ((0.0, 1.0), 0.0, 2),  # pi/2: between 1 and 2
        ((-1.0, 0.0), 0.0, 4),  # pi: between 3 and 4
        ((-1.0, 0.0), math.pi / 2, 2),  # rel = pi - pi/2 = pi/2 exactly
        ((1.0, 0.0), -math.pi / 4, 1),  # rel = pi/4 exactly
        ((1.0, -0.0), 0.0, 0),  # -0.0 % 2pi == 0.0
    ],
)
def test_point_on_a_boundary_ray_goes_to_the_higher_sector(offset, heading, sector):
    assert sector_of(offset[0], offset[1], heading, 8) == sector


def test_bearing_that_rounds_up_to_two_pi_wraps_to_sector_0():
    assert (-1e-300) % TWO_PI == TWO_PI
    assert sector_of(1.0, -1e-300, 0.0, 8) == 0
    assert sector_of_angle(-1e-300, 0.0, 8) == 0


def test_sector_of_angle_is_the_documented_formula():
    for angle in (0.0, 0.1, 2.0, -2.0, 7.0, 100.0):
        for heading in (0.0, 1.0, -3.0):
            for n in (1, 3, 8, 30):
                rel = (angle - heading) % TWO_PI
                k = int(rel / (TWO_PI / n))
                assert sector_of_angle(angle, heading, n) == (0 if k == n else k)


def test_distance_equal_to_radius_counts_and_beyond_does_not():
    origin = (1.0, 2.0)
    # offset (3, 4): distance exactly 5, atan2(4, 3) = 0.927 -> sector 1 at heading 0
    on_edge = [4.0, 6.0]
    assert sector_bits(origin, 0.0, [on_edge], 5.0).tolist() == [0, 1, 0, 0, 0, 0, 0, 0]
    assert sector_bits(origin, 0.0, [on_edge], 4.999999).tolist() == [0] * 8
    beyond = [4.0, 6.000001]
    assert sector_bits(origin, 0.0, [beyond], 5.0).tolist() == [0] * 8
    assert point_mask(3.0, 4.0, 5.0, 0.0, 8) == 0b10
    assert point_mask(3.0, 4.000001, 5.0, 0.0, 8) == 0


def test_point_at_the_origin_is_in_sector_0():
    # atan2(0, 0) - 1.0 would give sector 6; the convention says sector 0
    assert sector_of(0.0, 0.0, 1.0, 8) == 0
    bits = sector_bits((2.5, 2.5), 1.0, [[2.5, 2.5]], 1.0)
    assert bits.tolist() == [1, 0, 0, 0, 0, 0, 0, 0]


def test_a_single_point_of_shape_2_is_accepted():
    assert sector_bits((0, 0), 0.0, (0.0, 0.5), 1.0).tolist() == [0, 0, 1, 0, 0, 0, 0, 0]


def test_several_points_in_one_sector_mark_it_once():
    points = [[0.5, 0.1], [0.7, 0.2], [0.3, 0.05], [5.0, 0.1]]
    assert sector_bits((0, 0), 0.0, points, 1.0).tolist() == [1, 0, 0, 0, 0, 0, 0, 0]


@pytest.mark.parametrize("n", [1, 2, 3, 5])
def test_other_sector_counts(n):
    # bearing 100 degrees from heading 0.2 rad
    angle = 0.2 + math.radians(100)
    expected_sector = int(math.radians(100) / (TWO_PI / n))
    bits = sector_bits((0, 0), 0.2, [polar((0, 0), angle, 0.5)], 1.0, n_sectors=n)
    assert len(bits) == n
    assert bits.tolist() == [int(k == expected_sector) for k in range(n)]


# --- discs ---------------------------------------------------------------------------------


def test_disc_in_the_middle_of_a_sector_marks_it_and_both_neighbours():
    # b = 0.3 at d = 0.6 spans asin(0.5) = 30 degrees either side of its centre;
    # a sector's boundaries are 22.5 degrees away, the next ones 67.5 degrees away.
    heading = 1.0
    centre = polar((0, 0), heading + 2.5 * WIDTH_8, 0.6)
    bits = sector_bits((0, 0), heading, [centre], 1.0, body_radius=0.3)
    assert bits.tolist() == [0, 1, 1, 1, 0, 0, 0, 0]
    bits = sector_bits((0, 0), heading, [centre], 1.0, body_radius=0.2)
    assert bits.tolist() == [0, 0, 1, 0, 0, 0, 0, 0]  # asin(1/3) = 19.5 < 22.5 degrees


def test_disc_straddling_a_boundary_ray():
    heading = 1.0
    # centre on the ray between sectors 4 and 5: the neighbours' far rays are 45 degrees away
    on_ray = polar((0, 0), heading + 5 * WIDTH_8, 0.6)
    bits = sector_bits((0, 0), heading, [on_ray], 1.0, body_radius=0.3)
    assert bits.tolist() == [0, 0, 0, 0, 1, 1, 0, 0]
    # 10 degrees into sector 5: the ray 5/6 is 35 degrees away, 0.6 sin 35 = 0.344 > 0.3
    inside = polar((0, 0), heading + 5 * WIDTH_8 + math.radians(10), 0.6)
    bits = sector_bits((0, 0), heading, [inside], 1.0, body_radius=0.3)
    assert bits.tolist() == [0, 0, 0, 0, 1, 1, 0, 0]
    # 40 degrees into sector 5: ray 5/6 is 5 degrees away, ray 4/5 is 40 degrees away
    # (0.6 sin 40 = 0.386 > 0.3)
    far = polar((0, 0), heading + 5 * WIDTH_8 + math.radians(40), 0.6)
    bits = sector_bits((0, 0), heading, [far], 1.0, body_radius=0.3)
    assert bits.tolist() == [0, 0, 0, 0, 0, 1, 1, 0]


def test_disc_beyond_the_radius_reaches_in_only_when_closer_than_its_radius():
    heading = 1.0
    angle = heading + 6.5 * WIDTH_8
    # 1.25 - 1 = 0.25 < 0.3; the neighbours' ray ends are sqrt(1.25^2 + 1 -
    # 2.5 cos 22.5 deg) = 0.503 away
    near = polar((0, 0), angle, 1.25)
    bits = sector_bits((0, 0), heading, [near], 1.0, body_radius=0.3)
    assert bits.tolist() == [0, 0, 0, 0, 0, 0, 1, 0]
    far = polar((0, 0), angle, 1.31)
    assert sector_bits((0, 0), heading, [far], 1.0, body_radius=0.3).tolist() == [0] * 8
    assert disc_mask(1.3, 0.0, 0.3, 1.0, 0.0, 8) == 0  # touching only: not marked


def test_disc_containing_the_robot_marks_every_sector():
    assert disc_mask(0.2, -0.1, 0.3, 1.0, 1.0, 8) == 0xFF
    assert disc_mask(0.0, 0.0, 0.3, 1.0, 1.0, 5) == 0b11111
    bits = sector_bits((1, 1), 0.0, [[1.1, 1.2]], 1.0, body_radius=0.3)
    assert bits.tolist() == [1] * 8


def test_disc_with_one_sector_is_the_whole_sensing_disc():
    assert disc_mask(1.25, 0.0, 0.3, 1.0, 0.0, 1) == 1
    assert disc_mask(1.31, 0.0, 0.3, 1.0, 0.0, 1) == 0


def test_discs_at_the_minimum_distance_surround_with_four_robots():
    # gap 8: robots of radius 0.3 at 0.6 span 60 degrees; four at the diagonals of the
    # 45-degree grid (centre of sectors 0, 2, 4, 6) mark sectors 7-0-1, 1-2-3, 3-4-5, 5-6-7
    centres = [polar((0, 0), (2 * j + 0.5) * WIDTH_8, 0.6) for j in range(4)]
    bits = sector_bits((0, 0), 0.0, centres, 1.0, body_radius=0.3)
    assert bits.tolist() == [1] * 8


# --- walls ---------------------------------------------------------------------------------


def test_wall_half_a_radius_away_crosses_the_four_sectors_facing_it():
    # left wall at h = 0.5 along phi = 180 degrees: crossed when a bearing of the sector
    # is within acos(0.5) = 60 degrees of 180, i.e. sectors 90-135, 135-180, 180-225, 225-270
    mask = wall_mask(0.5, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 0.0, 8)
    assert key_to_bits(mask).tolist() == [0, 0, 1, 1, 1, 1, 0, 0]


def test_wall_further_away_crosses_fewer_sectors():
    # h = 0.8: within acos(0.8) = 36.9 degrees of 180: only sectors 135-180 and 180-225
    mask = wall_mask(0.8, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 0.0, 8)
    assert key_to_bits(mask).tolist() == [0, 0, 0, 1, 1, 0, 0, 0]
    # h = 0.8 on the right wall (phi = 0), heading 1 rad, acos(0.8) = 0.644 rad: sector 6
    # [-0.571, 0.215] holds phi, sector 7 [0.215, 1.0] starts 0.215 away and sector 5
    # [-1.356, -0.571] ends 0.571 away; sector 0 [1.0, 1.785] starts 1.0 away
    mask = wall_mask(9.2, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 1.0, 8)
    assert key_to_bits(mask).tolist() == [0, 0, 0, 0, 0, 1, 1, 1]


def test_wall_in_a_corner():
    # left at h = 0.3 (within acos 0.3 = 72.5 deg of 180): sectors 2, 3, 4, 5
    # bottom at h = 0.4 (within acos 0.4 = 66.4 deg of 270): sectors 4, 5, 6, 7
    mask = wall_mask(0.3, 0.4, 0.0, 10.0, 0.0, 10.0, 1.0, 0.0, 8)
    assert key_to_bits(mask).tolist() == [0, 0, 1, 1, 1, 1, 1, 1]


def test_no_wall_at_the_centre():
    assert wall_mask(5.0, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 0.3, 8) == 0
    # exactly one radius from a wall: h < radius is false
    assert wall_mask(1.0, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 0.0, 8) == 0


def test_robot_on_the_wall_marks_the_sectors_facing_outward():
    # heading 0: the rays at 90 and 270 degrees run along the left wall; the sectors
    # that only touch it along those rays (1 and 6) are not crossed
    mask = wall_mask(0.0, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 0.0, 8)
    assert key_to_bits(mask).tolist() == [0, 0, 1, 1, 1, 1, 0, 0]
    # heading 1 rad: sector ranges start at 1 + 45k degrees; those reaching within 90
    # degrees of 180 are k = 0 [57, 102], 1, 2, 3 and 4 [237, 282]
    mask = wall_mask(0.0, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 1.0, 8)
    assert key_to_bits(mask).tolist() == [1, 1, 1, 1, 1, 0, 0, 0]
    # on the top wall, heading 0: sectors 0..3 face up; 4 and 7 only touch at 0 and 180
    mask = wall_mask(5.0, 10.0, 0.0, 10.0, 0.0, 10.0, 1.0, 0.0, 8)
    assert key_to_bits(mask).tolist() == [1, 1, 1, 1, 0, 0, 0, 0]


def test_wall_with_one_sector():
    assert wall_mask(0.5, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 2.0, 1) == 1
    assert wall_mask(5.0, 5.0, 0.0, 10.0, 0.0, 10.0, 1.0, 2.0, 1) == 0


# --- bit helpers ---------------------------------------------------------------------------


def test_prey_example_free_sectors():
    # section 5.1: S = [1 0 1 1 0 1 0 1] -> the prey picks sector 2, 5 or 7 (1-based)
    mask = bits_to_key([1, 0, 1, 1, 0, 1, 0, 1])
    assert mask == 0b10101101
    assert count_bits(mask) == 5
    free = [nth_free_sector(mask, 8, j) for j in range(3)]
    assert free == [1, 4, 6]
    assert nth_free_sector(mask, 8, 3) == -1
    assert nth_free_sector(mask, 8, -1) == -1
    assert nth_free_sector(0xFF, 8, 0) == -1
    assert count_bits(0) == 0
    assert count_bits((1 << 30) - 1) == 30


@pytest.mark.parametrize("n", range(1, 13))
def test_key_round_trip_for_every_key(n):
    for key in range(1 << n):
        bits = key_to_bits(key, n)
        assert bits.dtype == np.int64
        assert len(bits) == n
        assert bits_to_key(bits) == key


def test_bits_to_key_bit_order():
    assert bits_to_key([1, 0, 0]) == 1
    assert bits_to_key([0, 0, 1]) == 4
    assert bits_to_key([True, False, True]) == 5
    assert bits_to_key(np.array([1.0, 1.0])) == 3
    assert key_to_bits(6, 3).tolist() == [0, 1, 1]
    assert key_to_bits(np.int64(5), np.int64(3)).tolist() == [1, 0, 1]


# --- properties ----------------------------------------------------------------------------

coords = st.floats(-20.0, 20.0, allow_nan=False)
headings = st.floats(-10.0, 10.0, allow_nan=False)
n_values = st.integers(1, 16)


@settings(max_examples=60, deadline=None)
@given(
    origin=st.tuples(coords, coords),
    heading=headings,
    points=st.lists(st.tuples(coords, coords), max_size=6),
    radius=st.floats(0.1, 30.0),
    n=n_values,
    body_radius=st.one_of(st.just(0.0), st.floats(0.01, 3.0)),
)
def test_bits_are_0_or_1_and_agree_with_the_primitives(
    origin, heading, points, radius, n, body_radius
):
    bits = sector_bits(origin, heading, points, radius, n, body_radius)
    assert bits.shape == (n,)
    assert bits.dtype == np.int64
    assert set(bits.tolist()) <= {0, 1}
    masks = []
    for px, py in points:
        dx, dy = px - origin[0], py - origin[1]
        if body_radius > 0:
            masks.append(disc_mask(dx, dy, body_radius, radius, heading, n))
        else:
            masks.append(point_mask(dx, dy, radius, heading, n))
            assert count_bits(masks[-1]) <= 1
    combined = 0
    for mask in masks:
        combined |= mask
    assert bits_to_key(bits) == combined


@settings(max_examples=80, deadline=None)
@given(
    origin=st.tuples(coords, coords),
    heading=headings,
    polars=st.lists(
        st.tuples(
            st.integers(0, 15),
            st.floats(0.02, 0.98),
            st.one_of(st.floats(1e-3, 0.999), st.floats(1.001, 3.0)),
        ),
        max_size=6,
    ),
    n=n_values,
)
def test_points_land_in_their_sector_and_rotating_everything_changes_nothing(
    origin, heading, polars, n
):
    width = TWO_PI / n
    radius = 1.0
    expected = [0] * n
    points, rotated = [], []
    for k, frac, distance in polars:
        k %= n
        angle = heading + (k + frac) * width
        points.append(polar(origin, angle, distance))
        rotated.append(polar(origin, angle + width, distance))
        if distance <= radius:
            expected[k] = 1
    assert sector_bits(origin, heading, points, radius, n).tolist() == expected
    assert sector_bits(origin, heading + width, rotated, radius, n).tolist() == expected
    # rotating the points alone shifts the state by one sector
    shifted = sector_bits(origin, heading, rotated, radius, n).tolist()
    assert shifted == expected[-1:] + expected[:-1]


@settings(max_examples=60, deadline=None)
@given(
    origin=st.tuples(coords, coords),
    heading=headings,
    points=st.lists(st.tuples(coords, coords), min_size=1, max_size=6),
    radius=st.floats(0.1, 5.0),
    body_radius=st.one_of(st.just(0.0), st.floats(0.01, 1.0)),
    factor=st.floats(1.01, 3.0),
    n=n_values,
)
def test_scaling_points_beyond_the_radius_clears_them(
    origin, heading, points, radius, body_radius, factor, n
):
    far = []
    for px, py in points:
        dx, dy = px - origin[0], py - origin[1]
        d = math.hypot(dx, dy)
        if d < 1e-9:  # no direction to scale along (a subnormal d overflows the scale)
            dx, dy, d = 1.0, 0.0, 1.0
        scale = factor * (radius + body_radius) / d
        far.append((origin[0] + dx * scale, origin[1] + dy * scale))
    bits = sector_bits(origin, heading, far, radius, n, body_radius)
    assert bits.tolist() == [0] * n


@settings(max_examples=80, deadline=None)
@given(
    dx=st.floats(-2.0, 2.0),
    dy=st.floats(-2.0, 2.0),
    heading=headings,
    body_radius=st.floats(1e-3, 1.0),
    n=n_values,
)
def test_disc_marks_contain_the_point_mark(dx, dy, heading, body_radius, n):
    radius = 1.0
    point = point_mask(dx, dy, radius, heading, n)
    disc = disc_mask(dx, dy, body_radius, radius, heading, n)
    assert disc & point == point
    assert 0 <= disc < (1 << n)


@settings(max_examples=40, deadline=None)
@given(
    dx=st.floats(-2.0, 2.0),
    dy=st.floats(-2.0, 2.0),
    heading=headings,
    body_radius=st.floats(0.05, 1.0),
    n=n_values,
)
def test_every_sector_a_sampled_disc_point_falls_in_is_marked(dx, dy, heading, body_radius, n):
    radius = 1.0
    disc = disc_mask(dx, dy, body_radius, radius, heading, n)
    for r in np.linspace(0.0, 0.999 * body_radius, 7):
        for a in np.linspace(0.0, TWO_PI, 48, endpoint=False):
            px = dx + r * math.cos(a)
            py = dy + r * math.sin(a)
            sample = point_mask(px, py, radius, heading, n)
            assert disc & sample == sample


@settings(max_examples=100, deadline=None)
@given(
    angle=st.floats(-10.0, 10.0),
    distance=st.floats(1e-3, 10.0),
    heading=headings,
    n=n_values,
)
def test_sector_of_agrees_with_the_nearest_sector_centre(angle, distance, heading, n):
    width = TWO_PI / n
    dx, dy = distance * math.cos(angle), distance * math.sin(angle)
    # brute force over sectors, away from the boundary rays (where the nearest centre
    # is ambiguous): the sector whose bisector is closest in direction
    rays = heading + np.arange(n + 1) * width
    cross = np.cos(rays) * dy - np.sin(rays) * dx
    if np.min(np.abs(cross)) < 1e-9 * distance:
        return
    centres = heading + (np.arange(n) + 0.5) * width
    nearest = int(np.argmax(np.cos(math.atan2(dy, dx) - centres)))
    assert sector_of(dx, dy, heading, n) == nearest


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(0.0, 10.0),
    y=st.floats(0.0, 10.0),
    heading=headings,
    radius=st.floats(0.1, 3.0),
    n=n_values,
)
def test_every_sector_a_sampled_outside_point_falls_in_is_marked(x, y, heading, radius, n):
    walls = wall_mask(x, y, 0.0, 10.0, 0.0, 10.0, radius, heading, n)
    assert 0 <= walls < (1 << n)
    for r in np.linspace(0.0, radius, 9):
        for a in np.linspace(0.0, TWO_PI, 96, endpoint=False):
            px, py = x + r * math.cos(a), y + r * math.sin(a)
            # a margin keeps samples on a ray along a wall (px = -1e-16) inside
            if -1e-9 <= px <= 10.0 + 1e-9 and -1e-9 <= py <= 10.0 + 1e-9:
                continue
            sample = point_mask(px - x, py - y, radius, heading, n)
            assert walls & sample == sample


@settings(max_examples=50, deadline=None)
@given(n=st.integers(1, MAX_SECTORS), data=st.data())
def test_key_round_trip_for_any_sector_count(n, data):
    key = data.draw(st.integers(0, (1 << n) - 1))
    bits = key_to_bits(key, n)
    assert bits_to_key(bits) == key
    assert key_to_bits(bits_to_key(bits), n).tolist() == bits.tolist()


# --- errors --------------------------------------------------------------------------------


@pytest.mark.parametrize("radius", [0.0, -1.0, math.inf, math.nan])
def test_bad_radius(radius):
    with pytest.raises(ValueError, match=r"radius must be a number in \(0, inf[)\]]"):
        sector_bits((0, 0), 0.0, [[0.5, 0.5]], radius)


def test_radius_of_wrong_type():
    with pytest.raises(TypeError, match=r"radius must be .*actual value: '1'"):
        sector_bits((0, 0), 0.0, [[0.5, 0.5]], "1")


@pytest.mark.parametrize("n", [0, -3, MAX_SECTORS + 1])
def test_bad_n_sectors(n):
    with pytest.raises(
        ValueError, match=rf"n_sectors must be an integer in \[1, 30\], actual value: {n}"
    ):
        sector_bits((0, 0), 0.0, [[0.5, 0.5]], 1.0, n_sectors=n)
    with pytest.raises(ValueError, match="n_sectors must be an integer in"):
        key_to_bits(0, n)


@pytest.mark.parametrize("n", [2.5, True, "8"])
def test_n_sectors_of_wrong_type(n):
    with pytest.raises(TypeError, match="n_sectors must be an integer in"):
        sector_bits((0, 0), 0.0, [[0.5, 0.5]], 1.0, n_sectors=n)


def test_bad_body_radius():
    with pytest.raises(
        ValueError, match=r"body_radius must be a number in \[0, inf[)\]], actual value: -0.1"
    ):
        sector_bits((0, 0), 0.0, [[0.5, 0.5]], 1.0, body_radius=-0.1)


def test_bad_heading():
    with pytest.raises(ValueError, match=r"heading must be .*actual value: inf"):
        sector_bits((0, 0), math.inf, [[0.5, 0.5]], 1.0)


@pytest.mark.parametrize(
    "points", [[[1.0, 2.0, 3.0]], [1.0, 2.0, 3.0], np.zeros((2, 2, 2)), [[1.0]]]
)
def test_points_of_wrong_shape(points):
    with pytest.raises(ValueError, match=r"points must have shape \(m, 2\) or \(2,\)"):
        sector_bits((0, 0), 0.0, points, 1.0)


def test_points_ragged_non_numeric_or_not_finite():
    with pytest.raises(ValueError, match="points must be a rectangular array"):
        sector_bits((0, 0), 0.0, [[1.0, 2.0], [3.0]], 1.0)
    with pytest.raises(TypeError, match="points must hold numbers"):
        sector_bits((0, 0), 0.0, [["a", "b"]], 1.0)
    with pytest.raises(ValueError, match="points must be finite"):
        sector_bits((0, 0), 0.0, [[math.nan, 0.0]], 1.0)


def test_bad_origin():
    with pytest.raises(ValueError, match=r"origin must have shape \(2,\), actual shape"):
        sector_bits((0, 0, 0), 0.0, [[0.5, 0.5]], 1.0)


def test_bits_with_a_2():
    with pytest.raises(
        ValueError, match=r"bits must hold only 0 and 1, actual value: \[0, 2, 1\]"
    ):
        bits_to_key([0, 2, 1])


@pytest.mark.parametrize(
    ("bits", "error", "message"),
    [
        ([[0, 1], [1, 0]], ValueError, "bits must be 1-D"),
        ([], ValueError, r"bits must have length in \[1, 30\], actual length: 0"),
        ([0] * 31, ValueError, "actual length: 31"),
        (["0", "1"], TypeError, "bits must hold 0/1 numbers"),
        ([0.5, 1.0], ValueError, "bits must hold only 0 and 1"),
    ],
)
def test_bad_bits(bits, error, message):
    with pytest.raises(error, match=message):
        bits_to_key(bits)


@pytest.mark.parametrize(("key", "n"), [(256, 8), (-1, 8), (2, 1)])
def test_key_out_of_range(key, n):
    high = (1 << n) - 1
    with pytest.raises(
        ValueError, match=rf"key must be an integer in \[0, {high}\], actual value: {key}"
    ):
        key_to_bits(key, n)


@pytest.mark.parametrize("key", [1.0, True, "3"])
def test_key_of_wrong_type(key):
    with pytest.raises(TypeError, match="key must be an integer"):
        key_to_bits(key)


def _disc_mask_by_definition(dx, dy, body_radius, radius, heading, n):
    """disc_mask's definition, sector by sector: what disc_mask_rays computed before its
    shortcuts (the own sector by sector_of, each other one by its nearer boundary segment)."""
    d = math.hypot(dx, dy)
    trivial = _trivial_disc_mask(d, body_radius, radius, n)
    if trivial >= 0:
        return trivial
    ray_x, ray_y = boundary_rays(heading, n)
    own = sector_of(dx, dy, heading, n)
    distances = [_segment_distance(dx, dy, ray_x[k], ray_y[k], radius) for k in range(n)]
    mask = 0
    for k in range(n):
        gap = max(d - radius, 0.0) if k == own else min(distances[k], distances[(k + 1) % n])
        if gap < body_radius:
            mask |= 1 << k
    return mask


@settings(max_examples=300, deadline=None)
@given(
    dx=st.floats(-2.5, 2.5),
    dy=st.floats(-2.5, 2.5),
    heading=headings,
    body_radius=st.one_of(st.floats(1e-3, 1.5), st.just(0.3), st.just(0.0)),
    radius=st.one_of(st.just(1.0), st.floats(0.05, 3.0)),
    n=n_values,
)
def test_disc_mask_rays_shortcuts_give_the_definition(dx, dy, heading, body_radius, radius, n):
    ray_x, ray_y = boundary_rays(heading, n)
    expected = _disc_mask_by_definition(dx, dy, body_radius, radius, heading, n)
    assert disc_mask_rays(dx, dy, body_radius, radius, heading, n, ray_x, ray_y) == expected


@settings(max_examples=300, deadline=None)
@given(
    heading=headings,
    n=st.integers(2, 16),
    ray=st.integers(0, 15),
    turn=st.one_of(st.just(0.0), st.sampled_from([1e-17, -1e-17, 1e-12, -1e-12, 1e-9, -1e-9])),
    distance=st.one_of(
        st.sampled_from([0.3, 0.3 + 1e-16, 1.0, 1.3, 1.3 - 1e-15, 1.3 + 1e-15, 0.7]),
        st.floats(0.3, 1.3),
    ),
    side=st.sampled_from([0.0, 0.3, -0.3, 0.3 - 1e-16, -0.3 + 1e-16, 0.1]),
)
def test_disc_mask_rays_on_and_beside_the_boundaries(heading, n, ray, turn, distance, side):
    """Centres on a boundary ray (and a hair beside it), or at body_radius from its line, at
    the distances where a sector's mark changes: where the shortcuts could go wrong."""
    ray_x, ray_y = boundary_rays(heading, n)
    k = ray % n
    angle = heading + k * (TWO_PI / n) + turn
    ux, uy = math.cos(angle), math.sin(angle)
    dx = distance * ux - side * uy
    dy = distance * uy + side * ux
    for dx_, dy_ in ((dx, dy), (ray_x[k] * distance, ray_y[k] * distance)):
        expected = _disc_mask_by_definition(dx_, dy_, 0.3, 1.0, heading, n)
        assert disc_mask_rays(dx_, dy_, 0.3, 1.0, heading, n, ray_x, ray_y) == expected


@settings(max_examples=400, deadline=None)
@given(
    x=st.one_of(st.floats(0.0, 10.0), st.sampled_from([0.0, 10.0, 0.5, 9.5, 1.0, 9.0])),
    y=st.one_of(st.floats(0.0, 10.0), st.sampled_from([0.0, 10.0, 0.3, 9.7, 1.0, 9.0])),
    heading=st.one_of(
        headings, st.sampled_from([0.0, math.pi / 4, math.pi / 2, math.pi, -math.pi / 2, 3.0])
    ),
    radius=st.one_of(st.just(1.0), st.floats(0.1, 6.0)),
    n=n_values,
)
def test_wall_mask_rays_gives_wall_mask(x, y, heading, radius, n):
    ray_x, ray_y = boundary_rays(heading, n)
    expected = wall_mask(x, y, 0.0, 10.0, 0.0, 10.0, radius, heading, n)
    assert wall_mask_rays(x, y, 0.0, 10.0, 0.0, 10.0, radius, heading, n, ray_x, ray_y) == expected


@settings(max_examples=300, deadline=None)
@given(
    heading=headings,
    n=st.integers(1, 16),
    ray=st.integers(0, 15),
    wall=st.integers(0, 3),
    nudge=st.sampled_from([0.0, 1e-16, -1e-16, 1e-13, -1e-13, 2e-9, -2e-9]),
)
def test_wall_mask_rays_where_a_ray_just_reaches_the_wall(heading, n, ray, wall, nudge):
    """The wall at radius * cos from the robot along a ray: the comparison on the edge."""
    ray_x, ray_y = boundary_rays(heading, n)
    k = ray % n
    phi = (math.pi, 0.0, -0.5 * math.pi, 0.5 * math.pi)[wall]
    c = _ray_cosine(heading + k * (TWO_PI / n) if k else heading, phi)
    h = min(max(abs(c) + nudge, 0.0), 0.999)
    x, y = 5.0, 5.0
    if wall == 0:
        x = h
    elif wall == 1:
        x = 10.0 - h
    elif wall == 2:
        y = h
    else:
        y = 10.0 - h
    expected = wall_mask(x, y, 0.0, 10.0, 0.0, 10.0, 1.0, heading, n)
    assert wall_mask_rays(x, y, 0.0, 10.0, 0.0, 10.0, 1.0, heading, n, ray_x, ray_y) == expected
