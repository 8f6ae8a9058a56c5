"""Cooperative foraging on Mesa's grid, built on the public toolkit (:mod:`seqq.toolkit`).

Robots on an ``OrthogonalMooreGrid`` look for food in patches, carry it one unit at a time to
the nest in the middle, and learn together by the paper's algorithms. The knowledge base K
shares the patches that any robot has seen, so an empty-handed robot that senses no food heads
for the least-claimed known patch instead of searching at random. Patches deplete: the last
unit taken forgets the patch in K. A trial ends when all the food is home, or at the step
limit; then the food and the robots are placed at random again and the rules carry over.

Every random number comes from ``model.rng``: the placement, and one uniform number per robot
per step (the toolkit's loop). The same seed gives the same run.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from mesa.discrete_space import OrthogonalMooreGrid

from models.foraging.agents import Forager
from seqq.toolkit import LEARNING_PARAMETERS, LearningModel, Param, arguments

__all__ = ["PARAMETERS", "ForagingModel"]

_P = Param
_BIG = 1e9

#: Every parameter of :class:`ForagingModel`: the toolkit's learning parameters and the task's.
PARAMETERS: dict[str, Param] = {
    **{
        p.name: p
        for p in [
            _P("n_robots", int, 10, "number of robots", low=1, high=100_000),
            _P("width", int, 20, "grid width in cells", low=5, high=2_000),
            _P("height", int, 20, "grid height in cells", low=5, high=2_000),
            _P("n_patches", int, 3, "food patches", low=1, high=10_000),
            _P(
                "patch_radius",
                int,
                1,
                "a patch's cells: within this of its centre",
                low=0,
                high=20,
            ),
            _P("food_per_cell", int, 2, "units of food in each cell of a patch", low=1, high=1000),
            _P("sensing_radius", int, 2, "how many cells away a robot senses", low=1, high=20),
            _P(
                "nest_radius",
                int,
                1,
                "the nest's cells: within this of the centre",
                low=0,
                high=20,
            ),
            _P(
                "reward_approach",
                float,
                0.2,
                "moving nearer food or the nest",
                low=-_BIG,
                high=_BIG,
            ),
            _P("reward_away", float, -0.2, "moving away from it", low=-_BIG, high=_BIG),
            _P("reward_pickup", float, 1.0, "picking up a unit of food", low=-_BIG, high=_BIG),
            _P("reward_deliver", float, 1.0, "bringing a unit to the nest", low=-_BIG, high=_BIG),
        ]
    },
    **LEARNING_PARAMETERS,
}


class ForagingModel(LearningModel):
    """Robots learning to bring food home together, on Mesa's discrete grid.

    Args:
        n_robots: Number of robots (default 10).
        width: Grid width in cells (default 20).
        height: Grid height in cells (default 20).
        n_patches: Food patches, placed at random each trial (default 3).
        patch_radius: A patch is the cells within this Chebyshev distance of its centre
            (default 1: 3 x 3 cells).
        food_per_cell: Units of food in each cell of a patch (default 2).
        sensing_radius: A robot senses food this many cells away (default 2).
        nest_radius: The nest is the cells within this distance of the grid's centre
            (default 1).
        reward_approach: Reward for a move nearer the food sensed, or the nest when carrying
            (default 0.2).
        reward_away: Reward for a move away from it (default -0.2).
        reward_pickup: Reward for picking up a unit (default 1).
        reward_deliver: Reward for delivering a unit to the nest (default 1).
        **kwargs: The toolkit's learning parameters (:class:`~seqq.toolkit.LearningModel`):
            ``algorithm``, ``alpha``, ``gamma``, ``epsilon``, ``epsilon_decay``,
            ``epsilon_min``, ``share_every``, ``impressibility``, ``expertise``,
            ``guide_limit``, ``n_trials``, ``max_trial_steps``, ``closing_step``,
            ``knowledge``, ``step_data`` and ``seed``.

    Raises:
        TypeError: A parameter of the wrong type or an unknown parameter.
        ValueError: A value out of range, or more robots and food than the grid can hold.
    """

    PARAMETERS = PARAMETERS
    MODEL_REPORTERS: ClassVar[dict[str, str]] = {
        "Carrying": "carrying",
        "Delivered": "delivered",
        "FoodLeft": "food_left",
    }
    TRIAL_COLUMNS: ClassVar[tuple[str, ...]] = ("delivered", "food_total")

    def __init__(
        self,
        *,
        n_robots: int = 10,
        width: int = 20,
        height: int = 20,
        n_patches: int = 3,
        patch_radius: int = 1,
        food_per_cell: int = 2,
        sensing_radius: int = 2,
        nest_radius: int = 1,
        reward_approach: float = 0.2,
        reward_away: float = -0.2,
        reward_pickup: float = 1.0,
        reward_deliver: float = 1.0,
        **kwargs: Any,
    ) -> None:
        super().__init__(**arguments(locals()), **kwargs)
        p = self.params
        for name in (
            "n_robots", "width", "height", "n_patches", "patch_radius", "food_per_cell",
            "sensing_radius", "nest_radius", "reward_approach", "reward_away",
            "reward_pickup", "reward_deliver",
        ):  # fmt: skip
            setattr(self, name, p[name])
        self.grid = OrthogonalMooreGrid((self.width, self.height), torus=False, random=self.random)
        self.nest = (self.width // 2, self.height // 2)
        self.food = np.zeros((self.width, self.height), dtype=np.int64)
        #: Which patch each cell belongs to (-1: none).
        self.patch_of = np.full((self.width, self.height), -1, dtype=np.int64)
        self.patch_centres: list[tuple[int, int]] = []
        self.patch_food: list[int] = []
        self.food_total = 0
        self.delivered = 0
        robots = [Forager(self) for _ in range(self.n_robots)]
        self.start(robots, n_state_bits=9, n_actions=8)

    @classmethod
    def check_parameters(cls, p: dict[str, Any]) -> None:
        """The learning's checks, then room on the grid for the nest, the patches and robots."""
        super().check_parameters(p)
        _check_room(
            p["width"], p["height"], p["n_patches"], p["patch_radius"], p["nest_radius"],
            p["n_robots"],
        )  # fmt: skip

    def _centre_grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every centre where a patch fits inside the grid, and which of them clear the nest."""
        return _centre_grid(self.width, self.height, self.patch_radius, self.nest_radius)

    # -- the task ----------------------------------------------------------------------------
    def in_nest(self, x: int, y: int) -> bool:
        """Whether cell ``(x, y)`` is part of the nest."""
        nx, ny = self.nest
        return max(abs(x - nx), abs(y - ny)) <= self.nest_radius

    def take_food(self, x: int, y: int) -> None:
        """One unit of food leaves cell ``(x, y)``; an emptied patch is forgotten in K."""
        self.food[x, y] -= 1
        patch = int(self.patch_of[x, y])
        self.patch_food[patch] -= 1
        if self.patch_food[patch] == 0:
            self.knowledge.targets.forget(patch)

    def place(self) -> None:
        """New patches at random away from the nest and each other; the robots at random.

        Each patch's centre is drawn uniformly from every centre where it fits (inside the
        grid, clear of the nest and of the patches placed before it), and the robots from
        every cell that holds no food and is not in the nest. The build's room check makes
        sure that every patch finds a centre however the earlier ones fell, so the error
        below guards an impossible case.
        """
        rng = self.rng
        r = self.patch_radius
        side = 2 * r + 1
        self.food[:] = 0
        self.patch_of[:] = -1
        self.patch_centres = []
        self.patch_food = []
        xs, ys, clear_of_nest = self._centre_grid()
        for k in range(self.n_patches):
            # cells of earlier patches in each side x side block, by an integral image
            used = np.zeros((self.width + 1, self.height + 1), dtype=np.int64)
            used[1:, 1:] = np.cumsum(np.cumsum(self.patch_of >= 0, axis=0), axis=1)
            overlap = used[side:, side:] - used[:-side, side:] - used[side:, :-side]
            overlap += used[:-side, :-side]
            fits = np.flatnonzero((overlap == 0) & clear_of_nest)
            if fits.size == 0:
                raise ValueError(
                    f"no room is left for patch {k} of n_patches={self.n_patches} "
                    f"(patch_radius={r}) on a {self.width} x {self.height} grid"
                )
            at = int(fits[rng.integers(fits.size)])
            cx, cy = int(xs.flat[at]), int(ys.flat[at])
            block = (slice(cx - r, cx + r + 1), slice(cy - r, cy + r + 1))
            self.patch_of[block] = k
            self.food[block] = self.food_per_cell
            self.patch_centres.append((cx, cy))
            self.patch_food.append(side * side * self.food_per_cell)
        self.food_total = int(self.food.sum())
        self.delivered = 0
        cells = [
            (x, y)
            for x in range(self.width)
            for y in range(self.height)
            if self.food[x, y] == 0 and not self.in_nest(x, y)
        ]
        chosen = rng.choice(len(cells), size=len(self.robots), replace=False)
        for robot, k in zip(self.robots, chosen.tolist(), strict=True):
            robot.carrying = False
            robot.cell = self.grid[cells[k]]

    def trial_done(self) -> bool:
        """All the food is home."""
        return self.delivered == self.food_total

    def trial_row(self) -> dict[str, Any]:
        """Units delivered and units placed in the trial."""
        return {"delivered": self.delivered, "food_total": self.food_total}

    # -- reporters ---------------------------------------------------------------------------
    @property
    def carrying(self) -> int:
        """Robots carrying food now."""
        return sum(robot.carrying for robot in self.robots)

    @property
    def food_left(self) -> int:
        """Units of food still in the patches."""
        return int(sum(self.patch_food))


def _check_room(
    width: int, height: int, n_patches: int, patch_radius: int, nest_radius: int, n_robots: int
) -> None:
    """Refuse sizes whose nest, patches and robots may not fit the grid in some trial."""
    side = 2 * patch_radius + 1
    nest = (2 * nest_radius + 1) ** 2
    cells = width * height
    need = nest + n_patches * side * side + n_robots
    if side > min(width, height) or 2 * nest_radius + 1 > min(width, height):
        raise ValueError(
            f"patch_radius and nest_radius must fit the grid: a patch is {side} cells "
            f"across and the grid is {width} x {height}"
        )
    nx, ny = width // 2, height // 2
    r = patch_radius
    reach = max(nx - r, width - 1 - r - nx, ny - r, height - 1 - r - ny)
    if reach <= r + nest_radius:
        raise ValueError(
            f"patch_radius={r} and nest_radius={nest_radius} leave no room for a "
            f"patch outside the nest on a {width} x {height} grid"
        )
    if need > cells // 2:
        raise ValueError(
            f"n_robots, n_patches, patch_radius and nest_radius need {need} cells (the "
            f"nest, the patches and one cell per robot); at most half the grid's {cells} "
            f"cells may be used, so that a random placement always succeeds"
        )
    centres = int(_centre_grid(width, height, patch_radius, nest_radius)[2].sum())
    blocked = (4 * r + 1) ** 2
    always = 1 + (centres - 1) // blocked
    if n_patches > always:
        raise ValueError(
            f"n_patches={n_patches} of patch_radius={r} may not fit a {width} x "
            f"{height} grid in a later trial: each patch placed rules out up to "
            f"{blocked} of the {centres} centres clear of the nest, so at most {always} "
            f"always fit; lower n_patches or patch_radius, or enlarge the grid"
        )


def _centre_grid(
    width: int, height: int, patch_radius: int, nest_radius: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every centre where a patch fits inside the grid, and which of them clear the nest."""
    r = patch_radius
    xs, ys = np.meshgrid(np.arange(r, width - r), np.arange(r, height - r), indexing="ij")
    nx, ny = width // 2, height // 2
    clear_of_nest = np.maximum(abs(xs - nx), abs(ys - ny)) > (r + nest_radius)
    return xs, ys, clear_of_nest
