"""The compiled engine of the pursuit model: ``PursuitModel(engine="fast")``.

The model, its Mesa agents, its DataCollector and its trial bookkeeping stay what they are;
only the inner loop of a step (every predator's sense, act and learn, the preys' flight and the
surround rule) runs in :func:`models.pursuit.kernel.run_steps`, over the arrays held here. Both
engines give the same run for the same seed and parameters, to the last bit
(``tests/pursuit/test_fast.py``).

Who holds the truth:

- Positions live in Mesa's space array, which the kernel writes directly, so ``agent.position``
  is always current. Headings and each robot's per-step fields (state, rule, action, mode,
  prey, goal, reward; a prey's state and ``surrounded``) live in the engine's arrays, and the
  agents' attributes read and write them (:class:`FastPredator`, :class:`FastPrey`).
- The learning state (the rules repository, the robots' own tables and reward sums, the
  knowledge base K) and the arena's cell list are held twice, as Python objects and as arrays.
  After a kernel call the arrays are ahead; the first access to ``model.knowledge`` or
  ``model.learner`` (one part, :data:`~models.pursuit.agents.LEARNING`: the learner writes
  into R) or to ``model.arena`` (:data:`~models.pursuit.agents.ARENA`) brings those objects up
  to date (:meth:`FastEngine.pull`), and the next kernel call copies what was pulled back
  (:meth:`FastEngine.push`). So whatever the caller does with the objects between two steps
  is seen by the next one, and a run that does not look costs no copy at all: a trial's end
  runs the learner's own ``end_trial`` on the arrays (:meth:`FastEngine.end_trial`,
  :class:`ArrayTables`) and clears K there, and a new trial places every robot anew, so it
  drops the arena's arrays instead of pulling them (:meth:`FastEngine.replace_arena`).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import mesa
import numpy as np

import models.pursuit.kernel as kernel
from models.pursuit.agents import ARENA, LEARNING, Predator, Prey
from seqq import fpmath
from seqq.guidance import cell_offsets, distance_floor
from seqq.knowledge import Target
from seqq.mesa_compat import (
    count_steps,
    file_agent_as,
    position_array,
    reporter_columns,
    unfile_agent,
)
from seqq.toolkit.model import LastRowCollector
from seqq.toolkit.robot import MODES as ROBOT_MODES

if TYPE_CHECKING:
    from models.pursuit.model import PursuitModel

__all__ = ["MODES", "ArrayTables", "CompiledSteps", "FastEngine", "FastPredator", "FastPrey"]

_log = logging.getLogger("seqq")

#: Predator modes by their code in the engine's arrays (the toolkit's, in its order).
MODES = ROBOT_MODES
_TABLES = {"private": kernel.PRIVATE, "shared": kernel.SHARED, "team": kernel.TEAM}
#: The actions and uniform numbers of an environment call that only observes.
_NO_ACTIONS = np.zeros(0, dtype=np.int64)
_NO_UNIFORMS = np.zeros(0)
#: Uniform numbers drawn at a time by the fast engine (robots x steps).
CHUNK_NUMBERS = 1 << 21


class FastEngine:
    """The array state of one model and the calls into the kernel.

    Args:
        model: The model being built; its parameters, arena and space exist already.
    """

    def __init__(self, model: PursuitModel) -> None:
        p = model.params
        arena = model._arena
        n_pred, n_prey = model.n_predators, model.n_preys
        n = n_pred + n_prey
        s = model.n_sectors
        self.n = n
        self.max_rules = 2**s
        float_params = np.zeros(kernel.N_FLOAT_PARAMS)
        float_params[kernel.F_WIDTH] = arena.width
        float_params[kernel.F_HEIGHT] = arena.height
        float_params[kernel.F_RADIUS] = model.sensing_radius
        float_params[kernel.F_R2] = model.sensing_radius * model.sensing_radius
        float_params[kernel.F_MAX_STEP] = model.max_step
        float_params[kernel.F_PREY_STEP] = model.prey_step
        float_params[kernel.F_MIN_DIST] = arena.min_distance
        float_params[kernel.F_BODY] = model.body_radius
        float_params[kernel.F_SECTOR_WIDTH] = model.sector_width
        float_params[kernel.F_CELL] = arena.cell_size
        float_params[kernel.F_ALPHA] = p["alpha"]
        float_params[kernel.F_GAMMA] = p["gamma"]
        float_params[kernel.F_R_APPROACH] = model.reward_approach
        float_params[kernel.F_R_AWAY] = model.reward_away
        self.float_params = float_params
        int_params = np.zeros(kernel.N_INT_PARAMS, dtype=np.int64)
        int_params[kernel.I_PRED] = n_pred
        int_params[kernel.I_PREY] = n_prey
        int_params[kernel.I_SECTORS] = s
        int_params[kernel.I_NX] = arena.nx
        int_params[kernel.I_NY] = arena.ny
        int_params[kernel.I_EGO] = int(model.egocentric)
        int_params[kernel.I_HULL] = int(model.surround == "hull")
        int_params[kernel.I_TTL] = -1 if p["target_ttl"] is None else p["target_ttl"]
        int_params[kernel.I_GUIDE_LIMIT] = p["guide_limit"] or 0
        int_params[kernel.I_MAX_TRIAL_STEPS] = model.max_trial_steps
        int_params[kernel.I_MAX_RULES] = self.max_rules
        self.int_params = int_params
        self.cnt = np.zeros(kernel.N_CNT, dtype=np.int64)
        self.pos = position_array(model.space)
        self.robot_floats = np.zeros((n, kernel.N_ROBOT_FLOATS))
        self.robot_ints = np.full((n, kernel.N_ROBOT_INTS), -1, dtype=np.int64)
        self.robot_ints[:, kernel.R_SEEN] = 0
        self.robot_ints[:, kernel.R_STATE] = 0
        self.robot_ints[:, kernel.R_RULE] = 0
        self.cell_lists = np.full((arena.nx * arena.ny, kernel.N_CELL_COLUMNS), -1, dtype=np.int64)
        self.robot_links = np.full((n, kernel.N_LINK_COLUMNS), -1, dtype=np.int64)
        self.target_xy = np.zeros((n_prey, 2))
        self.target_fields = np.zeros((n_prey, kernel.N_TARGET_FIELDS), dtype=np.int64)
        self._index_k(arena.width, arena.height, model.sensing_radius, n_pred, n_prey)
        self.free = np.ones(n_prey, dtype=np.bool_)
        self.claims = np.zeros(n_prey, dtype=np.int64)
        self.taken = np.zeros((n_prey, s), dtype=np.uint8)
        self.rule_index = np.full(self.max_rules, -1, dtype=np.int64)
        self.rule_keys = np.zeros(self.max_rules, dtype=np.int64)
        self.rule_q = np.zeros((self.max_rules, s))
        self.rule_uses = np.zeros(self.max_rules, dtype=np.int64)
        self._tables(64, 256)
        #: Each predator's reward sums of the trial (all, positive, negative), and its team
        #: weight omega.
        self.learner_floats = np.zeros((n_pred, 4))
        # the same floats as seqq.guidance's approach directions
        self.approach_dirs = np.array(
            [
                (fpmath.cos(k * kernel.TWO_PI / s), fpmath.sin(k * kernel.TWO_PI / s))
                for k in range(s)
            ]
        )
        self.near = np.zeros(max(n, s), dtype=np.int64)
        #: Scratch rows for the kernel: sort keys or bearings, approach points (2), weights.
        self.scratch = np.zeros((4, max(n, s)))
        #: Each prey's cached mask: x, y, heading it was computed at; the heading of its
        #: cached boundary rays (``prey_rays``; NaN: none).
        self.prey_cached_at = np.zeros((n_prey, 4))
        self.prey_cached_at[:, 3] = np.nan
        self.prey_rays = np.zeros((n_prey, 2, s))
        self.prey_masks = np.full((n_prey, 2), -1, dtype=np.int64)
        self._weights = np.zeros(s)
        #: Row i: the preys predator i sensed before acting (``robot_ints[i, R_SEEN]`` of them).
        self.seen = np.zeros((n_pred, seen_width(model)), dtype=np.int32)
        #: The parts (:data:`ARENA`, :data:`LEARNING`) whose arrays are ahead of the objects.
        self.ahead: set[str] = set()

    def _index_k(self, width: float, height: float, radius: float, n_pred: int, n_prey: int):
        """The grid over K's targets and its cell offsets (see :func:`models.pursuit.kernel.pick`).

        About one prey per cell, as :class:`seqq.guidance.TargetPicker` sizes its grid.
        """
        side = max(radius, math.sqrt(width * height / max(1, n_prey)))
        gx = max(1, math.ceil(width / side))
        gy = max(1, math.ceil(height / side))
        offsets = cell_offsets(gx, gy)
        margin = 1e-9 * (side + width + height)
        self.offset_floors = np.array([distance_floor(b, side, margin) for b, _, _ in offsets])
        levels = n_pred + 2
        self.target_index = np.concatenate(
            [
                np.full(gx * gy + levels, -1, dtype=np.int64),
                np.zeros(levels, dtype=np.int64),
                np.array([(i, j) for _, i, j in offsets], dtype=np.int64).ravel(),
            ]
        )
        self.float_params[kernel.F_KCELL] = side
        self.int_params[kernel.I_KGX] = gx
        self.int_params[kernel.I_KGY] = gy
        self.int_params[kernel.I_KM] = len(offsets)

    def _tables(self, rows: int, slots: int) -> None:
        self.rows = np.zeros((rows, self.int_params[kernel.I_SECTORS]))
        self.slot_key = np.zeros(rows, dtype=np.int64)
        self.hash_keys = np.full(slots, -1, dtype=np.int64)
        self.hash_slots = np.zeros(slots, dtype=np.int64)

    def _ensure(self, rows: int) -> None:
        """Room for ``rows`` own-table rows, with the hash at most half full."""
        if rows <= self.rows.shape[0] and 2 * rows <= self.hash_keys.size:
            return
        used = int(self.cnt[kernel.C_ROWS_USED])
        size = self.rows.shape[0]
        while size < rows:
            size *= 2
        slots = self.hash_keys.size
        while slots < 2 * rows:
            slots *= 2
        old_rows, old_keys = self.rows, self.slot_key
        self._tables(size, slots)
        self.rows[:used] = old_rows[:used]
        self.slot_key[:used] = old_keys[:used]
        kernel.rebuild_hash(self.hash_keys, self.hash_slots, self.slot_key, used)

    # -- Python objects <-> arrays -------------------------------------------------------------
    def push(self, model: PursuitModel) -> None:
        """Copy the Python objects of the parts not :attr:`ahead` into the arrays."""
        cnt = self.cnt
        cnt[kernel.C_MOVES] = 0
        self.prey_masks[:, 0] = -1  # the preys' cached masks may be stale
        self.float_params[kernel.F_EPSILON] = model._learner.epsilon
        cnt[kernel.C_SURROUNDED] = model.n_preys - int(np.count_nonzero(self.free))
        cnt[kernel.C_TRIAL_STEP] = model.trial_step
        if ARENA not in self.ahead:
            self._push_arena(model)
        if LEARNING not in self.ahead:
            self._push_learning(model)
        self.ahead = {ARENA, LEARNING}

    def _push_arena(self, model: PursuitModel) -> None:
        arena = model._arena
        cells = arena.cells
        order = np.fromiter((i for members in cells for i in members), np.int64, self.n)
        cell = np.repeat(np.arange(len(cells)), [len(members) for members in cells])
        kernel.link_all(order, cell, self.cell_lists, self.robot_links, model.n_predators)
        self.robot_ints[:, kernel.R_CELL] = arena.cell_of

    def _push_learning(self, model: PursuitModel) -> None:
        rules = model._knowledge.rules
        count = len(rules)
        self.rule_index[:] = -1
        self.rule_index[rules.keys] = np.arange(count)
        self.rule_keys[:count] = rules.keys
        self.rule_q[:count] = rules.q
        self.rule_uses[:count] = rules.uses
        cnt = self.cnt
        cnt[kernel.C_RULES] = count
        learner = model._learner
        self.int_params[kernel.I_TABLE] = _TABLES[learner.settings.table]
        self.int_params[kernel.I_USE_K] = int(learner.settings.knowledge_base)
        self.int_params[kernel.I_SEQUENTIAL] = int(learner.settings.sequential)
        keys: list[int] = []
        values: list[list[float]] = []
        m = self.max_rules
        for i, table in enumerate(learner.tables):
            for rule, row in table.items():
                keys.append(i * m + rule)
                values.append(row)
        used = len(keys)
        cnt[kernel.C_ROWS_USED] = cnt[kernel.C_HASH_USED] = 0
        self._ensure(used + model.n_predators)
        if used:
            self.rows[:used] = values
            self.slot_key[:used] = keys
        kernel.rebuild_hash(self.hash_keys, self.hash_slots, self.slot_key, used)
        cnt[kernel.C_ROWS_USED] = cnt[kernel.C_HASH_USED] = used
        if model.n_predators:
            self.learner_floats[:, 0] = learner.reward_now
            self.learner_floats[:, 1] = learner.pos_now
            self.learner_floats[:, 2] = learner.neg_now
            self.learner_floats[:, 3] = learner._omega
        targets = model._knowledge.targets.targets
        first = model.n_predators
        fields = self.target_fields
        fields[:, kernel.K_IN] = 0
        for rank, (prey, t) in enumerate(targets.items()):
            p = prey - first
            self.target_xy[p] = (t.x, t.y)
            fields[p, kernel.K_IN : kernel.K_ORDER + 1] = (1, t.moving, t.seen_at, rank)
        cnt[kernel.C_K_NEXT] = cnt[kernel.C_K_SIZE] = len(targets)
        self._reindex_targets()

    def _reindex_targets(self) -> None:
        kernel.k_reindex(
            self.target_xy, self.target_fields, self.target_index, self.claims,
            self.float_params, self.int_params,
        )  # fmt: skip

    def pull(self, model: PursuitModel, part: str) -> None:
        """Bring the Python objects of ``part`` up to date with the arrays, if they are behind."""
        if part not in self.ahead:
            return
        self.ahead.discard(part)
        if part == ARENA:
            self._pull_arena(model)
        else:
            self._pull_learning(model)

    def replace_arena(self) -> None:
        """The caller places every robot anew: the arena's arrays need not be pulled first."""
        self.ahead.discard(ARENA)

    def _pull_arena(self, model: PursuitModel) -> None:
        arena = model._arena
        n = self.n
        arena.x[:] = self.pos[:n, 0].tolist()
        arena.y[:] = self.pos[:n, 1].tolist()
        arena.cell_of[:] = self.robot_ints[:, kernel.R_CELL].tolist()
        arena.cells[:] = _lists(self.cell_lists, self.robot_links, 0)
        arena.layer[:] = _lists(self.cell_lists, self.robot_links, 1)
        arena.moves += 1  # every cached prey mask is stale now
        arena.stamp = [arena.moves] * len(arena.stamp)

    def _pull_learning(self, model: PursuitModel) -> None:
        first = model.n_predators
        rules = model._knowledge.rules
        count = int(self.cnt[kernel.C_RULES])
        rules.keys = self.rule_keys[:count].tolist()
        rules.index = {key: rule for rule, key in enumerate(rules.keys)}
        rules.q = self.rule_q[:count].tolist()
        rules.uses = self.rule_uses[:count].tolist()
        learner = model._learner
        if learner.own:
            tables: list[dict[int, list[float]]] = [{} for _ in range(learner.n)]
            used = int(self.cnt[kernel.C_ROWS_USED])
            m = self.max_rules
            for key, row in zip(
                self.slot_key[:used].tolist(), self.rows[:used].tolist(), strict=True
            ):
                tables[key // m][key % m] = row
            learner.tables = tables
        learner.reward_now = self.learner_floats[:, 0].tolist()
        learner.pos_now = self.learner_floats[:, 1].tolist()
        learner.neg_now = self.learner_floats[:, 2].tolist()
        targets = model._knowledge.targets.targets
        targets.clear()
        fields = self.target_fields
        known = np.flatnonzero(fields[:, kernel.K_IN])
        for p in known[np.argsort(fields[known, kernel.K_ORDER], kind="stable")].tolist():
            targets[first + p] = Target(
                first + p,
                float(self.target_xy[p, 0]),
                float(self.target_xy[p, 1]),
                int(fields[p, kernel.K_MOVING]),
                int(fields[p, kernel.K_SEEN]),
            )

    # -- trials on the arrays -------------------------------------------------------------------
    def end_trial(self, model: PursuitModel, trial: int) -> None:
        """``model.learner.end_trial(trial)`` with the learning state left in the arrays.

        The learner's own code runs (expertise, sharing, team weights, epsilon), reaching the
        tables and R's values through :class:`ArrayTables`; only its reward sums of the trial
        are brought over, and back.
        """
        learner = model._learner
        learner_floats = self.learner_floats
        learner.reward_now = learner_floats[:, 0].tolist()
        learner.pos_now = learner_floats[:, 1].tolist()
        learner.neg_now = learner_floats[:, 2].tolist()
        learner.end_trial(trial, ArrayTables(self) if learner.own else None)
        learner_floats[:, :3] = 0.0
        learner_floats[:, 3] = learner._omega
        self.float_params[kernel.F_EPSILON] = learner.epsilon

    def clear_targets(self) -> None:
        """``model.knowledge.targets.clear()`` on the arrays."""
        self.target_fields[:, kernel.K_IN] = 0
        self.cnt[kernel.C_K_NEXT] = self.cnt[kernel.C_K_SIZE] = 0
        self._reindex_targets()

    # -- running --------------------------------------------------------------------------------
    def run(self, model: PursuitModel, u: np.ndarray, steps_before: int) -> tuple[int, int]:
        """Run up to ``len(u)`` steps (row ``t`` of ``u``: the uniforms of step ``t``).

        Returns:
            ``(steps run, status)``; status :data:`models.pursuit.kernel.ST_ENDED` when the last
            step ended the trial (its reporters are not in :attr:`out`).
        """
        if self.ahead != {ARENA, LEARNING}:
            self.push(model)
        self.cnt[kernel.C_STEPS] = steps_before
        self.out = out = np.empty((len(u), kernel.N_OUT))
        total = 0
        if kernel.run_steps not in _LOOKED_AT:
            before_first_call(kernel.run_steps, "step of the model")
        while True:
            done, status = kernel.run_steps(u[total:], *self.world(), out[total:])
            if _COMPILING:
                after_call()
            total += done
            if status != kernel.ST_GROW:
                return total, status
            self._ensure(int(self.cnt[kernel.C_ROWS_USED]) + 2 * model.n_predators)

    def world(self) -> tuple[np.ndarray, ...]:
        """The arrays of :data:`models.pursuit.kernel.World`, in its order."""
        return (
            self.pos, self.robot_floats, self.robot_ints, self.cell_lists, self.robot_links,
            self.target_xy, self.target_fields, self.target_index, self.offset_floors, self.free,
            self.claims, self.taken, self.rule_index, self.rule_keys, self.rule_q,
            self.rule_uses, self.hash_keys, self.hash_slots, self.slot_key, self.rows,
            self.learner_floats, self.approach_dirs, self.cnt, self.float_params,
            self.int_params, self.near, self.prey_rays, self.prey_cached_at, self.prey_masks,
            self.scratch, self.seen,
        )  # fmt: skip

    def env_step(
        self,
        model: PursuitModel,
        actions: np.ndarray | None,
        obs: np.ndarray,
        rewards: np.ndarray,
        team_reward: float,
        with_target: bool,
    ) -> None:
        """One step of :mod:`models.pursuit.env` with the predators' ``actions``, compiled.

        Draws the step's uniform numbers from ``model.rng`` as :meth:`run` does, writes each
        predator's reward into ``rewards`` and the next observations into ``obs``
        (:func:`models.pursuit.kernel.env_step`). ``actions`` None: the observations only, at
        the start of an episode.
        """
        if self.ahead != {ARENA, LEARNING}:
            self.push(model)
        play = actions is not None
        if play:
            u = model.rng.random(self.n)
            self.cnt[kernel.C_STEPS] = model.steps - 1
        else:
            actions, u = _NO_ACTIONS, _NO_UNIFORMS
            self.cnt[kernel.C_STEPS] = model.steps
        if kernel.env_step not in _LOOKED_AT:
            before_first_call(kernel.env_step, "step of the environment")
        kernel.env_step(
            actions, u, rewards, obs, team_reward, with_target, play, *self.world()
        )  # fmt: skip
        if _COMPILING:
            after_call()
        model.trial_step = int(self.cnt[kernel.C_TRIAL_STEP])

    def modes(self, rows: np.ndarray) -> np.ndarray:
        """The mode of the robots in ``rows``, as indices into :data:`MODES`."""
        return self.robot_ints[rows, kernel.R_MODE]

    def target_positions(self) -> np.ndarray:
        """``(x, y)`` of every target of K, in prey order, from the arrays (``(n, 2)``)."""
        return self.target_xy[self.target_fields[:, kernel.K_IN] != 0]

    def weights(self, key: int) -> list[float]:
        """``PursuitModel.rule_weights(key)`` from the arrays."""
        kernel.weights_of(
            self.rule_index, self.rule_q, self.hash_keys, self.hash_slots, self.rows,
            self.float_params, self.int_params, key, self._weights,
        )  # fmt: skip
        return self._weights.tolist()


class ArrayTables:
    """The robots' own tables and R's values in the engine's arrays, for the sharing step.

    The interface of :class:`seqq.learners.DictTables`, over the rows of :class:`FastEngine`
    (one row per robot and rule met, ``slot_key = robot * 2 ** n_sectors + rule``). New rows go
    after the others, rule by rule, as the learner's dicts would get them.
    """

    def __init__(self, engine: FastEngine) -> None:
        self.engine = engine
        used = int(engine.cnt[kernel.C_ROWS_USED])
        keys = engine.slot_key[:used]
        self.robot = keys // engine.max_rules
        self.rule = keys % engine.max_rules
        self.n_rules = int(engine.cnt[kernel.C_RULES])

    def known(self) -> list[int]:
        """:meth:`seqq.learners.DictTables.known`."""
        return np.unique(self.rule).tolist()

    def blocks(
        self, rules: list[int], size: int
    ) -> Iterator[tuple[list[int], np.ndarray, np.ndarray]]:
        """:meth:`seqq.learners.DictTables.blocks`: the rows of each block's rules."""
        engine = self.engine
        n = engine.int_params[kernel.I_PRED]
        wanted = np.asarray(rules, dtype=np.int64)
        column = np.searchsorted(wanted, self.rule)
        inside = column < wanted.size
        inside[inside] = wanted[column[inside]] == self.rule[inside]
        slots = np.flatnonzero(inside)
        block_of = column[slots] // size
        order = np.argsort(block_of, kind="stable")
        slots = slots[order]
        n_blocks = -(-len(rules) // size)
        bounds = np.searchsorted(block_of[order], np.arange(n_blocks + 1)).tolist()
        for b in range(n_blocks):
            block = rules[b * size : (b + 1) * size]
            here = slots[bounds[b] : bounds[b + 1]]
            robots = self.robot[here]
            columns = column[here] - b * size
            stack = np.zeros((n, len(block), engine.rows.shape[1]))
            has = np.zeros((n, len(block)), dtype=bool)
            stack[robots, columns] = engine.rows[here]
            has[robots, columns] = True
            self._slots, self._robots, self._columns = here, robots, columns
            yield block, stack, has

    def put(self, block: list[int], mixed: np.ndarray, gets: np.ndarray) -> None:
        """:meth:`seqq.learners.DictTables.put` for the block :meth:`blocks` gave last."""
        engine = self.engine
        engine.rows[self._slots] = mixed[self._robots, self._columns]
        new = gets.copy()
        new[self._robots, self._columns] = False
        columns, robots = np.nonzero(new.T)
        if not columns.size:
            return
        cnt = engine.cnt
        used = int(cnt[kernel.C_ROWS_USED])
        total = used + columns.size
        engine._ensure(total)
        engine.rows[used:total] = mixed[robots, columns]
        engine.slot_key[used:total] = robots * engine.max_rules + np.asarray(block)[columns]
        kernel.rebuild_hash(engine.hash_keys, engine.hash_slots, engine.slot_key, total)
        cnt[kernel.C_ROWS_USED] = cnt[kernel.C_HASH_USED] = total

    def set_values(self, rules: list[int], values: np.ndarray) -> None:
        """:meth:`seqq.learners.DictTables.set_values`."""
        self.engine.rule_q[np.asarray(rules, dtype=np.int64)] = values


def kernel_cached(function: Any = None) -> bool | None:
    """True when numba's cache on disk holds ``function`` compiled; None when that is unknown.

    Args:
        function: A compiled entry point of :mod:`models.pursuit.kernel` (default
            :func:`~models.pursuit.kernel.run_steps`).
    """
    function = kernel.run_steps if function is None else function
    try:
        index = function._cache._cache_file._index_path  # numba's per-function index
    except AttributeError:
        return None
    return os.path.exists(index)


def will_compile(function: Any = None) -> bool:
    """Whether the next call of ``function`` compiles it (by default the model's step).

    True when it is not compiled in this process and numba's cache on disk does not hold it
    (:func:`kernel_cached`).
    """
    function = kernel.run_steps if function is None else function
    return not function.signatures and kernel_cached(function) is False


#: The entry points whose first call in this process has been looked at.
_LOOKED_AT: set[Any] = set()
#: Entry points being compiled now: when the compile started, and what it is.
_COMPILING: dict[Any, tuple[float, str]] = {}


def before_first_call(function: Any, what: str) -> None:
    """Before the first call of ``function`` in this process: warn if that call compiles it.

    It compiles when it is not compiled in this process yet and numba's cache on disk does not
    hold it (:func:`kernel_cached`); nothing is said for a function loaded from the cache, nor
    on later calls. The caller calls :func:`after_call` after the call, which then gives the
    seconds the compile took.
    """
    if function in _LOOKED_AT:
        return
    _LOOKED_AT.add(function)
    if not will_compile(function):
        return
    _log.warning(
        "seqq: compiling the fast engine's %s (numba), once per machine; "
        "`python -m models.pursuit.warmup` does it ahead",
        what,
    )
    _COMPILING[function] = (time.perf_counter(), what)


def after_call() -> None:
    """After a call announced by :func:`before_first_call`: how long the compile took."""
    for function, (start, what) in list(_COMPILING.items()):
        del _COMPILING[function]
        _log.warning(
            "seqq: the fast engine's %s compiled in %.0f s (cached on disk now)",
            what,
            time.perf_counter() - start,
        )


#: Up to this many entries, ``FastEngine.seen`` has room for every prey in every row.
SEEN_ENTRIES = 1 << 22


def seen_width(model: PursuitModel) -> int:
    """Room for the preys one predator senses at once (``Predator.seen``).

    Every prey if that stays small; otherwise as many as fit, ``min_distance`` apart and from
    the predator, within the sensing radius: their discs of radius ``d / 2`` lie disjoint in
    the disc of radius ``r + d / 2``, so there are at most ``4 r (r + d) / d^2`` (two more for
    rounding). Only positions set by hand closer than ``min_distance`` can exceed it.
    """
    n_pred, n_prey = model.n_predators, model.n_preys
    d = model.params["min_distance"]
    if n_pred * n_prey <= SEEN_ENTRIES or d <= 0.0:
        return n_prey
    r = model.sensing_radius
    return int(min(n_prey, 4.0 * r * (r + d) / (d * d) + 2.0))


def _lists(cell_lists: np.ndarray, robot_links: np.ndarray, lst: int) -> list[list[int]]:
    """The members of every cell's list ``lst``, in order, as Python lists."""
    flat, counts = kernel.dump_lists(cell_lists, robot_links, lst)
    members = flat.tolist()
    ends = np.cumsum(counts).tolist()
    return [members[a:b] for a, b in zip([0, *ends[:-1]], ends, strict=True)]


def _field(array: str, column: int, kind: type, doc: str) -> property:
    """An agent attribute stored in column ``column`` of the engine's ``array``."""

    def get(self: Any) -> Any:
        return kind(getattr(self.model._fast, array)[self.index, column])

    def put(self: Any, value: Any) -> None:
        getattr(self.model._fast, array)[self.index, column] = value

    return property(get, put, doc=doc)


class FastPredator(Predator):
    """A :class:`~models.pursuit.agents.Predator` whose fields live in the engine's arrays."""

    #: What it stands for: Mesa's ``model.agents_by_type`` files it under this class.
    public_type = Predator
    heading = _field("robot_floats", kernel.R_HEADING, float, "Heading, radians.")
    _dist = _field("robot_floats", kernel.R_DIST, float, "Distance to the nearest prey sensed.")
    last_reward = _field("robot_floats", kernel.R_REWARD, float, "Reward of its last step.")
    state = _field("robot_ints", kernel.R_STATE, int, "State key sensed last.")
    rule = _field("robot_ints", kernel.R_RULE, int, "Its rule number.")
    action = _field("robot_ints", kernel.R_ACTION, int, "Action of this step, or -1.")
    prey = _field("robot_ints", kernel.R_PREY, int, "Nearest sensed prey, or -1.")
    goal = _field("robot_ints", kernel.R_GOAL, int, "Prey of K it heads for, or -1.")

    @property
    def mode(self) -> str:
        """``"tracking"``, ``"guided"`` or ``"searching"``."""
        return MODES[int(self.model._fast.robot_ints[self.index, kernel.R_MODE])]

    @mode.setter
    def mode(self, value: str) -> None:
        self.model._fast.robot_ints[self.index, kernel.R_MODE] = MODES.index(value)

    @property
    def seen(self) -> list[int]:
        """The preys it sensed before acting in this step."""
        fast = self.model._fast
        row = fast.seen[self.index]
        count = int(fast.robot_ints[self.index, kernel.R_SEEN])
        if count > len(row):
            raise RuntimeError(
                f"predator {self.index} sensed {count} preys at once, more than "
                f"min_distance allows ({len(row)}): positions were set closer than "
                "min_distance; Predator.seen is kept by engine='mesa' then"
            )
        return row[:count].tolist()

    @seen.setter
    def seen(self, value: list[int]) -> None:
        fast = self.model._fast
        fast.seen[self.index, : len(value)] = value
        fast.robot_ints[self.index, kernel.R_SEEN] = len(value)


class FastPrey(Prey):
    """A :class:`~models.pursuit.agents.Prey` whose fields live in the engine's arrays."""

    #: What it stands for: Mesa's ``model.agents_by_type`` files it under this class.
    public_type = Prey
    heading = _field("robot_floats", kernel.R_HEADING, float, "Heading, radians.")
    state = _field("robot_ints", kernel.R_STATE, int, "Last sensed mask.")

    @property
    def surrounded(self) -> bool:
        """Caught in this trial."""
        return not bool(self.model._fast.free[self.index - self.model.n_predators])

    @surrounded.setter
    def surrounded(self, value: bool) -> None:
        self.model._fast.free[self.index - self.model.n_predators] = not value


def _synced(name: str, part: str, doc: str) -> property:
    """An attribute that, under ``engine="fast"``, is brought up to date before it is read.

    ``part``: the part of the engine's state it belongs to (see :mod:`models.pursuit.fast`).
    """

    def get(self: PursuitModel) -> Any:
        if self._fast is not None:
            self._fast.pull(self, part)
        return getattr(self, name)

    def put(self: PursuitModel, value: Any) -> None:
        setattr(self, name, value)

    return property(get, put, doc=doc)


class CompiledSteps:
    """What :class:`~models.pursuit.model.PursuitModel` does differently under ``engine="fast"``.

    Mixed in before :class:`~seqq.toolkit.LearningModel`: each method runs the compiled
    engine when the model has one (``model._fast``) and the toolkit's Python path otherwise.
    The objects the engine holds as arrays too (R, the tables and K; the arena) are brought up
    to date when they are read; the step's moves run in the kernel; whole trials run in one
    kernel call in :meth:`advance`, their DataCollector rows added at once.
    """

    _fast: FastEngine | None

    # -- Mesa's agent registry -------------------------------------------------------------
    def register_agent(self, agent: mesa.Agent) -> None:
        """Mesa's, but an agent of the fast engine is filed under the class it stands for.

        :class:`~models.pursuit.fast.FastPredator` and ``FastPrey`` keep their fields in the
        engine's arrays; to the user they are a :class:`Predator` and a :class:`Prey`, so
        ``model.agents_by_type[Predator]`` and agent-type reporters keyed by ``Predator`` find
        them on either engine.
        """
        super().register_agent(agent)
        public = getattr(type(agent), "public_type", type(agent))
        if public is not type(agent):
            file_agent_as(self, agent, public)

    def deregister_agent(self, agent: mesa.Agent) -> None:
        """Mesa's, for an agent filed under the class it stands for (:meth:`register_agent`)."""
        public = getattr(type(agent), "public_type", type(agent))
        if public is type(agent):
            super().deregister_agent(agent)
        else:
            unfile_agent(self, agent, public)

    # -- the objects the fast engine holds as arrays too ---------------------------------------
    knowledge = _synced(
        "_knowledge", LEARNING, "The team's behaviours database (rules R and targets K)."
    )
    learner = _synced(
        "_learner", LEARNING, "The team's learner: robot tables, expertise, epsilon."
    )
    arena = _synced("_arena", ARENA, "Robot positions and the cell list.")

    def _learning_in_arrays(self) -> bool:
        """True when the engine's arrays are ahead of R, the tables and K."""
        return self._fast is not None and LEARNING in self._fast.ahead

    def _clear_targets(self) -> None:
        if self._learning_in_arrays():
            self._fast.clear_targets()
        else:
            self._knowledge.targets.clear()

    def _learner_end_trial(self) -> None:
        if self._learning_in_arrays():
            self._fast.end_trial(self, self.trial)  # the same learner code, on the arrays
        else:
            self._learner.end_trial(self.trial)

    def play(self) -> None:
        """The step's moves, by the agents' Python methods (or compiled: ``engine="fast"``)."""
        if self._fast is None:
            super().play()
            return
        u = self.rng.random(self._fast.n)
        self._fast.run(self, u[None, :], self.steps - 1)
        self._fast_counts()

    def _fast_counts(self) -> None:
        cnt = self._fast.cnt
        self.trial_step = int(cnt[kernel.C_TRIAL_STEP])
        self.count_s0 = int(cnt[kernel.C_S0])
        self.count_searching = int(cnt[kernel.C_SEARCHING])
        self.count_sector1 = int(cnt[kernel.C_SECTOR1])
        self.count_sector4 = int(cnt[kernel.C_SECTOR4])

    def advance(self, max_steps: float = math.inf) -> None:
        """Step while ``running`` and ``steps < max_steps``; the same as calling :meth:`step`.

        Under ``engine="fast"`` whole trials run in one kernel call, and their DataCollector
        rows are added at once: the same rows, with the same random numbers drawn, as step by
        step. A DataCollector other than the model's own (other reporters, agent reporters)
        is served step by step.
        """
        collector = self.datacollector
        bulk = (
            self._fast is not None
            and collector.model_reporters == type(self).MODEL_REPORTERS
            and not collector.agent_reporters
            and not collector.agenttype_reporters
        )
        while self.running and self.steps < max_steps:
            if not bulk or self._closing:
                self.step()
                continue
            if self._trial_over:
                self._start_trial()
            self._fast_chunk(max_steps)

    def _fast_chunk(self, max_steps: float) -> None:
        """Run the current trial on, up to its end or ``max_steps``, in one kernel call."""
        fast = self._fast
        n = fast.n
        room = min(max_steps - self.steps, self.max_trial_steps - self.trial_step)
        k = int(max(1, min(room, CHUNK_NUMBERS // max(n, 1))))
        rng = self.rng
        state = rng.bit_generator.state
        u = rng.random((k, n))
        done, status = fast.run(self, u, self.steps)
        # draw again exactly what was used, so the generator is where step() leaves it
        rng.bit_generator.state = state
        rng.random(done * n)
        ended = status == kernel.ST_ENDED
        rows = fast.out[: done - 1 if ended else done]
        count_steps(self, done)
        self._fast_counts()
        self._collect_rows(rows)
        if ended:
            self._end_trial(self.trial_done())
            self.datacollector.collect(self)

    def _collect_rows(self, rows: np.ndarray) -> None:
        """Add the reporters of the kernel's steps to the DataCollector, as collect() would."""
        m = len(rows)
        if not m:
            return
        columns = {
            "TrialStep": kernel.O_TRIAL_STEP,
            "Searching": kernel.O_SEARCHING,
            "S0": kernel.O_S0,
            "Surrounded": kernel.O_SURROUNDED,
            "Rules": kernel.O_RULES,
            "Targets": kernel.O_TARGETS,
            "Sector1": kernel.O_SECTOR1,
            "Sector4": kernel.O_SECTOR4,
        }
        weights = {
            "W1_a1": kernel.O_W1_A1,
            "W1_a8": kernel.O_W1_A8,
            "W4_a4": kernel.O_W4_A4,
            "W4_a5": kernel.O_W4_A5,
        }
        model_vars = reporter_columns(self.datacollector)
        for name, attribute in type(self).MODEL_REPORTERS.items():
            if name in columns:
                values = rows[:, columns[name]].astype(np.int64).tolist()
            elif name in weights:
                values = rows[:, weights[name]].tolist()
            else:
                values = [getattr(self, attribute)] * m
            model_vars[name].extend(values)
        if isinstance(self.datacollector, LastRowCollector):
            self.datacollector.keep_last()

    @property
    def n_rules(self) -> int:
        """Rules in the shared repository, ``R_0`` included; at most ``2 ** n_sectors``.

        Under ``conventional`` it is the number of distinct states any robot has met.
        """
        if self._learning_in_arrays():
            return int(self._fast.cnt[kernel.C_RULES])
        return len(self.knowledge.rules)

    @property
    def n_targets(self) -> int:
        """Targets in the knowledge base K."""
        if self._learning_in_arrays():
            return int(self._fast.cnt[kernel.C_K_SIZE])
        return len(self.knowledge.targets)

    @property
    def epsilon(self) -> float:
        """Exploration probability of the current trial."""
        return self._learner.epsilon
