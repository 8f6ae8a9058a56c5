"""The pursuit model's PettingZoo ParallelEnv: its class, its options and its Python step.

:mod:`models.pursuit.env` is the public module (it documents the environment and adds the
vector environment); this one holds what both it and :mod:`models.pursuit.vector` build on,
so that neither imports the other.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from gymnasium import spaces

from models.pursuit.agents import Predator
from models.pursuit.model import PursuitModel
from seqq import fpmath
from seqq.params import Param
from seqq.sensing import sector_of
from seqq.toolkit.env import OPTIONS as ENV_OPTIONS
from seqq.toolkit.env import ModelParallelEnv, bits_space, constructors

__all__ = [
    "OPTIONS",
    "PursuitParallelEnv",
    "act_given",
    "draw_arena",
    "env",
    "observe_python",
    "parallel_env",
    "play_python",
]

_BIG = 1e9

#: The environment's own options, besides the model's parameters (``obs_space`` too).
OPTIONS: dict[str, Param] = {
    **ENV_OPTIONS,
    **{
        p.name: p
        for p in [
            Param(
                "observe_target",
                bool,
                False,
                "also observe the sector of the target of K the predator would head for",
            ),
            Param(
                "team_reward",
                float,
                0.0,
                "reward every predator gets for each prey surrounded in the step",
                low=-_BIG,
                high=_BIG,
            ),
        ]
    },
}


class PursuitParallelEnv(ModelParallelEnv):
    """:class:`~models.pursuit.model.PursuitModel` as a PettingZoo ParallelEnv.

    Args:
        model_cls: :class:`~models.pursuit.model.PursuitModel` (or a subclass).
        render_mode: None or ``"rgb_array"`` (:func:`draw_arena`).
        obs_space: ``"box"`` (default): ``Box(0, 1, (n,), int8)``; ``"multibinary"``:
            ``MultiBinary(n)``, the same bits.
        observe_target: Add the sector of K's target to the observation (default False).
        team_reward: Reward every predator gets for each prey surrounded in a step (default 0).
        **params: The model's parameters, except ``seed`` and ``n_trials``.
    """

    AGENT_NAME = "predator"
    OPTIONS: ClassVar[dict[str, Param]] = OPTIONS
    RENDER_MODES = ("rgb_array",)

    def make_observation_space(self, model: PursuitModel) -> spaces.Space:
        """``n_sectors`` bits, ``2 * n_sectors`` with ``observe_target`` (:func:`bits_space`)."""
        self._width = model.n_sectors * (2 if self.options["observe_target"] else 1)
        return bits_space(self._width, self.options["obs_space"])

    def observe(self, model: PursuitModel) -> np.ndarray:
        """The observations at the start of an episode."""
        obs = np.empty((model.n_predators, self._width), dtype=np.int8)
        fast = model._fast
        if fast is None:
            observe_python(model, obs, self.options["observe_target"])
        else:
            rewards = np.empty(0)
            fast.env_step(model, None, obs, rewards, 0.0, self.options["observe_target"])
        return obs

    def play(self, model: PursuitModel, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One step with the predators' actions, on the model's engine."""
        obs = np.empty((model.n_predators, self._width), dtype=np.int8)
        rewards = np.empty(model.n_predators)
        options = self.options
        fast = model._fast
        if fast is None:
            play_python(model, actions, obs, rewards, options["team_reward"])
            observe_python(model, obs, options["observe_target"])
        else:
            fast.env_step(
                model, actions, obs, rewards, options["team_reward"], options["observe_target"]
            )
        return obs, rewards

    def make_state_space(self, model: PursuitModel) -> spaces.Space:
        """The space of :meth:`global_state`: a ``Box`` of float32 (see there)."""
        n = model.n_predators + model.n_preys
        low = [0.0] * (2 * n) + [-1.0] * (2 * n if model.egocentric else 0)
        low += [0.0] * model.n_preys
        low_array = np.array(low, dtype=np.float32)
        return spaces.Box(low_array, np.ones_like(low_array), dtype=np.float32)

    def global_state(self, model: PursuitModel) -> np.ndarray:
        """Where every robot is, and which preys are surrounded: one float32 row.

        ``x / width`` and ``y / height`` of every robot (predators, then preys: 2 numbers
        each); with ``frame="egocentric"``, the cosine and the sine of each one's heading (2
        more each, in the same order); then 1.0 for each surrounded prey, 0.0 for a free one.
        """
        width, height = model.params["width"], model.params["height"]
        parts = [(model.space.agent_positions / (width, height)).ravel()]
        if model.egocentric:  # seqq.fpmath's: the same bits on every CPU
            turns = [fpmath.sincos(r.heading) for r in (*model.predators, *model.preys)]
            parts.append(np.array([(c, s) for s, c in turns]).ravel())
        parts.append(1.0 - np.asarray(model.free_prey, dtype=float))
        return np.concatenate(parts).astype(np.float32)

    def draw(self, model: PursuitModel) -> np.ndarray:
        """:func:`draw_arena`."""
        return draw_arena(model)


parallel_env, env = constructors(PursuitModel, PursuitParallelEnv)


# -- the step with the actions injected, by the Mesa agents' Python methods ------------------
def act_given(predator: Predator, action: int) -> None:
    """The predator moves along ``action`` (the centre of that sector), as it is told.

    Its mode says what the model would have done: ``"tracking"`` when it senses a prey,
    ``"guided"`` when it was shown a target of K (``observe_target``), else ``"searching"``.
    """
    predator.action = action
    if predator.state != 0:
        predator.mode = "tracking"
        predator.goal = -1
    else:
        predator.mode = "guided" if predator.goal >= 0 else "searching"
    predator.perform(action)  # no approach point: it moves max_step


def play_python(
    model: PursuitModel, actions: np.ndarray, obs: np.ndarray, rewards: np.ndarray, team: float
) -> None:
    """One environment step on ``engine="mesa"``; ``rewards[i]`` gets predator i's reward.

    As :meth:`PursuitModel.play` runs a step, with :func:`act_given` for the predators' act
    and no learning: the step's uniform numbers, each predator's sense, move and reward in
    index order, then the preys' flight and the surround rule (``after_robots``).
    """
    model.uniforms = model.rng.random(model.n_uniforms).tolist()
    model.claims = {}
    model.count_s0 = 0
    model.count_searching = 0
    model.picker.reset(model.claims)
    model.before_robots()
    for predator, action in zip(model.predators, actions.tolist(), strict=True):
        predator._sense()
        act_given(predator, action)
        predator.last_reward = rewards[predator.index] = predator.reward()
    before = model.n_surrounded
    model.picker.reset(model.claims)
    model.after_robots()
    model.trial_step += 1
    caught = model.n_surrounded - before
    if caught > 0:
        rewards += team * caught


def observe_python(model: PursuitModel, obs: np.ndarray, with_target: bool) -> None:
    """Every predator's observation into ``obs`` on ``engine="mesa"`` (see the module).

    The claims start afresh, as at the start of a step. Each predator senses as before acting
    (K records the sightings); with ``with_target``, predator after predator, one that senses
    a prey claims the nearest, and one that senses none picks a target of K as the model's
    guidance does, claims it, and heads for it (``goal``, so that K forgets a target found
    gone, as in the model).
    """
    n = model.n_sectors
    use_k = model.learner.settings.knowledge_base
    picker = model.picker
    arena = model.arena
    model.claims = {}
    picker.reset(model.claims)
    keys = []
    step = model.steps
    for predator in model.predators:
        key = predator.observe()
        predator._keep_scan()
        if use_k:
            picker.record(predator.sight(), step)
        keys.append(key)
        if not with_target:
            continue
        goal = -1
        sector = -1
        if key != 0:
            picker.claim(predator.prey)
        elif use_k:
            x, y = arena.x[predator.index], arena.y[predator.index]
            target = picker.guide(x, y)
            if target is not None:
                goal = target.key
                sector = sector_of(target.x - x, target.y - y, predator.heading, n)
        predator.goal = goal
        obs[predator.index, n:] = 0
        if sector >= 0:
            obs[predator.index, n + sector] = 1
    obs[:, :n] = (np.array(keys, dtype=np.int64)[:, None] >> np.arange(n)) & 1


# -- rgb_array ---------------------------------------------------------------------------------
#: Colours of the picture: outside the arena, the arena, predators, free and surrounded preys.
COLOURS = {
    "outside": (210, 210, 210),
    "arena": (255, 255, 255),
    "predator": (31, 119, 180),
    "prey": (214, 39, 40),
    "surrounded": (44, 160, 44),
}


def draw_arena(model: PursuitModel, *, max_pixels: int = 600) -> np.ndarray:
    """The arena as an ``(H, W, 3)`` uint8 image, drawn with numpy (no display needed).

    The arena is white on grey; each robot a disc of radius ``body_radius`` (at least two
    pixels): predators blue, free preys red, surrounded preys green. Up is +y.

    Args:
        model: The pursuit model.
        max_pixels: The longer side of the arena, in pixels (at most 40 per unit of length).
    """
    width, height = model.params["width"], model.params["height"]
    scale = min(40.0, max_pixels / max(width, height))
    margin = 4
    w = math.ceil(width * scale) + 2 * margin
    h = math.ceil(height * scale) + 2 * margin
    image = np.empty((h, w, 3), dtype=np.uint8)
    image[:] = COLOURS["outside"]
    image[margin : h - margin, margin : w - margin] = COLOURS["arena"]
    radius = max(2.0, model.body_radius * scale)
    reach = math.ceil(radius)
    offsets = np.arange(-reach, reach + 1)
    disc = offsets[:, None] ** 2 + offsets[None, :] ** 2 <= radius * radius
    positions = model.space.agent_positions
    free = np.asarray(model.free_prey, dtype=bool)
    n_pred = model.n_predators
    kinds = ["predator"] * n_pred + ["prey" if f else "surrounded" for f in free]
    for (x, y), kind in zip(positions.tolist(), kinds, strict=True):
        col = margin + round(x * scale)
        row = margin + round((height - y) * scale)
        r0, c0 = row - reach, col - reach
        rows = slice(max(r0, 0), min(row + reach + 1, h))
        cols = slice(max(c0, 0), min(col + reach + 1, w))
        mask = disc[rows.start - r0 : rows.stop - r0, cols.start - c0 : cols.stop - c0]
        image[rows, cols][mask] = COLOURS[kind]
    return image
